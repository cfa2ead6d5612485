"""The vehicle compiler's driver: runs the stages in order and times each.

======  ==========  =================================  ====================================
stage   module      takes                              gives
======  ==========  =================================  ====================================
1       spec        vehicle YAML file                  VehicleSpec (validated)
2       model       VehicleSpec                        VehicleModel (q_full = T q_ind)
3       derive      VehicleModel                       per-element virtual-work Terms
4       extract     Terms                              VehicleBlocks (eq. 7, symbolic)
5       emit        VehicleBlocks                      module text (cse + jinja2)
6       write       text                               file (atomic, write-if-changed, check)
7       selfcheck   written module                     each function imported and called once
======  ==========  =================================  ====================================

Between stages 4 and 5 the driver refuses a vehicle whose static tyre force is tensile or zero
(:func:`tensile_problems`), unless the file says ``allow_tensile: true``.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.linalg

from ..errors import DerivationError, Problem
from .derive import derive_terms
from .emit import render
from .extract import VehicleBlocks, extract_blocks
from .model import build_model
from .spec import VehicleSpec, load_vehicle
from .write import WriteResult, write_module


def build_blocks(spec: VehicleSpec, times: dict[str, float] | None = None) -> VehicleBlocks:
    """Stages 2–4: the symbolic blocks of eq. (7) of a validated spec.

    ``times`` (optional) receives the seconds spent in each stage.
    """
    times = {} if times is None else times
    t = time.perf_counter()
    model = build_model(spec)
    times["model"] = time.perf_counter() - t
    t = time.perf_counter()
    terms = derive_terms(model)
    times["derive"] = time.perf_counter() - t
    t = time.perf_counter()
    blocks = extract_blocks(model, terms)
    times["extract"] = time.perf_counter() - t
    return blocks


def natural_frequencies(blocks: VehicleBlocks, params: dict[str, float] | None = None,
                        numeric: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Undamped natural frequencies (Hz, ascending) on rigid ground, contacts held fixed:
    eig(K, M). Also returns the mode shapes (columns, M-normalised)."""
    n = numeric if numeric is not None else blocks.numeric(params)
    w2, modes = scipy.linalg.eigh(n["K"], n["M"])
    return np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi), modes


def header_path(path: str | Path) -> str:
    """The source path written into the header: as given if relative, else relative to the
    current folder when possible (no machine-specific absolute paths in committed files)."""
    p = str(path)
    if os.path.isabs(p):
        try:
            p = os.path.relpath(p)
        except ValueError:  # another drive on Windows
            pass
    return p.replace(os.sep, "/")


@dataclass
class CompileResult:
    """One compiled vehicle: its blocks, module text, stage times and summary figures."""

    source: str
    spec: VehicleSpec
    blocks: VehicleBlocks
    text: str
    times: dict[str, float]
    frequencies_hz: np.ndarray
    static_forces: np.ndarray
    module_path: Path | None = None
    write: WriteResult | None = None
    extra: dict = field(default_factory=dict)

    def summary(self) -> str:
        """Human-readable summary: DOFs, contacts, parameters, frequencies, stage times."""
        b = self.blocks
        lines = [f"vehicle {b.name} ({self.source})",
                 f"  DOFs ({b.nv}): {', '.join(b.dof_names)}",
                 f"  contacts ({b.nc}): " + ", ".join(
                     f"{n} ({t})" for n, t in zip(b.contact_names, b.contact_track)),
                 f"  parameters ({len(b.param_names)}): " + ", ".join(
                     f"{n}={v:g}" for n, v in zip(b.param_names, b.param_defaults)),
                 "  natural frequencies on rigid ground, undamped (Hz): " + ", ".join(
                     f"{f:.3f}" for f in self.frequencies_hz),
                 "  static contact forces (kN): " + ", ".join(
                     f"{f / 1e3:.2f}" for f in self.static_forces)
                 + f"  (total {self.static_forces.sum() / 1e3:.2f})",
                 "  stage times (s): " + ", ".join(f"{k} {v:.3f}" for k, v in self.times.items())]
        if self.write is not None:
            lines.append(f"  module {self.write.path}: {self.write.status}")
        return "\n".join(lines)

    def _facts(self) -> list[tuple[str, str]]:
        """(label, value) pairs of :meth:`__repr__` and :meth:`_repr_html_`."""
        b = self.blocks
        facts = [("source", str(self.source)), (f"DOFs ({b.nv})", ", ".join(b.dof_names)),
                 (f"contacts ({b.nc})", ", ".join(f"{n} ({t})" for n, t in
                                                  zip(b.contact_names, b.contact_track))),
                 (f"parameters ({len(b.param_names)})", ", ".join(
                     f"{n} = {v:g}" for n, v in zip(b.param_names, b.param_defaults))),
                 ("natural frequencies on rigid ground (Hz)", ", ".join(
                     f"{f:.3f}" for f in self.frequencies_hz)),
                 ("static contact forces (kN)", ", ".join(
                     f"{f / 1e3:.2f}" for f in self.static_forces))]
        if self.write is not None:
            facts.append(("module", f"{self.write.path} ({self.write.status})"))
        return facts

    def __repr__(self) -> str:
        b = self.blocks
        freqs = ", ".join(f"{f:.3g}" for f in self.frequencies_hz[:4])
        more = ", ..." if len(self.frequencies_hz) > 4 else ""
        return (f"CompileResult(vehicle {b.name!r} from {self.source!r}: {b.nv} DOFs, "
                f"{b.nc} contacts, {len(b.param_names)} parameters, f = {freqs}{more} Hz)")

    def _repr_html_(self) -> str:
        import html
        rows = "".join(f"<tr><th style='text-align:left'>{html.escape(k)}</th>"
                       f"<td>{html.escape(v)}</td></tr>" for k, v in self._facts())
        return (f"<div><b>compiled vehicle</b> {html.escape(self.blocks.name)}"
                f"<table>{rows}</table></div>")


