"""Generate a road roughness profile and plot its PSD against the target.

    vbgen roughness [ROUGHNESS.yaml] [--class A-H | --psd ...] -o/--outdir OUTDIR

Reads a roughness block from ROUGHNESS.yaml (either the block itself or a file with a top-level
``roughness:`` key, see docs/roughness.md), or builds one from options; options given on the
command line override the file. Writes OUTDIR/roughness.csv (s, left, right in m; or
roughness.nc, NetCDF-3, with --format netcdf, which also holds r' and r'') and OUTDIR/roughness.png (Welch
PSD of both tracks against the target PSD, log-log, and the profile). OUTDIR holds that one
profile: it is written beside OUTDIR and renamed into place, and an earlier vbgen output there
is replaced only with --overwrite (docs/scenario-format.md, "Output folders").

Examples:
  vbgen roughness --class B --length 2048 --points 16384 --seed 1 -o out/
  vbgen roughness --psd eq5 --Ar 20e-6 --average-of 5 -o out/
  vbgen roughness road.yaml -o out/
"""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``vbgen roughness``."""
    parser.add_argument("file", nargs="?", help="YAML file with a roughness block")
    parser.add_argument("-o", "--outdir", required=True, metavar="OUTDIR",
                        help="output folder (new, empty, or an earlier roughness output with "
                             "--overwrite)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace OUTDIR if it holds an earlier vbgen output")
    parser.add_argument("--psd", help="iso8608, eq5, power, dodds_robson or smooth")
    parser.add_argument("--class", dest="iso_class", help="ISO 8608 road class A–H (implies --psd iso8608)")
    parser.add_argument("--Ar", type=float, help="roughness coefficient A_r (m³/cycle)")
    parser.add_argument("--w", type=float, help="PSD slope for --psd power")
    parser.add_argument("--w1", type=float, help="Dodds–Robson slope below φ0 = 1/2π cycle/m")
    parser.add_argument("--w2", type=float, help="Dodds–Robson slope above φ0")
    parser.add_argument("--length", type=float, help="profile length (m), default 2048")
    parser.add_argument("--points", type=int, help="grid points, default 16384")
    parser.add_argument("--seed", type=int, help="random seed, default 0")
    parser.add_argument("--band", type=float, nargs=2, metavar=("LO", "HI"),
                        help="generated band (cycle/m), default 0.011 2.83")
    parser.add_argument("--tracks", help="identical, independent or coherent")
    parser.add_argument("--gauge", type=float, help="track gauge B (m), for coherent tracks")
    parser.add_argument("--coherence", help="coherence model: exponential or rational")
    parser.add_argument("--rho", type=float, help="exponential coherence exp(-rho·n·B)")
    parser.add_argument("--nu", type=float, help="rational coherence 1/(1+(n·B/nu)^p)")
    parser.add_argument("--p", type=float, help="rational coherence exponent")
    parser.add_argument("--patch-length", type=float, help="tyre-patch moving-average length (m)")
    parser.add_argument("--average-of", type=int, help="average this many realisations")
    parser.add_argument("--format", choices=("csv", "netcdf"), default="csv")
    parser.add_argument("--deck", type=float, nargs=2, metavar=("START", "END"),
                        help="lane stations (m) of the bridge start and end, for events placed "
                             "with from_bridge_end and for limit_to (a scenario takes them "
                             "from its lanes)")


def _block_from_args(args: argparse.Namespace):
    """The roughness block as a Node: the file's block with command-line overrides."""
    from ..yamlio import Node, load_yaml

    if args.file:
        root = load_yaml(args.file)
        node = root["roughness"] if root.has("roughness") else root
    else:
        node = Node("<command line>", {}, "roughness", None)
    overrides = {
        "class": args.iso_class, "Ar": args.Ar, "w": args.w, "w1": args.w1, "w2": args.w2,
        "length": args.length, "points": args.points, "seed": args.seed,
        "band": list(args.band) if args.band else None, "tracks": args.tracks,
        "gauge": args.gauge, "patch_length": args.patch_length, "average_of": args.average_of,
    }
    overrides = {k: v for k, v in overrides.items() if v is not None}
    psd = args.psd
    if psd is None and not node.has("psd") and not args.file:
        if args.iso_class is not None:
            psd = "iso8608"
        elif args.w1 is not None or args.w2 is not None:
            psd = "dodds_robson"
        elif args.w is not None:
            psd = "power"
    if psd is not None:
        overrides["psd"] = psd
    if args.coherence is not None:
        coh = {"model": args.coherence}
        coh.update({k: v for k, v in (("rho", args.rho), ("nu", args.nu), ("p", args.p))
                    if v is not None})
        overrides["coherence"] = coh
    if not overrides:
        return node
    merged = dict(node.value)
    merged.update(overrides)
    # Keys from the command line have no line; keys from the file keep theirs.
    if hasattr(node.value, "copy_attributes"):
        from ruamel.yaml.comments import CommentedMap

        cm = CommentedMap(merged)
        node.value.copy_attributes(cm)
        merged = cm
    return Node(node.file, merged, node.path or "roughness", node.line)


