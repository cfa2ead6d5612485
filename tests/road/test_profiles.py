"""Road profiles (issue 16): deterministic events, measured files, composition, windows.

Every shape is checked against its closed form written again here (not imported), its r′
against a central difference of that closed form's r and its r″ against one of r′; the
interpolated table against the closed form within the profile's stated error bound."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vbgen.errors import InputError
from vbgen.road.roughness import build_profile, parse_roughness, roughness_spec_from_dict
from vbgen.yamlio import Node

DECK = (12.0137, 30.0371)     # deck stations that fall between table nodes
A = 0.2                       # default transition (no patch length given)


def S(x):
    """Quintic smoothstep, written again: 6x⁵ − 15x⁴ + 10x³ on [0, 1]."""
    x = min(max(x, 0.0), 1.0)
    return 6 * x**5 - 15 * x**4 + 10 * x**3


def S_int(x):
    """∫₀ˣ S, written again."""
    if x <= 0:
        return 0.0
    if x >= 1:
        return x - 0.5
    return x**6 - 3 * x**5 + 2.5 * x**4


def edge(s, c, a=A):
    return S((s - c) / a + 0.5)


# the closed forms r(s) of each shape, as docs/roughness.md defines them
CASES = {
    "step": ({"type": "step", "at": 10.0137, "height": -0.02},
             lambda s: -0.02 * edge(s, 10.0137)),
    "ramp": ({"type": "ramp", "at": 10.0137, "height": 0.05, "length": 2.0},
             lambda s: 0.05 / 2.0 * A * (S_int((s - 10.0137) / A + 0.5)
                                          - S_int((s - 12.0137) / A + 0.5))),
    "cosine_bump": ({"type": "cosine_bump", "at": 10.0137, "height": 0.03, "length": 0.8},
                    lambda s: 0.015 * (1 + math.cos(2 * math.pi * (s - 10.0137) / 0.8))
                    if abs(s - 10.0137) <= 0.4 else 0.0),
    "pothole": ({"type": "pothole", "at": 10.0137, "depth": 0.04, "length": 0.6},
                lambda s: -0.04 * (edge(s, 9.7137) - edge(s, 10.3137))),
    "plank": ({"type": "plank", "at": 10.0137, "thickness": 0.025, "length": 0.3},
              lambda s: 0.025 * (edge(s, 9.8637) - edge(s, 10.1637))),
    "joint": ({"type": "joint", "at": 10.0137, "gap": 0.08, "step": 0.01},
              # a dip of the tyre's sagitta g²/(8·0.3) over max(g, transition) = 0.2 m
              lambda s: 0.01 * edge(s, 10.0137)
              - 0.08**2 / 2.4 * S(1 - 2 * abs(s - 10.0137) / 0.2)),
    "sine": ({"type": "sine", "amplitude": 0.004, "wavelength": 3.0, "phase": 0.3},
             lambda s: 0.004 * math.sin(2 * math.pi * s / 3.0 + 0.3)),
    "sine_windowed": ({"type": "sine", "at": 5.0137, "amplitude": 0.004, "wavelength": 3.0,
                       "length": 9.0},
                      lambda s: 0.004 * math.sin(2 * math.pi * (s - 5.0137) / 3.0)
                      * (edge(s, 5.0137) - edge(s, 14.0137))),
    "settlement_start": ({"type": "settlement", "from_bridge_end": "start", "depth": 0.03,
                          "length": 6.0},
                         lambda s: -0.03 * (A / 6.0 * (S_int((s - DECK[0] + 6.0) / A + 0.5)
                                                      - S_int((s - DECK[0]) / A + 0.5))
                                            - edge(s, DECK[0]))),
    "settlement_end": ({"type": "settlement", "from_bridge_end": "end", "depth": 0.03,
                        "length": 6.0},
                       lambda s: -0.03 * (edge(s, DECK[1])
                                          - A / 6.0 * (S_int((s - DECK[1]) / A + 0.5)
                                                       - S_int((s - DECK[1] - 6.0) / A + 0.5)))),
}


def profile_of(block, deck=DECK):
    return build_profile(roughness_spec_from_dict(block), deck)


@pytest.fixture(scope="module")
def profiles():
    return {name: profile_of({"events": [ev], "length": 40.0}) for name, (ev, _) in CASES.items()}


def central(f, s, step):
    return (f(s + step) - f(s - step)) / (2 * step)


@pytest.mark.parametrize("name", sorted(CASES))
@settings(max_examples=40, deadline=None)
@given(u=st.floats(0.0, 1.0))
def test_shape_closed_form(profiles, name, u):
    """exact() = the closed form; r′, r″ = central differences of r, r′ (step 1e-5 m: the
    difference's error is ~f‴·1e-10 against round-off ~1e-16/1e-5)."""
    ev, r = CASES[name]
    prof = profiles[name]
    # mostly near the event (where it varies), sometimes anywhere on the road
    s = 0.5 + 39.0 * u if u < 0.2 else 3.0 + 30.0 * (u - 0.2) / 0.8
    r0, r1, r2 = (x[0] for x in prof.exact(np.array([s]), "left"))
    assert r0 == pytest.approx(r(s), abs=1e-15)
    h = 1e-5
    assert r1 == pytest.approx(central(r, s, h), abs=1e-6 + 1e-6 * abs(r1))

    def d1(x):
        return prof.exact(np.array([x]), "left")[1][0]
    # the cosine bump's r″ jumps at its ends: a difference across an end is not its r″
    if name == "cosine_bump" and min(abs(s - 10.0137 - 0.4), abs(s - 10.0137 + 0.4)) < 2 * h:
        return
    assert r2 == pytest.approx(central(d1, s, h), abs=2e-4 + 1e-5 * abs(r2))


@pytest.mark.parametrize("name", sorted(CASES))
def test_interpolant_within_error_bound(profiles, name):
    """evaluate() (the table the vehicles use) against exact() at random points between the
    table nodes, within error_bound() for r, r′ and r″."""
    prof = profiles[name]
    rng = np.random.default_rng(abs(hash(name)) % 2**32)
    s = np.concatenate([rng.uniform(0, 40, 4000), rng.uniform(9, 11, 4000),
                        rng.uniform(DECK[0] - 7, DECK[0] + 1, 2000),
                        rng.uniform(DECK[1] - 1, DECK[1] + 7, 2000)])
    got = prof.evaluate(s, "left")
    want = prof.exact(s, "left")
    bound = prof.error_bound()
    for g, w, b in zip(got, want, bound):
        assert np.max(np.abs(g - w)) <= b + 1e-15
    # and the bound is informative: r″ good to 3 % of its peak (cosine bump: its r″ jump)
    if name != "cosine_bump":
        assert bound[2] <= 0.03 * np.max(np.abs(want[2])) + 1e-12


def test_random_plus_events_leaves_random_part_unchanged():
    """A random block with events: the table minus the events' closed forms is the random
    profile of the same block without events (same coefficients, refined grid)."""
    base = {"psd": "iso8608", "class": "C", "length": 64.0, "points": 512, "seed": 5,
            "tracks": "independent"}
    plain = build_profile(roughness_spec_from_dict(base))
    ev = dict(CASES["pothole"][0], tracks="left")
    prof = profile_of(dict(base, events=[ev]))
    np.testing.assert_array_equal(prof.coeffs, plain.coeffs)
    q = round(plain.h / prof.h)
    assert q >= 2 and plain.h == pytest.approx(q * prof.h, rel=1e-14)
    s = np.arange(prof.table.shape[1]) * prof.h
    pot = CASES["pothole"][1]
    r_ev = np.array([pot(x) for x in s])
    left = prof.table[0, :, 0] - r_ev
    # the plain profile's nodes are every q-th refined node (FFT of another size: round-off)
    np.testing.assert_allclose(left[::q], plain.table[0, :, 0], rtol=0, atol=1e-14)
    # the right track has no event: it is the random part alone
    np.testing.assert_allclose(prof.table[1, ::q, 0], plain.table[1, :, 0], rtol=0, atol=1e-14)
    far = np.array([30.0, 50.0])
    np.testing.assert_allclose(prof.evaluate(far, "left")[0], plain.evaluate(far, "left")[0],
                               rtol=0, atol=1e-12)


def test_left_and_right_events_differ():
    """A pothole under the left wheel only and a plank under the right: each track carries its
    own event and nothing of the other's."""
    block = {"events": [dict(CASES["pothole"][0], tracks="left"),
                        dict(CASES["plank"][0], at=20.0137, tracks="right")], "length": 40.0}
    prof = profile_of(block)
    s = np.linspace(8, 22, 1401)
    left, right = prof.exact(s, "left")[0], prof.exact(s, "right")[0]
    pot, plank = CASES["pothole"][1], CASES["plank"][1]
    np.testing.assert_allclose(left, [pot(x) for x in s], atol=1e-15)
    np.testing.assert_allclose(right, [plank(x - 10.0) for x in s], atol=1e-15)
    assert left.min() == pytest.approx(-0.04) and right.max() == pytest.approx(0.025)


def test_limit_to_deck_window():
    """limit_to: deck multiplies the random part by the window (1 on the deck away from its
    ends, 0 on the approaches); approaches is 1 − window."""
    base = {"psd": "eq5", "Ar": 20e-6, "length": 64.0, "points": 512, "seed": 2}
    plain = build_profile(roughness_spec_from_dict(base))
    deck = profile_of(dict(base, limit_to="deck"))
    appr = profile_of(dict(base, limit_to="approaches"))
    s = np.array([5.0, 11.0, 20.0, 29.0, 35.0, 60.0])
    w = np.array([edge(x, DECK[0]) - edge(x, DECK[1]) for x in s])
    r = plain.exact(s)[0]
    np.testing.assert_allclose(deck.exact(s)[0], w * r, atol=1e-15)
    np.testing.assert_allclose(appr.exact(s)[0], (1 - w) * r, atol=1e-15)
    got = deck.evaluate(s, "left")[0]
    np.testing.assert_allclose(got, w * r, atol=deck.error_bound()[0])
    assert np.all(got[[0, 1, 4, 5]] == 0.0) and np.all(w[[2, 3]] == 1.0)


# -- measured files ---------------------------------------------------------------------------

def measured(tmp_path: Path, text: str, **opts) -> object:
    path = tmp_path / "road.csv"
    path.write_text(text, encoding="utf-8")
    block = {"file": dict({"path": "road.csv"}, **opts)}
    return parse_roughness(Node(str(tmp_path / "scenario.yaml"), block, "roughness", 3),
                           tmp_path)


def test_measured_round_trip(tmp_path):
    """A file of z = 3 mm·sin(2πs/4) + 2 mm·cos(2πs/1.5) (left) in mm with 0.05 m spacing, read
    back by the cubic spline: r, r′, r″ within the spline's error for this spacing
    (h⁴·max|f⁗|·5/384 for r: 4e-7 m here; tolerances 2e-6 m, 1e-4, 5e-3 1/m)."""
    s = np.arange(0.0, 50.0 + 1e-9, 0.05)

    def f(x, k=0):
        w1, w2 = 2 * np.pi / 4, 2 * np.pi / 1.5
        return (3e-3 * w1**k * np.sin(w1 * x + k * np.pi / 2)
                + 2e-3 * w2**k * np.cos(w2 * x + k * np.pi / 2))
    rows = "\n".join(f"{a:.6f},{1e3 * f(a):.9f},{-1e3 * f(a):.9f}" for a in s)
    spec = measured(tmp_path, "s [m], left [mm], right [mm]\n" + rows + "\n")
    prof = build_profile(spec)
    assert prof.length == pytest.approx(50.0)
    x = np.random.default_rng(3).uniform(0.2, 49.8, 3000)
    for tol, k in ((2e-6, 0), (1e-4, 1), (5e-3, 2)):
        assert np.max(np.abs(prof.evaluate(x, "left")[k] - f(x, k))) < tol
        assert np.max(np.abs(prof.evaluate(x, "right")[k] + f(x, k))) < tol
    # the table against the spline itself, within the stated bound
    for g, w, b in zip(prof.evaluate(x, "left"), prof.exact(x, "left"), prof.error_bound()):
        assert np.max(np.abs(g - w)) <= b


def test_measured_detrend_patch_and_units(tmp_path):
    """detrend: linear removes a + b·s exactly; patch_length ℓ replaces z by its moving average
    (for sin(ks): sinc factor sin(kℓ/2)/(kℓ/2)); units: mm from the block's key."""
    s = np.arange(-0.5, 30.0 + 1e-9, 0.02)       # from before s = 0: the patch needs ℓ/2
    k = 2 * np.pi / 2.0
    z = 1e3 * (0.01 + 0.002 * s + 1e-3 * np.sin(k * s))           # in mm
    text = "# station elevation\n" + "\n".join(f"{a:.5f} {b:.9f}" for a, b in zip(s, z))
    spec = measured(tmp_path, text, units="mm", detrend="linear", patch_length=0.5)
    prof = build_profile(spec)
    x = np.linspace(2.0, 28.0, 500)
    # the least-squares line of the data removes the trend; the sine's own mean slope is ~0
    fit = np.polyfit(s, z * 1e-3, 1)                  # numpy's own least-squares line
    want = (1e-3 * np.sin(k * x) * math.sin(k * 0.25) / (k * 0.25)
            - (np.polyval(fit, x) - (0.01 + 0.002 * x)))
    assert np.max(np.abs(prof.evaluate(x, "left")[0] - want)) < 1e-6
    assert prof.length == pytest.approx(30.0 - 0.25)


HOSTILE = {
    "non_monotonic": ("s,z\n0,0\n1,0\n2,0\n1.5,0\n3,0\n4,0\n5,0\n", 5, "does not increase"),
    "nan": ("0 0\n1 0\n2 nan\n3 0\n4 0\n5 0\n6 0\n", 3, "not a finite number"),
    "text": ("0 0\n1 0\n2 0\n3 x\n4 0\n5 0\n6 0\n", 4, "not a finite number"),
    "too_few": ("0 0\n1 0\n2 0\n", 3, "data line"),
    "short_row": ("s,left,right\n0,0,0\n1,0\n2,0,0\n3,0,0\n4,0,0\n5,0,0\n", 3, "field"),
    "four_columns": ("0 0 0 0\n1 0 0 0\n2 0 0 0\n3 0 0 0\n4 0 0 0\n5 0 0 0\n", 1,
                     "cannot tell the columns"),
    "late_start": ("2 0\n3 0\n4 0\n5 0\n6 0\n7 0\n", 1, "starts at lane station 2"),
    "bad_unit": ("s [m], z [inch]\n0,0\n1,0\n2,0\n3,0\n4,0\n5,0\n", 1, "not understood"),
    "empty": ("# only a comment\n", None, "no data"),
}


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_hostile_files_refused_with_file_and_line(tmp_path, name):
    text, line, words = HOSTILE[name]
    with pytest.raises(InputError) as info:
        measured(tmp_path, text)
    (p,) = info.value.problems
    assert p.file == "road.csv" and p.line == line and words in p.message


def test_missing_column_and_file(tmp_path):
    with pytest.raises(InputError) as info:
        measured(tmp_path, "s,a,b\n" + "".join(f"{i},0,0\n" for i in range(8)),
                 columns={"s": "s", "left": "a", "right": "zr"})
    assert "no column 'zr'" in str(info.value) and info.value.problems[0].line == 1
    with pytest.raises(InputError, match="does not exist"):
        parse_roughness(Node(str(tmp_path / "sc.yaml"), {"file": "nowhere.csv"}, "roughness", 2),
                        tmp_path)


def test_measured_too_short_for_the_run(tmp_path):
    """check_covers names the data file and its last line."""
    spec = measured(tmp_path, "".join(f"{i} 0\n" for i in range(11)))
    prof = build_profile(spec)
    prof.check_covers(10.0)
    with pytest.raises(InputError) as info:
        prof.check_covers(25.0, "vehicle 'car'")
    p = info.value.problems[0]
    assert (p.file, p.line) == ("road.csv", 11) and "vehicle 'car' needs 25 m" in p.message


# -- block errors -------------------------------------------------------------------------------

@pytest.mark.parametrize("event, words", [
    ({"type": "hole", "at": 1}, "unknown event type"),
    ({"type": "step", "height": 0.01}, "exactly one of 'at'"),
    ({"type": "step", "at": 1, "from_bridge_end": "start", "height": 0.01}, "exactly one"),
    ({"type": "step", "at": 1, "height": 0}, "must not be 0"),
    ({"type": "pothole", "at": 1, "depth": 0.02, "length": 0.1}, "shorter than its transition"),
    ({"type": "settlement", "at": 3, "depth": 0.02, "length": 5}, "placed at a bridge end"),
    ({"type": "plank", "at": 1, "thickness": 0.02, "length": 1, "tracks": "middle"},
     "unknown tracks"),
    ({"type": "ramp", "at": 1, "height": 0.02, "length": 1, "colour": 3}, "unknown key"),
])
def test_bad_events_refused(event, words):
    with pytest.raises(InputError, match=words):
        roughness_spec_from_dict({"events": [event]})


def test_bridge_end_needs_a_deck():
    spec = roughness_spec_from_dict({"events": [CASES["settlement_start"][0]]})
    with pytest.raises(InputError, match="needs a bridge"):
        build_profile(spec)


def test_old_blocks_unchanged_by_construction():
    """A block without the new keys takes the random path: the same table as before (numbers
    stored from the profile before issue 16), and psd still defaults to eq5."""
    spec = roughness_spec_from_dict({"Ar": 20e-6, "length": 64.0, "points": 64, "seed": 1})
    assert spec.psd == "eq5" and not spec.composed
    prof = build_profile(spec)
    assert prof.parts is None and prof.table.shape == (2, 257, 3)
    want = [prof.random_exact(np.array([x]))[0][0] for x in (0.0, 10.0, 33.25)]
    np.testing.assert_allclose(prof.table[0, [0, 40, 133], 0], want, atol=1e-14)
    np.testing.assert_allclose(prof.table[0, [0, 40, 133], 0], STORED, rtol=1e-12)


#: r at s = 0, 10, 33.25 m of {Ar: 20e-6, length: 64, points: 64, seed: 1}, stored from the
#: random path (its code was moved into _build_random by the road-profile change, unaltered)
STORED = [-0.0012281978672344803, 0.007756161257655473, 0.0027141940672177622]


# -- in a scenario ------------------------------------------------------------------------------

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "sprung_mass_beam"


def sprung_mass(roughness: dict, end: float = 0.05) -> dict:
    """The shipped sprung-mass example as a dict, with a roughness block and a short end."""
    from vbgen.yamlio import load_yaml
    data = load_yaml(EXAMPLE / "scenario.yaml").plain()
    data["roughness"] = roughness
    data["end"] = {"time": end}
    data.pop("outputs", None)
    return data


def test_simulate_with_a_sine_event():
    """The road r, r', r'' the vehicle's contact sees (through the profile object the vehicles
    use) is the analytic sine; a short run completes."""
    import vbgen
    from vbgen.study.scenario import load_scenario
    block = {"events": [{"type": "sine", "amplitude": 0.002, "wavelength": 5.0, "phase": 0.4}]}
    sc = load_scenario(sprung_mass(block), base_dir=EXAMPLE)
    veh = sc.vehicles[0]
    assert sc.roughness.length >= veh.lane.length
    for t in (0.0, 0.013, 0.037):
        cs = veh.contact_state(t)
        k = 2 * math.pi / 5.0
        arg = k * cs.s + 0.4
        np.testing.assert_allclose(cs.r, 0.002 * np.sin(arg), atol=1e-10)
        np.testing.assert_allclose(cs.dr, 0.002 * k * np.cos(arg) * veh.direction, atol=1e-8)
        np.testing.assert_allclose(cs.d2r, -0.002 * k * k * np.sin(arg), atol=1e-6)
    res = vbgen.simulate(sprung_mass(block), base_dir=EXAMPLE, progress=False)
    assert res.summary.get("complete", True)


def test_scenario_events_from_the_bridge_end_and_short_file(tmp_path):
    """from_bridge_end uses the lane's deck stations (approach 5 m, bridge 25 m); a measured
    file shorter than the run is refused at the file's last line."""
    from vbgen.study.scenario import load_scenario
    block = {"events": [{"type": "step", "from_bridge_end": "end", "offset": 1.0,
                         "height": 0.01}], "limit_to": "deck"}
    sc = load_scenario(sprung_mass(block), base_dir=EXAMPLE)
    r = sc.roughness.evaluate(np.array([30.8, 31.2]), "left")[0]
    np.testing.assert_allclose(r, [0.0, 0.01], atol=1e-15)
    (tmp_path / "short.csv").write_text("".join(f"{i} 0\n" for i in range(12)), encoding="utf-8")
    data = sprung_mass({"file": str(tmp_path / "short.csv")}, end=1.0)
    with pytest.raises(InputError) as info:
        load_scenario(data, base_dir=EXAMPLE)
    p = info.value.problems[0]
    assert p.line == 12 and p.file.endswith("short.csv") and "needs" in p.message


def test_sweep_can_vary_an_event_key():
    """A sweep axis path into the events list resolves in a base scenario that has it."""
    from vbgen.study.sweep import _expand_path, parse_path, set_path
    base = sprung_mass({"events": [{"type": "step", "at": 10.0, "height": 0.01}]})
    paths, why = _expand_path(base, parse_path("roughness.events[0].height"))
    assert why is None and paths == [("roughness", "events", 0, "height")]
    set_path(base, paths[0], -0.02)
    from vbgen.study.scenario import load_scenario
    sc = load_scenario(base, base_dir=EXAMPLE)
    assert sc.roughness.evaluate(np.array([11.0]), "left")[0][0] == pytest.approx(-0.02)


def test_roughness_command_writes_a_composed_profile(tmp_path, capsys):
    """vbgen roughness on a block with events and --deck: the CSV holds the table's nodes, and
    its r is the closed form of the settlement at the deck start (its random part is none)."""
    from vbgen.cli import main
    (tmp_path / "road.yaml").write_text(
        "roughness:\n  length: 40\n  events:\n"
        "    - {type: settlement, from_bridge_end: start, depth: 0.03, length: 6.0}\n",
        encoding="utf-8")
    out = tmp_path / "out"
    assert main(["roughness", str(tmp_path / "road.yaml"), "--deck", str(DECK[0]),
                 str(DECK[1]), "-o", str(out)]) == 0
    data = np.loadtxt(out / "roughness.csv", delimiter=",", skiprows=1)
    sett = CASES["settlement_start"][1]
    pick = data[::97]
    np.testing.assert_allclose(pick[:, 1], [sett(x) for x in pick[:, 0]], atol=1e-12)
    assert (out / "roughness.png").stat().st_size > 1000
    assert "settlement at 12.0137 m" in capsys.readouterr().out
    assert main(["roughness", str(tmp_path / "road.yaml"), "-o", str(tmp_path / "o2")]) == 2