#: A static tyre force at or below this fraction of the vehicle's weight counts as zero.
ZERO_FORCE_FRACTION = 1e-9


def tensile_problems(spec: VehicleSpec, blocks: VehicleBlocks, forces: np.ndarray,
                     file: str) -> list[Problem]:
    """One problem per contact whose static force on level rigid ground is tensile or zero.

    The linear contact of eq. (7) would then pull the road (or the bridge) up at that tyre:
    the vehicle as written tips over, or a body hangs on a tyre through another body that is
    not supported. Forces are positive pressing down; "zero" is at most
    :data:`ZERO_FORCE_FRACTION` of the total static force.
    """
    total = float(np.sum(forces))
    floor = ZERO_FORCE_FRACTION * max(abs(total), 1.0)
    lines = {c.name: c.line for c in spec.contacts}
    out = []
    for name, f in zip(blocks.contact_names, forces):
        if f <= floor:
            kind = "tensile" if f < -floor else "zero"
            out.append(Problem(
                file, lines.get(name), f"contacts.{name}",
                f"the static force on tyre '{name}' on level ground is {f / 1e3:.4g} kN "
                f"({kind}; the total is {total / 1e3:.4g} kN): the vehicle tips over or lifts "
                "this wheel, or a body rests on it through another body that is not supported",
                "check the contact's position, the body positions (cg) and the springs that "
                "carry each body; to keep this vehicle on purpose write 'allow_tensile: true' "
                "at the top of the file or pass --allow-tensile"))
    return out


def compile_spec(spec: VehicleSpec, source: str | None = None,
                 times: dict[str, float] | None = None, *,
                 allow_tensile: bool = False) -> CompileResult:
    """Stages 2–5 for a validated spec: blocks, summary figures and the module text.

    Raises :class:`~vbgen.errors.DerivationError` for a tensile or zero static tyre force
    unless ``allow_tensile`` (or the file's ``allow_tensile: true``).
    """
    times = {} if times is None else times
    source = header_path(source if source is not None else spec.source_path)
    blocks = build_blocks(spec, times)
    numeric = blocks.numeric()
    if not (allow_tensile or spec.allow_tensile):
        problems = tensile_problems(spec, blocks, numeric["Fst"], source)
        if problems:
            raise DerivationError(problems)
    t = time.perf_counter()
    text = render(blocks, source_path=source)
    times["emit"] = time.perf_counter() - t
    freqs, _ = natural_frequencies(blocks, numeric=numeric)
    return CompileResult(source, spec, blocks, text, times, freqs, numeric["Fst"])


def compile_file(path: str | Path, *, allow_tensile: bool = False) -> CompileResult:
    """Stages 1–5 for one vehicle file (nothing written)."""
    times: dict[str, float] = {}
    t = time.perf_counter()
    spec = load_vehicle(path)
    times["spec"] = time.perf_counter() - t
    return compile_spec(spec, str(path), times, allow_tensile=allow_tensile)


def write_result(result: CompileResult, out_dir: str | Path, *, check: bool = False) -> WriteResult:
    """Stage 6: write (or check) ``<out_dir>/<name>.py`` for a compiled vehicle."""
    target = Path(out_dir) / f"{result.blocks.name}.py"
    t = time.perf_counter()
    refresh = f"vbgen compile {result.source} -o {header_path(out_dir)}"
    res = write_module(target, result.text, check=check, refresh=refresh)
    result.times["write"] = time.perf_counter() - t
    result.module_path = target
    result.write = res
    return res