#: The option that sets each key of the roughness block.
OPTIONS = {"psd": "--psd", "class": "--class", "Ar": "--Ar", "w": "--w", "w1": "--w1",
           "w2": "--w2", "length": "--length", "points": "--points", "seed": "--seed",
           "band": "--band", "tracks": "--tracks", "gauge": "--gauge",
           "patch_length": "--patch-length", "average_of": "--average-of",
           "coherence": "--coherence"}


def _on_the_command_line(problem, args: argparse.Namespace):
    """A problem of a key the command line set, told as a problem of that option (the file's
    line would point at a value the option replaced)."""
    from ..errors import Problem

    key = problem.key.split(".", 1)[1] if problem.key.startswith("roughness.") else problem.key
    key = key.split(".")[0].split("[")[0]
    dest = {"class": "iso_class"}.get(key, key)
    if key in OPTIONS and getattr(args, dest, None) is not None:
        return Problem("command line", None, OPTIONS[key], problem.message, problem.fix)
    return problem


def run(args: argparse.Namespace) -> int:
    """Generate, write and plot the profile."""
    from pathlib import Path

    from ..atomic import write_atomic
    from ..errors import InputError
    from ..outdir import check, write_run
    from ..road.roughness import build_profile, parse_roughness

    # the output folder and the block are both checked, and reported together, before the
    # profile is generated
    problems = []
    try:
        check(args.outdir, "-o", "roughness", source=args.file, overwrite=args.overwrite)
    except InputError as exc:
        problems.extend(exc.problems)
    try:
        spec = parse_roughness(_block_from_args(args))
    except InputError as exc:
        problems.extend(_on_the_command_line(p, args) for p in exc.problems)
    if problems:
        raise InputError(problems)
    profile = build_profile(spec, tuple(args.deck) if args.deck else None)
    data_name, data = _profile_data(profile, args.format)
    png = _psd_plot(profile) if profile.parts is None else _composed_plot(profile)

    def write(folder: Path) -> list[Path]:
        write_atomic(folder / data_name, data)
        write_atomic(folder / "roughness.png", png)
        return [folder / data_name, folder / "roughness.png"]

    paths = write_run(args.outdir, "roughness", write, source=args.file,
                      overwrite=args.overwrite, option="-o")
    print(f"wrote {paths[0]} and {paths[1]}")
    _print_summary(profile)
    return 0


def _profile_data(profile, fmt: str) -> tuple[str, str | bytes]:
    """(file name, content) of the profile on its grid: CSV (s, left, right) or NetCDF-3
    with r' and r'' too."""
    import io

    import numpy as np

    s, left, right = profile.grid()
    if fmt == "csv":
        buf = io.StringIO()
        buf.write("s,left,right\n")
        np.savetxt(buf, np.column_stack([s, left, right]), delimiter=",", fmt="%.9e")
        return "roughness.csv", buf.getvalue()
    import xarray as xr

    spec = profile.spec
    vals = {}
    for track in ("left", "right"):
        r, dr, d2r = profile.evaluate(s, track)
        vals[track] = (("s",), r, {"units": "m", "long_name": f"road elevation, {track} track"})
        vals[f"d{track}"] = (("s",), dr, {"units": "1", "long_name": f"dr/ds, {track} track"})
        vals[f"d2{track}"] = (("s",), d2r, {"units": "1/m", "long_name": f"d2r/ds2, {track} track"})
    ds = xr.Dataset(vals, coords={"s": ("s", s, {"units": "m"})},
                    attrs={"psd": spec.psd, "Ar": spec.Ar, "w1": spec.w1, "w2": spec.w2,
                           "seed": spec.seed, "tracks": spec.tracks,
                           "average_of": spec.average_of})
    return "roughness.nc", bytes(ds.to_netcdf(engine="scipy"))


