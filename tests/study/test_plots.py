"""The plots of a run: no backend switching, one unit per axes, the vehicle's position on a
second time axis with the deck marked, contact forces per axle with their static value and
lift-off, and the positions response.nc stores.

References: hand computations (s = s0 + u·t for a constant speed, d = u0·t + a·t²/2 with a
constant acceleration, the time a front contact reaches a station, M·g for the static force of
a sprung mass), spans and counts set by hand in synthetic datasets, and the source text itself
(for the imports).
"""

import ast
import math
import re
import warnings
from pathlib import Path
from types import SimpleNamespace

import matplotlib
import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

from vbgen.coupled.coupling import SpeedLaw
from vbgen.study.plotkit import deck_times, line_style, pretty_unit
from vbgen.study.plots import contact_figure, figures, lift_off_spans
from vbgen.study.positions import axle_labels, position_data
from vbgen.study.results import Results

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "src" / "vbgen"
SM = ROOT / "examples" / "sprung_mass_beam"

#: examples/sprung_mass_beam/bridge.yaml: lane1 has a 5 m approach before the 25 m beam
DECK_START, DECK_END = 5.0, 30.0
START, SPEED = 2.0, 25.0          # the run below: front contact at s = 2 m at 90 km/h
LABEL = re.compile(r"^[^()]+ \(([^()]*)\)$")   # "quantity (unit)", one pair of brackets


# -- no backend switching -----------------------------------------------------------------------

def _offences(path: Path) -> list[str]:
    """pyplot imports and matplotlib.use(...) calls in one module (by its syntax tree, so a
    docstring that names them does not count)."""
    tree = ast.parse(path.read_text(), str(path))
    aliases, found = set(), []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("matplotlib.pyplot"):
                    found.append(f"{path}:{node.lineno} imports {a.name}")
                if a.name == "matplotlib":
                    aliases.add(a.asname or "matplotlib")
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("matplotlib"):
            for a in node.names:
                if a.name in ("pyplot", "use") or (node.module or "").startswith(
                        "matplotlib.pyplot"):
                    found.append(f"{path}:{node.lineno} imports {node.module}.{a.name}")
    for node in ast.walk(tree):
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                and node.func.attr == "use" and isinstance(node.func.value, ast.Name)
                and node.func.value.id in aliases):
            found.append(f"{path}:{node.lineno} calls matplotlib.use")
    return found


def test_the_offence_finder_finds_what_it_looks_for(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text('"""matplotlib.use("Agg") in a docstring is fine."""\nimport matplotlib as mpl\n'
                   "def f():\n    mpl.use('Agg')\n    import matplotlib.pyplot as plt\n"
                   "    from matplotlib import pyplot\n")
    assert len(_offences(bad)) == 3


def test_no_module_switches_the_backend_or_imports_pyplot():
    files = sorted(SRC.rglob("*.py"))
    assert len(files) > 50     # the walk found the package
    assert [o for f in files for o in _offences(f)] == []


def _small_results(complete=True) -> Results:
    t = np.linspace(0.0, 1.0, 11)
    ds = xr.Dataset({"bridge_displacement": (("time", "bridge_output"), np.sin(t)[:, None],
                                             {"units": "m"})},
                    coords={"time": t, "bridge_output": ["midspan"]},
                    attrs={"complete": int(complete)})
    return Results(ds, {"scenario": "scenario.yaml", "complete": complete})


def test_writing_a_run_leaves_the_backend_as_it_was(tmp_path):
    before = matplotlib.get_backend()
    try:
        matplotlib.use("svg")
        paths = _small_results().write(tmp_path / "run")
        assert matplotlib.get_backend() == "svg"
        png = [p for p in paths if p.suffix == ".png"]
        assert [p.name for p in png] == ["bridge_displacement.png"]
        assert png[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    finally:
        matplotlib.use(before)


def test_no_plots_writes_the_data_alone_and_the_plots_can_be_drawn_later(tmp_path, capsys):
    """``vbgen simulate --no-plots``: every file of the default run but the PNGs; then the
    plots drawn from its response.nc as docs/plots.md says are the default run's, byte for
    byte."""
    from vbgen.cli import main
    from vbgen.study.plots import write_plots

    scenario = str(SM / "scenario.yaml")
    assert main(["simulate", scenario, "-o", str(tmp_path / "plain"), "--no-plots",
                 "--no-progress"]) == 0
    assert "and 0 plot(s)" in capsys.readouterr().out
    assert main(["simulate", scenario, "-o", str(tmp_path / "full"), "--no-progress"]) == 0
    said = capsys.readouterr().out

    def files(folder):
        return sorted(str(f.relative_to(folder)) for f in folder.rglob("*") if f.is_file())

    plain, full = files(tmp_path / "plain"), files(tmp_path / "full")
    pngs = [f for f in full if f.endswith(".png")]
    assert pngs and f"and {len(pngs)} plot(s)" in said
    assert plain == [f for f in full if not f.endswith(".png")]
    with xr.open_dataset(tmp_path / "plain" / "response.nc") as ds:
        drawn = write_plots(ds, tmp_path / "later")
    assert sorted(p.name for p in drawn) == pngs
    for name in pngs:
        assert (tmp_path / "later" / name).read_bytes() == (tmp_path / "full" / name).read_bytes()


# -- units --------------------------------------------------------------------------------------

@pytest.mark.parametrize("udunits, shown", [
    ("m", "m"), ("m s-1", "m/s"), ("m s-2", "m/s²"), ("rad s-2", "rad/s²"), ("N m", "N·m"),
    ("m-1", "1/m"), ("kg m2", "kg·m²"), ("1", ""), ("m/s²", "m/s²"), ("m or rad", "m or rad")])
def test_units_print_as_a_reader_writes_them(udunits, shown):
    assert pretty_unit(udunits) == shown


def test_forty_lines_get_forty_distinct_styles():
    styles = {(s["color"], s["ls"]) for s in map(line_style, range(40))}
    assert len(styles) == 40


# -- positions ----------------------------------------------------------------------------------

def _vehicle(name, start, speed, direction=1, cx=(0.0,), fst=(1.0,), lane=None):
    lane = lane or SimpleNamespace(name="lane1", bridge_start=DECK_START, bridge_end=DECK_END)
    return SimpleNamespace(name=name, start=start, speed=speed, direction=direction,
                           cx=np.array(cx, float), Fst=np.array(fst, float), lane=lane)


def test_positions_are_start_plus_speed_times_time_at_the_front_contact():
    t = np.linspace(0.0, 2.0, 9)
    sc = SimpleNamespace(vehicles=[
        _vehicle("car", 1.0, SpeedLaw.constant(20.0), cx=(1.2, -1.3), fst=(3.0e3, 2.5e3)),
        _vehicle("back", 40.0, SpeedLaw.constant(10.0), direction=-1, cx=(0.0, -4.0),
                 fst=(1.0, 1.0)),
        _vehicle("brake", 0.0, SpeedLaw.piecewise(15.0, [(1.0, -3.0)]))])
    data, coords = {}, {}
    position_data(sc, t, data, coords)
    pos = data["vehicle_position"][1]
    # by hand: the front contact is the largest x; against the lane s decreases
    assert np.allclose(pos[:, 0], 1.0 + 1.2 + 20.0 * t, rtol=0, atol=1e-12)
    assert np.allclose(pos[:, 1], 40.0 - 10.0 * t, rtol=0, atol=1e-12)
    # 15 m/s braking at 3 m/s² for 1 s, then 12 m/s
    hand = np.where(t <= 1.0, 15.0 * t - 1.5 * t * t, 13.5 + 12.0 * (t - 1.0))
    assert np.allclose(pos[:, 2], hand, rtol=0, atol=1e-12)
    assert data["vehicle_position"][2]["units"] == "m"
    assert coords["deck_start"][1] == [5.0] * 3 and coords["deck_end"][1] == [30.0] * 3
    assert coords["vehicle_contact_span"][1] == [2.5, 4.0, 0.0]
    assert list(coords["contact_axle"][1]) == ["car/axle1", "car/axle2", "back/axle1",
                                               "back/axle2", "brake/axle1"]
    assert list(data["contact_static_force"][1]) == [3.0e3, 2.5e3, 1.0, 1.0, 1.0]


def test_a_lane_without_deck_ends_gives_nan():
    sc = SimpleNamespace(vehicles=[_vehicle("v", 0.0, SpeedLaw.constant(1.0),
                                            lane=SimpleNamespace(name="x"))])
    data, coords = {}, {}
    position_data(sc, np.zeros(1), data, coords)
    assert math.isnan(coords["deck_start"][1][0]) and math.isnan(coords["deck_end"][1][0])


def test_contacts_at_one_x_share_an_axle_numbered_from_the_front():
    assert axle_labels("t", np.array([0.0, 0.0, -3.5, -3.5, -4.8])) == \
        ["t/axle1", "t/axle1", "t/axle2", "t/axle2", "t/axle3"]


# -- a small run --------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def run():
    from vbgen.study.simulate import simulate
    sc = {"bridge": "bridge.yaml",
          "vehicles": [{"name": "mass", "module": "vbgen_generated.sprung_mass", "lane": "lane1",
                        "start": START, "speed_kmh": SPEED * 3.6}],
          "integrator": {"method": "wilson", "dt": 0.004}, "bridge_modes": 1,
          "end": {"time": 1.2},
          "outputs": {"bridge": [{"name": "midspan", "node": 10, "dof": "uz"}],
                      "vehicle": {"name": "mass", "dof": "mass.z"}, "contact_forces": True}}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate(sc, base_dir=SM, progress=False)


def test_the_run_stores_its_vehicle_position(run):
    ds = run.dataset
    t = ds["time"].values
    assert float(ds["contact_x"].values[0]) == 0.0      # vehicles/sprung_mass.yaml: at [0, 0]
    assert np.allclose(ds["vehicle_position"].sel(vehicle="mass").values, START + SPEED * t,
                       rtol=0, atol=1e-9)
    assert ds["vehicle_position"].attrs["units"] == "m"
    assert "front contact" in ds["vehicle_position"].attrs["long_name"]
    assert (float(ds["deck_start"].values[0]), float(ds["deck_end"].values[0])) == \
        (DECK_START, DECK_END)
    # the static force of the sprung mass is its weight, M g (5750 kg, g = 9.81 m/s²)
    assert float(ds["contact_static_force"].values[0]) == pytest.approx(5750 * 9.81, rel=1e-12)


def test_every_axes_of_the_run_has_one_unit(run):
    figs = figures(run.dataset)
    assert {"bridge_displacement", "bridge_acceleration", "contact_force",
            "vehicle_acceleration"} <= set(figs)
    want = {"bridge_displacement": "m", "bridge_acceleration": "m/s²",
            "contact_force": "N", "vehicle_acceleration": "m/s²"}
    for name, unit in want.items():
        for ax in figs[name].axes:
            m = LABEL.match(ax.get_ylabel())
            assert m is not None and m.group(1) == unit, (name, ax.get_ylabel())


def test_time_plots_show_the_position_and_the_deck(run):
    for name, fig in figures(run.dataset).items():
        top = fig.axes[0]
        sec = [c for c in top.child_axes if "front contact" in c.get_xlabel()]
        assert len(sec) == 1, name
        forward, inverse = sec[0]._functions
        for tt in (0.1, 0.6, 1.1):
            assert forward(np.array([tt]))[0] == pytest.approx(START + SPEED * tt, abs=1e-9)
            assert inverse(np.array([START + SPEED * tt]))[0] == pytest.approx(tt, abs=1e-9)
        for ax in fig.axes:
            lines = {ln.get_gid(): ln.get_xdata()[0] for ln in ax.get_lines()
                     if str(ln.get_gid()).startswith("deck_")}
            # by hand: the front contact reaches the deck start, the last (the same) its end
            assert lines["deck_enters"] == pytest.approx((DECK_START - START) / SPEED, abs=1e-9)
            assert lines["deck_leaves"] == pytest.approx((DECK_END - START) / SPEED, abs=1e-9)


def test_contact_axes_show_the_static_force(run):
    fig = figures(run.dataset)["contact_force"]
    assert len(fig.axes) == 1       # one axle
    static = [ln for ln in fig.axes[0].get_lines() if ln.get_gid() == "static"]
    assert len(static) == 1
    assert static[0].get_ydata()[0] == pytest.approx(5750 * 9.81, rel=1e-12)


# -- synthetic datasets -------------------------------------------------------------------------

def _contact_dataset():
    """Two vehicles, three axles, six contacts; lift-off set by hand on two of them."""
    t = np.arange(11) * 0.1
    names = ["truck/tyre1_left", "truck/tyre1_right", "truck/tyre2_left", "truck/tyre2_right",
             "car/front_left", "car/front_right"]
    axles = ["truck/axle1", "truck/axle1", "truck/axle2", "truck/axle2", "car/axle1",
             "car/axle1"]
    f = np.full((11, 6), 1.0e4)
    f[3:5, 0] = -10.0        # samples 3-4: t = 0.3-0.4 s
    f[8, 0] = -1.0           # sample 8: t = 0.8 s
    f[0:2, 5] = -5.0         # samples 0-1 (the span is clipped at t = 0)
    return xr.Dataset({"contact_force": (("time", "contact"), f, {"units": "N"}),
                       "contact_static_force": ("contact", [3e4, 3e4, 4e4, 4e4, 5e3, 5e3])},
                      coords={"time": t, "contact": names, "contact_axle": ("contact", axles)})


def _same_spans(got, want) -> bool:
    """The same spans (s) to 1e-12 s."""
    return len(got) == len(want) and (not want or np.allclose(
        np.array(got, float), np.array(want, float), rtol=0, atol=1e-12))


def test_lift_off_spans_by_hand():
    t = np.arange(11) * 0.1
    f = _contact_dataset()["contact_force"].values
    assert _same_spans(lift_off_spans(t, f[:, 0]), [(0.25, 0.45), (0.75, 0.85)])
    assert _same_spans(lift_off_spans(t, f[:, 5]), [(0.0, 0.15)])
    assert lift_off_spans(t, f[:, 1]) == []


def test_contact_forces_one_axes_per_axle_with_lift_off_shaded_and_counted():
    ds = _contact_dataset()
    fig = contact_figure(ds)
    axes = fig.axes
    assert [ax.get_title(loc="left").split(":")[0] for ax in axes] == \
        ["truck/axle1", "truck/axle2", "car/axle1"]
    assert [len([ln for ln in ax.get_lines() if ln.get_gid() is None and
                 ln.get_label()[0] != "_"]) for ax in axes] == [2, 2, 2]
    statics = [sorted(ln.get_ydata()[0] for ln in ax.get_lines() if ln.get_gid() == "static")
               for ax in axes]
    assert statics == [[3e4, 3e4], [4e4, 4e4], [5e3, 5e3]]
    spans = [sorted((p.get_x(), p.get_x() + p.get_width()) for p in ax.patches
                    if p.get_gid() == "lift_off") for ax in axes]
    assert _same_spans(spans[0], [(0.25, 0.45), (0.75, 0.85)])
    assert spans[1] == [] and _same_spans(spans[2], [(0.0, 0.15)])
    assert [ax.get_title(loc="left").split(": ")[1] for ax in axes] == \
        ["lift-off 2×", "no lift-off", "lift-off 1×"]


def test_without_axles_the_contacts_group_by_name():
    ds = _contact_dataset().drop_vars("contact_axle")
    titles = [ax.get_title(loc="left").split(":")[0] for ax in contact_figure(ds).axes]
    assert titles == ["truck/tyre1", "truck/tyre2", "car/front"]


def test_an_older_dataset_of_13_mixed_dofs_is_split_by_unit_and_drawn_whole():
    """Before CF-1.10 one variable held m and rad ("m/s² or rad/s²"); every DOF is drawn,
    translations and rotations on separate axes, with distinct styles and a legend each."""
    t = np.linspace(0, 1, 5)
    dofs = [f"v/b{i}.z" for i in range(8)] + [f"v/b{i}.pitch" for i in range(5)]
    units = ["m"] * 8 + ["rad"] * 5
    ds = xr.Dataset({"vehicle_acceleration": (("time", "vehicle_dof"),
                                              np.outer(t, np.arange(13.0)),
                                              {"units": "m/s² or rad/s²"})},
                    coords={"time": t, "vehicle_dof": dofs,
                            "vehicle_dof_unit": ("vehicle_dof", units)})
    fig = figures(ds)["vehicle_acceleration"]
    assert [LABEL.match(ax.get_ylabel()).group(1) for ax in fig.axes] == ["m/s²", "rad/s²"]
    drawn = [[ln.get_label() for ln in ax.get_lines()] for ax in fig.axes]
    assert drawn == [dofs[:8], dofs[8:]]
    for ax in fig.axes:
        styles = {(ln.get_color(), ln.get_linestyle()) for ln in ax.get_lines()}
        assert len(styles) == len(ax.get_lines())
        assert [x.get_text() for x in ax.get_legend().get_texts()] == \
            [ln.get_label() for ln in ax.get_lines()]


def test_a_vehicle_against_the_lane_enters_at_the_deck_end():
    t = np.linspace(0.0, 4.0, 41)
    span = 3.0
    ds = xr.Dataset({"vehicle_position": (("time", "vehicle"), (40.0 - 10.0 * t)[:, None])},
                    coords={"time": t, "vehicle": ["v"], "deck_start": ("vehicle", [5.0]),
                            "deck_end": ("vehicle", [30.0]),
                            "vehicle_contact_span": ("vehicle", [span])})
    # by hand: front at 30 m after 1 s; the last contact passes 5 m when the front is at 2 m
    marks = deck_times(ds)
    assert [w for w, _ in marks] == ["enters", "leaves"]
    assert [x for _, x in marks] == pytest.approx([1.0, 3.8], abs=1e-12)


def test_force_outputs_get_one_axes_per_unit_and_envelopes_one_per_component():
    t = np.linspace(0, 1, 6)
    st = np.arange(4.0)
    ds = xr.Dataset(
        {"force": (("time", "force_output"), np.outer(t, [1.0, 2.0, 3.0])),
         "force_static": (("time", "force_output"), np.outer(t, [0.5, 1.0, 1.5])),
         "deck_max": (("deck_station", "deck_component"), np.ones((4, 2))),
         "deck_min": (("deck_station", "deck_component"), -np.ones((4, 2))),
         "deck_dead": (("deck_station", "deck_component"), np.zeros((4, 2)))},
        coords={"time": t, "force_output": ["N1", "M1", "N2"],
                "force_output_unit": ("force_output", ["N", "N m", "N"]),
                "deck_station": st, "deck_component": ["N", "My"],
                "deck_unit": ("deck_component", ["N", "N m"])})
    figs = figures(ds)
    assert set(figs) == {"force", "deck_envelope"}
    force_axes = figs["force"].axes
    assert [LABEL.match(ax.get_ylabel()).group(1) for ax in force_axes] == ["N", "N·m"]
    # each output with its static companion: N1, N2 on the first axes, M1 on the second
    assert [len(ax.get_lines()) for ax in force_axes] == [4, 2]
    assert [LABEL.match(ax.get_ylabel()).group(1) for ax in figs["deck_envelope"].axes] == \
        ["N", "N·m"]


# -- the stacked layout: everything inside the figure, nothing over a neighbour ------------------

@st.composite
def _stacked_dataset(draw):
    """A run-like dataset for the stacked figures: contacts in 1-7 axles, vehicle DOFs (up to
    30: a legend beside the axes), values of any magnitude (tick labels of any width), names
    of any length, a moving vehicle for the position axis on top."""
    n_t = draw(st.integers(5, 60))
    t = np.linspace(0.0, draw(st.floats(0.5, 400.0)), n_t)
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    word = st.text(alphabet="abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=18)
    axles = draw(st.integers(1, 7))
    contacts, axle_of = [], []
    for a in range(axles):
        for side in draw(st.sampled_from([["left", "right"], ["c"], ["l", "m", "r"]])):
            contacts.append(f"{draw(word)}{a}/tyre_{side}")
            axle_of.append(f"v/axle{a + 1}")
    scale = 10.0 ** draw(st.integers(-9, 9))
    offset = draw(st.sampled_from([0.0, 1.0, 1.0e3])) * scale
    force = offset + scale * rng.standard_normal((n_t, len(contacts)))
    dofs = [f"{draw(word)}/b{i}.z" for i in range(draw(st.integers(1, 30)))]
    dofs = list(dict.fromkeys(dofs))
    acc = 10.0 ** draw(st.integers(-6, 6)) * rng.standard_normal((n_t, len(dofs)))
    speed = draw(st.floats(1.0, 60.0))
    return xr.Dataset(
        {"contact_force": (("time", "contact"), force, {"units": "N"}),
         "contact_static_force": ("contact", np.full(len(contacts), offset)),
         "vehicle_acceleration": (("time", "vehicle_dof"), acc, {"units": "m s-2"}),
         "vehicle_position": (("time", "vehicle"), (speed * t)[:, None], {"units": "m"})},
        coords={"time": t, "contact": contacts, "contact_axle": ("contact", axle_of),
                "vehicle_dof": dofs, "vehicle": ["v"], "deck_start": ("vehicle", [1.0]),
                "deck_end": ("vehicle", [speed * t[-1] * 0.8]),
                "vehicle_contact_span": ("vehicle", [0.0])})


def _drawn_texts(fig):
    """(Text artist, its extent in pixels) of every non-empty text that a draw of ``fig``
    draws (recorded as it is drawn: a tick outside the view keeps its label object, undrawn)."""
    from unittest import mock

    from matplotlib.text import Text
    drawn, draw = [], Text.draw

    def recording_draw(self, renderer):
        draw(self, renderer)
        if self.get_visible() and self.get_text().strip():
            drawn.append((self, self.get_window_extent(renderer)))

    with mock.patch.object(Text, "draw", recording_draw):
        fig.canvas.draw()
    return drawn


@settings(max_examples=8, deadline=None)
@given(ds=_stacked_dataset())
def test_stacked_figures_keep_every_text_inside_and_off_the_neighbours(ds):
    """The reference: the extents of the texts a draw draws, read from matplotlib (independent
    of how plotkit.stack_layout found its margins)."""
    for name in ("contact_force", "vehicle_acceleration"):
        fig = figures(ds)[name]
        frame, axes = fig.bbox, fig.axes
        texts = _drawn_texts(fig)
        for text, box in texts:
            assert box.x0 >= frame.x0 - 1 and box.x1 <= frame.x1 + 1, (name, text.get_text())
            assert box.y0 >= frame.y0 - 1 and box.y1 <= frame.y1 + 1, (name, text.get_text())
        for upper, lower in zip(axes, axes[1:]):
            assert lower.bbox.y1 < upper.bbox.y0
            for text, box in texts:
                # what the lower axes draws above its frame (titles, the power of ten of its y
                # axis) stays below the upper axes' frame
                if text.axes is lower and box.y0 >= lower.bbox.y1 - 1:
                    assert box.y1 <= upper.bbox.y0 + 1, (name, text.get_text())
        for ax in axes:    # the y label is left of the tick labels, which are left of the frame
            label = ax.yaxis.label.get_window_extent(fig.canvas.get_renderer())
            ticks = [box for text, box in texts
                     if text in ax.yaxis.get_ticklabels() and text.axes is ax]
            assert all(label.x1 <= box.x0 + 1 and box.x1 <= ax.bbox.x0 + 1 for box in ticks)