def _psd_plot(profile) -> bytes:
    """PNG: the Welch PSD of both tracks against the target PSD (log-log), and the profile."""
    import numpy as np
    from scipy.signal import welch

    # no pyplot and no matplotlib.use: the caller's backend stays as it was
    from ..study.plotkit import new_figure, png_bytes

    spec = profile.spec
    s, left, right = profile.grid()
    fig = new_figure(8, 8)
    ax_psd, ax_prof = fig.subplots(2, 1)
    lo, hi = spec.generated_band()
    fs = spec.points / spec.length
    if not profile.smooth:
        nper = min(spec.points, 2 ** int(np.log2(max(spec.points // 8, 16))))
        for track, y in (("left", left), ("right", right)):
            f, pxx = welch(y, fs=fs, nperseg=nper)
            sel = (f >= lo) & (f <= hi)
            ax_psd.loglog(f[sel], pxx[sel], lw=0.8, label=f"Welch PSD, {track}")
        nn = np.geomspace(lo, hi, 200)
        ax_psd.loglog(nn, profile.target_psd(nn), "k--", label="target")
    ax_psd.set_xlabel("spatial frequency n (cycle/m)")
    ax_psd.set_ylabel("PSD (m³/cycle)")
    title = f"psd={spec.psd}" + (f" class {spec.iso_class}" if spec.iso_class else "")
    title += f", A_r={spec.Ar:.3g} m³/cycle, seed {spec.seed}"
    if spec.average_of > 1:
        title += f", mean of {spec.average_of} (target S/{spec.average_of})"
    ax_psd.set_title(title)
    ax_psd.legend()
    ax_prof.plot(s, left * 1e3, lw=0.5, label="left")
    if spec.tracks != "identical":
        ax_prof.plot(s, right * 1e3, lw=0.5, label="right")
    ax_prof.set_xlabel("s (m)")
    ax_prof.set_ylabel("r (mm)")
    ax_prof.legend()
    return png_bytes(fig)


def _composed_plot(profile) -> bytes:
    """PNG of a composed profile (events, a measured file, a window): r over s of both tracks
    with each event's extent shaded and named, and r'' below (what the contact feels)."""
    from ..study.plotkit import new_figure, png_bytes

    s, left, right = profile.grid()
    fig = new_figure(10, 7)
    ax_r, ax_d2 = fig.subplots(2, 1, sharex=True)
    ax_r.plot(s, left * 1e3, lw=0.6, label="left")
    ax_r.plot(s, right * 1e3, lw=0.6, ls="--", label="right")
    parts = profile.parts
    for ev, x0 in parts.events:
        lo, hi = ev.extent(x0, profile.length)
        if hi - lo < 0.9 * profile.length:
            ax_r.axvspan(lo, hi, color="tab:orange", alpha=0.25)
            ax_r.annotate(ev.label(), (0.5 * (lo + hi), 0.98),
                          xycoords=("data", "axes fraction"), ha="left", va="top", fontsize=7,
                          rotation=90)
    if parts.deck is not None:
        for end in parts.deck:
            ax_r.axvline(end, color="k", lw=0.5)
    for track, y in (("left", 0), ("right", 1)):
        ax_d2.plot(s, profile.table[y, :s.size, 2], lw=0.5, label=track)
    title = "road profile"
    if profile.spec.psd != "smooth":
        title += f": random psd={profile.spec.psd}, seed {profile.spec.seed}"
    if parts.measured is not None:
        title += f", measured {parts.measured.path}"
    if parts.limit_to != "everywhere":
        title += f", random and measured parts on the {parts.limit_to} only"
    ax_r.set_title(title)
    ax_r.set_ylabel("r (mm, positive up)")
    ax_r.legend(loc="lower right")
    ax_d2.set_xlabel("lane station s (m)")
    ax_d2.set_ylabel("r'' (1/m)")
    ax_d2.legend(loc="lower right")
    return png_bytes(fig)


def _print_summary(profile) -> None:
    """Grid, band and A_r; RMS of both tracks against the target's; the interpolation bound."""
    import numpy as np

    spec = profile.spec
    _, left, right = profile.grid()
    lo, hi = spec.generated_band()
    bounds = profile.error_bound()
    if profile.parts is not None:
        names = ", ".join(ev.label() + f" at {x0:g} m" for ev, x0 in profile.parts.events)
        print(f"  composed profile over {profile.length:g} m, table spacing {profile.h:.4g} m"
              + (f"; events: {names}" if names else ""))
    print(f"  {spec.points} points over {spec.length:g} m, band [{lo:g}, {hi:g}] cycle/m, "
          f"A_r = {spec.Ar:.4g} m³/cycle")
    nn = np.geomspace(lo, hi, 4001)
    expected = np.sqrt(np.trapezoid(profile.target_psd(nn), nn)) if not profile.smooth else 0.0
    print(f"  RMS left {np.std(left) * 1e3:.3f} mm, right {np.std(right) * 1e3:.3f} mm; "
          f"sqrt(∫S dn over the band) {expected * 1e3:.3f} mm")
    print(f"  interpolation error bound: r {bounds[0]:.2e} m, r' {bounds[1]:.2e}, "
          f"r'' {bounds[2]:.2e} 1/m")
