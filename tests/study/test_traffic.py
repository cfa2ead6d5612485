"""The ``traffic:`` block (vbgen.study.traffic, docs/traffic.md): random valid blocks are
parsed and realised on the two lanes of examples/ss_beam_3d (130 m each: 50 m approach, 30 m
deck, 50 m exit) and held to oracles written here, not taken from the module:

* the gap rule, by the positions of leader and follower at many times while both are on the
  lane (vehicle length = the span of the contacts' x, from the module's contact_positions);
* the entry and speed rules against the vehicles as drawn (the module's draw generator, fed
  with the generator the documented seeding gives): speeds never above the drawn one, a
  slowed vehicle exactly at the gap limit where its leader leaves, a delayed one exactly at it
  on entry, the first vehicle after the duration would enter at or after it;
* determinism, a lane added at the end leaving the others alone, the CSV round trip bit for
  bit;
* with 5 000 vehicles, the sample statistics against scipy.stats (truncnorm, expon) and the
  largest-remainder split of ``vehicles: n`` computed here.

The shipped modules vbgen_generated.tractor_trailer (10 contacts over 16 m) and
vbgen_generated.two_axle_truck (4.5 m) are used through ``module:``, so nothing is compiled.
"""

from __future__ import annotations

import csv
import io
import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from ruamel.yaml import YAML
from scipy import stats

from vbgen.road.lanes import build_lanes
from vbgen.study import traffic as tr
from vbgen.study.scenario import shared_bridge
from vbgen.yamlio import load_yaml

ROOT = Path(__file__).resolve().parents[2]
BRIDGE = ROOT / "examples" / "ss_beam_3d" / "bridge.yaml"
MODULES = {"truck": "vbgen_generated.tractor_trailer", "van": "vbgen_generated.two_axle_truck"}


@pytest.fixture(scope="module")
def lanes():
    return {lane.name: lane for lane in build_lanes(shared_bridge(BRIDGE))}


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("traffic")


_counter = itertools.count()


def write_yaml(folder: Path, block) -> Path:
    """``{"traffic": block}`` as block-style YAML in a new file of ``folder``."""
    path = folder / f"scenario{next(_counter)}.yaml"
    if isinstance(block, str):
        path.write_text(block, encoding="utf-8")
    else:
        buf = io.StringIO()
        yaml = YAML()
        yaml.default_flow_style = False
        yaml.dump({"traffic": block}, buf)
        path.write_text(buf.getvalue(), encoding="utf-8")
    return path


def parse(folder: Path, block, lanes) -> tuple[tr.TrafficSpec | None, list]:
    problems: list = []
    spec = tr.parse_traffic(load_yaml(write_yaml(folder, block)), folder, lanes, True, problems)
    return spec, problems


def realised(folder: Path, block, lanes) -> tuple[tr.TrafficSpec, list]:
    spec, problems = parse(folder, block, lanes)
    assert not problems, "\n".join(map(str, problems))
    rows = tr.realise(spec, lanes, problems)
    assert not problems, "\n".join(map(str, problems))
    return spec, rows


def realised_or_none(folder: Path, block, lanes) -> list:
    """The rows of ``block``, or [] when no vehicle enters in its duration (the one problem a
    valid block may give: another seed or fewer lanes can leave a short duration empty)."""
    spec, problems = parse(folder, block, lanes)
    assert not problems, "\n".join(map(str, problems))
    rows = tr.realise(spec, lanes, problems)
    if not rows:
        assert [p.key for p in problems] == ["traffic.duration"], messages(problems)
        return []
    assert not problems, "\n".join(map(str, problems))
    return rows


def messages(problems) -> list[str]:
    return [str(p) for p in problems]


# -- oracles --------------------------------------------------------------------------------------

def params_vector(spec, row) -> np.ndarray:
    module = spec.types[row.type]
    p = np.array(module.PARAM_DEFAULTS, float)
    for name, value in row.parameters.items():
        p[list(module.PARAM_NAMES).index(name)] = value
    return p


def contact_span(spec, row) -> float:
    x = np.asarray(spec.types[row.type].contact_positions(params_vector(spec, row))[0], float)
    return float(x.max() - x.min())


def gap(t, lead, lead_len, follow) -> float:
    """Bumper-to-bumper gap (m) along the travel direction at time t: the leader's rear
    contact less the follower's front contact (fronts at travel distance u (t − t_entry))."""
    return (lead.speed * (t - lead.entry_time) - lead_len
            - follow.speed * (t - follow.entry_time))


def both_on_lane(lead, lead_len, follow, length) -> tuple[float, float]:
    """From the follower's entry to the leader's rear contact leaving the lane end."""
    return follow.entry_time, lead.entry_time + (length + lead_len) / lead.speed


def per_lane(rows) -> dict[str, list]:
    out: dict[str, list] = {}
    for r in rows:
        out.setdefault(r.lane, []).append(r)
    return out


def drawn(spec, k: int, n: int) -> list:
    """The first n vehicles lane entry k draws, by the documented seeding."""
    child = np.random.SeedSequence(spec.seed).spawn(len(spec.lanes))[k]
    return list(itertools.islice(tr._draws(spec, spec.lanes[k], np.random.default_rng(child)),
                                 n))


def check_gaps(spec, rows, lanes) -> None:
    for k, entry in enumerate(spec.lanes):
        queue = per_lane(rows).get(entry.name, [])
        length = lanes[entry.name].length
        for lead, follow in zip(queue, queue[1:]):
            lead_len = contact_span(spec, lead)
            t0, t1 = both_on_lane(lead, lead_len, follow, length)
            for t in np.linspace(t0, max(t0, t1), 41):
                assert gap(t, lead, lead_len, follow) >= entry.min_gap - 1e-9, (lead, follow, t)
            if follow.delayed:      # delayed no more than needed: at the gap on entry
                assert gap(t0, lead, lead_len, follow) == pytest.approx(entry.min_gap, abs=1e-7)
            if follow.slowed:       # slowed no more than needed: at the gap where it is least
                assert gap(t1, lead, lead_len, follow) == pytest.approx(entry.min_gap, abs=1e-7)


def check_against_draws(spec, rows, lanes) -> None:
    queues = per_lane(rows)
    for k, entry in enumerate(spec.lanes):
        queue = queues.get(entry.name, [])
        draws = drawn(spec, k, len(queue) + 1)
        prev = None
        for row, d in zip(queue, draws):
            assert row.type == d.mix.name and row.parameters == d.params
            assert row.direction == entry.direction and row.offset == entry.offset
            assert row.speed <= d.speed
            assert row.slowed == (row.speed < d.speed)
            nominal = d.headway if prev is None else prev.entry_time + d.headway
            assert row.entry_time >= nominal
            assert row.delayed == (row.entry_time > nominal)
            assert row.gross_weight == pytest.approx(
                float(np.sum(spec.types[row.type].static_contact_forces(d.p))), rel=1e-12)
            prev = row
        if spec.duration is not None:   # the next vehicle would enter at or after the end
            d = draws[len(queue)]
            if prev is None:
                t_next = d.headway
            else:
                t_next = max(prev.entry_time + d.headway,
                             prev.entry_time + (contact_span(spec, prev) + entry.min_gap)
                             / prev.speed)
            assert t_next >= spec.duration


def oracle_counts(spec, n: int) -> list[int]:
    """``vehicles: n`` by largest remainder over the lanes' mean flows, the means from scipy."""
    means = []
    for entry in spec.lanes:
        node = entry.headway.node.plain()
        if not isinstance(node, dict):
            means.append(float(node))
        elif node["distribution"] == "exponential":
            means.append(3600 / node["flow_per_hour"] if "flow_per_hour" in node else node["mean"])
        elif node["distribution"] == "uniform":
            means.append(0.5 * (node["min"] + node["max"]))
        elif node["distribution"] == "lognormal":
            means.append(node["mean"])
        elif node["sd"] == 0:
            means.append(node["mean"])
        else:
            a = (node["min"] - node["mean"]) / node["sd"]
            means.append(stats.truncnorm(a, np.inf, loc=node["mean"], scale=node["sd"]).mean())
    quotas = [n * (1 / m) / sum(1 / x for x in means) for m in means]
    counts = [math.floor(q) for q in quotas]
    for k in sorted(range(len(quotas)), key=lambda k: (counts[k] - quotas[k], k))[: n - sum(counts)]:
        counts[k] += 1
    return counts


def row_tuple(r) -> tuple:
    """A row without its id, floats as hex (bit for bit)."""
    return (r.type, r.lane, r.direction, r.offset.hex(), r.entry_time.hex(), r.speed.hex(),
            r.gross_weight.hex(), r.slowed, r.delayed,
            tuple(sorted((k, v.hex()) for k, v in r.parameters.items())))


# -- random valid blocks --------------------------------------------------------------------------

def sds(top: float):
    """A standard deviation: 0 (a fixed value) or one of 0.1 % … 100 % of ``top``."""
    return st.one_of(st.just(0.0), st.floats(top * 1e-3, top))


headways = st.one_of(
    st.builds(lambda f, m: {"distribution": "exponential", "flow_per_hour": f, "min": m},
              st.floats(200, 1500), st.floats(0, 2)),
    st.builds(lambda m: {"distribution": "exponential", "mean": m}, st.floats(2.5, 15)),
    st.builds(lambda m, s: {"distribution": "normal", "mean": m, "sd": s, "min": 0.5},
              st.floats(2, 12), sds(4)),
    st.builds(lambda m, s: {"distribution": "lognormal", "mean": m, "sd": s},
              st.floats(2, 12), sds(6)),
    st.builds(lambda a, w: {"distribution": "uniform", "min": a, "max": a + w},
              st.floats(0.2, 5), st.floats(0.1, 10)),
    st.floats(1.0, 12.0))
speeds = st.one_of(
    st.builds(lambda m, s: ("speed_kmh", {"distribution": "normal", "mean": m, "sd": s,
                                          "min": 20.0, "max": m + 30}),
              st.floats(40, 110), sds(15)),
    st.builds(lambda a, w: ("speed", {"distribution": "uniform", "min": a, "max": a + w}),
              st.floats(5, 25), st.floats(0.5, 10)),
    st.builds(lambda m, s: ("speed", {"distribution": "lognormal", "mean": m, "sd": s}),
              st.floats(8, 30), sds(5)),
    st.builds(lambda v: ("speed_kmh", v), st.floats(30, 110)))


@st.composite
def blocks(draw) -> dict:
    names = draw(st.sampled_from([["truck"], ["van"], ["truck", "van"], ["van", "truck"]]))
    mix = []
    for name in names:
        entry = {"name": name, "module": MODULES[name], "share": draw(st.floats(0.05, 5))}
        if draw(st.booleans()):
            entry["parameters"] = (
                {"Mv2": {"distribution": "normal", "mean": 29006.0, "sd": draw(sds(5e3)),
                         "min": 15000.0, "max": 45000.0}} if name == "truck" else
                {"Ms": {"distribution": "lognormal", "mean": 13500.0,
                        "sd": draw(sds(3e3))}, "kt": 7.5e5})
        mix.append(entry)
    entries = []
    for lane in draw(st.sampled_from([["lane1"], ["lane2"], ["lane1", "lane2"],
                                      ["lane2", "lane1"]])):
        key, speed = draw(speeds)
        entry = {"lane": lane, "direction": draw(st.sampled_from(["forward", "reverse"])),
                 "offset": draw(st.floats(-0.9, 0.9)), "headway": draw(headways), key: speed,
                 "min_gap": draw(st.floats(0, 20))}
        if len(names) == 2 and draw(st.booleans()):
            entry["shares"] = {names[0]: draw(st.floats(0, 3)), names[1]: draw(st.floats(0.1, 3))}
        entries.append(entry)
    block = {"seed": draw(st.integers(0, 2**40)), "mix": mix, "lanes": entries}
    if draw(st.integers(0, 3)):
        block["duration"] = draw(st.floats(10, 80))
    else:
        block["vehicles"] = draw(st.integers(1, 40))
    return block


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(block=blocks())
def test_random_blocks_keep_the_rules(block, work, lanes):
    spec, problems = parse(work, block, lanes)
    assert not problems, messages(problems)
    rows = tr.realise(spec, lanes, problems)
    if not rows:        # every lane's first headway reaches past the duration: a problem
        assert [p.key for p in problems] == ["traffic.duration"], messages(problems)
        assert all(drawn(spec, k, 1)[0].headway >= spec.duration
                   for k in range(len(spec.lanes)))
        return
    assert not problems, messages(problems)
    assert [r.id for r in rows] == list(range(len(rows)))
    assert [r.entry_time for r in rows] == sorted(r.entry_time for r in rows)
    for queue in per_lane(rows).values():
        times = [r.entry_time for r in queue]
        assert all(a < b for a, b in zip(times, times[1:]))
        assert all(0 <= t for t in times)
        if spec.duration is not None:
            assert all(t < spec.duration for t in times)
    if spec.n_vehicles is not None:
        assert len(rows) == spec.n_vehicles
        got = per_lane(rows)
        assert [len(got.get(e.name, [])) for e in spec.lanes] == oracle_counts(spec, len(rows))
    check_gaps(spec, rows, lanes)
    check_against_draws(spec, rows, lanes)
    check_determinism(work, block, lanes, rows)
    check_lane_added(work, block, lanes, rows)
    check_round_trip(work, block, lanes, rows)


def check_determinism(work, block, lanes, rows) -> None:
    assert tr.realise(parse(work, block, lanes)[0], lanes, []) == rows
    other = dict(block, seed=block["seed"] + 1)
    rows2 = realised_or_none(work, other, lanes)
    random_lanes = {e["lane"] for e in block["lanes"]
                    if isinstance(e["headway"], dict) and e["headway"].get("sd") != 0}
    if any(r.lane in random_lanes for r in rows):
        assert [row_tuple(r) for r in rows2] != [row_tuple(r) for r in rows]


def check_lane_added(work, block, lanes, rows) -> None:
    """A lane added at the end of ``lanes:`` leaves the others' vehicles alone (with
    ``vehicles: n`` the split changes, so the shorter queue is a prefix of the longer)."""
    entries = block["lanes"]
    if len(entries) == 2:
        fewer, more = dict(block, lanes=entries[:1]), block
        rows_fewer, rows_more = realised_or_none(work, fewer, lanes), rows
    else:
        spare = "lane2" if entries[0]["lane"] == "lane1" else "lane1"
        added = dict(entries[0], lane=spare, direction="forward", headway=3.0)
        fewer, more = block, dict(block, lanes=entries + [added])
        rows_fewer, rows_more = rows, realised_or_none(work, more, lanes)
    name = entries[0]["lane"]
    a = [row_tuple(r) for r in rows_fewer if r.lane == name]
    b = [row_tuple(r) for r in rows_more if r.lane == name]
    if "duration" in block:
        assert a == b
    else:
        n = min(len(a), len(b))
        assert a[:n] == b[:n]


def check_round_trip(work, block, lanes, rows) -> None:
    path = work / f"stream{next(_counter)}.csv"
    tr.write_stream(path, rows)
    replay = {"mix": block["mix"], "replay": path.name}
    spec, back = realised(work, replay, lanes)
    assert back == rows
    assert [row_tuple(r) for r in back] == [row_tuple(r) for r in rows]
    assert [r.id for r in back] == [r.id for r in rows]


# -- statistics of a large sample -----------------------------------------------------------------

def test_shifted_exponential_headways_and_type_shares(work, lanes):
    block = {"seed": 2024, "vehicles": 5000,
             "mix": [{"name": "truck", "module": MODULES["truck"], "share": 0.9},
                     {"name": "van", "module": MODULES["van"], "share": 2.1}],
             "lanes": [{"lane": "lane1", "speed_kmh": 80,
                        "headway": {"distribution": "exponential", "flow_per_hour": 600,
                                    "min": 1.5}}]}
    spec, rows = realised(work, block, lanes)
    assert len(rows) == 5000
    # equal speeds: nobody is slowed; (16 m + 5 m) / 22.2 m/s < 1.5 s: nobody is delayed, so
    # the entry times are the headways' running sum
    assert not any(r.slowed or r.delayed for r in rows)
    times = np.array([r.entry_time for r in rows])
    h = np.diff(np.concatenate([[0.0], times]))
    n, scale = len(h), 3600 / 600 - 1.5
    assert h.min() >= 1.5 and h.min() < 1.5 + 0.01
    assert abs(h.mean() - 6.0) < 4 * scale / math.sqrt(n)
    assert stats.kstest(h - 1.5, stats.expon(scale=scale).cdf).pvalue > 1e-4
    share = 0.9 / 3.0
    trucks = sum(r.type == "truck" for r in rows)
    assert abs(trucks / n - share) < 4 * math.sqrt(share * (1 - share) / n)
    summary = tr.stream_statistics(rows)
    assert summary["lanes"]["lane1"]["types"] == {"truck": trucks, "van": n - trucks}
    assert summary["lanes"]["lane1"]["mean_headway_s"] == pytest.approx(np.diff(times).mean())


def test_truncated_normal_speeds_and_lognormal_parameters(work, lanes):
    block = {"seed": 7, "vehicles": 5000,
             "mix": [{"name": "van", "module": MODULES["van"], "share": 1.0,
                      # cv 0.6: sigma = 0.555, where the slip sigma = sd/mean would give 0.6
                      "parameters": {"Ms": {"distribution": "lognormal", "mean": 13500.0,
                                            "sd": 8100.0}}}],
             # 12 s apart: a van (4.5 m) at ≥ 50 km/h has left the 130 m lane by then, so the
             # speeds are the drawn ones
             "lanes": [{"lane": "lane2", "direction": "reverse", "headway": 12.0,
                        "speed_kmh": {"distribution": "normal", "mean": 80, "sd": 15,
                                      "min": 50, "max": 100}}]}
    spec, rows = realised(work, block, lanes)
    assert not any(r.slowed or r.delayed for r in rows)
    assert all(r.direction == -1 for r in rows)
    kmh = np.array([r.speed for r in rows]) * 3.6
    assert kmh.min() >= 50 - 1e-9 and kmh.max() <= 100 + 1e-9
    ref = stats.truncnorm((50 - 80) / 15, (100 - 80) / 15, loc=80, scale=15)
    assert abs(kmh.mean() - ref.mean()) < 4 * ref.std() / math.sqrt(len(kmh))
    ms = np.array([r.parameters["Ms"] for r in rows])
    n = len(ms)
    assert abs(ms.mean() - 13500) < 4 * 8100 / math.sqrt(n)
    # the sample sd of a lognormal of sigma 0.55 scatters by ~2.2 % (kurtosis 11)
    assert ms.std(ddof=1) == pytest.approx(8100, rel=0.1)
    sigma = math.sqrt(math.log(1 + (8100 / 13500) ** 2))
    mu = math.log(13500) - sigma ** 2 / 2
    assert abs(np.log(ms).mean() - mu) < 4 * sigma / math.sqrt(n)
    assert abs(np.log(ms).std(ddof=1) - sigma) < 4 * sigma / math.sqrt(2 * n)
    gross = np.array([r.gross_weight for r in rows])
    van = spec.types["van"]
    weight0 = float(np.sum(van.static_contact_forces(np.array(van.PARAM_DEFAULTS, float))))
    # more sprung mass, more weight: 9.81 N per kg of Ms
    assert np.allclose(gross - weight0, 9.81 * (ms - 13500), rtol=1e-6, atol=1e-6)


def test_vehicles_split_by_largest_remainder(work, lanes):
    block = {"seed": 1, "vehicles": 7,
             "mix": [{"name": "van", "module": MODULES["van"], "share": 1.0}],
             "lanes": [{"lane": "lane1", "speed": 20.0, "headway": 6.0},
                       {"lane": "lane2", "speed": 20.0,
                        "headway": {"distribution": "exponential", "flow_per_hour": 300}}]}
    rows = realised(work, block, lanes)[1]
    # quotas 7·(1/6)/(1/6 + 1/12) = 4.67 and 2.33 → 5 and 2
    assert [sum(r.lane == name for r in rows) for name in ("lane1", "lane2")] == [5, 2]
    # a fixed headway: the lane's entry times are its multiples
    assert [r.entry_time for r in rows if r.lane == "lane1"] == [6.0, 12.0, 18.0, 24.0, 30.0]


# -- mistakes -------------------------------------------------------------------------------------

BAD = """\
traffic:
  seed: 42
  duration: 60.0
  vehicles: 20
  mix:
    - name: truck
      module: vbgen_generated.tractor_trailer
      share: 0.5
      parameters:
        Mv9: 3.0
        Mv2: {distribution: normal, mean: 29000, sd: 100, min: 40000, max: 30000}
    - {name: van, module: vbgen_generated.two_axle_truck, share: 0.5, colour: red}
  lanes:
    - lane: lane1
      shares: {truck: 1, bus: 1}
      headway: 0
      speed_kmh: 80
      min_gapp: 3
    - lane: lane9
      headway: {distribution: exponential, flow_per_hour: 600, min: 7.0}
      speed: {distribution: normal, mean: 20, sd: 1, min: 30}
    - lane: lane2
      headway: {distribution: exponentail, mean: 3}
      speed: {distribution: uniform, min: 0, max: 20}
"""


def test_every_mistake_of_a_block_is_reported_at_its_line(work, lanes):
    spec, problems = parse(work, BAD, lanes)
    assert spec is None
    msgs = messages(problems)
    file = str(work)
    expected = [
        (4, "[traffic.vehicles]", "both 'duration' and 'vehicles'"),
        (10, "[traffic.mix[0].parameters.Mv9]", "no parameter 'Mv9'"),
        (10, "[traffic.mix[0].parameters.Mv9]", "did you mean 'Mv"),
        (11, "[traffic.mix[0].parameters.Mv2.min]", "min = 40000 is above max = 30000"),
        (12, "[traffic.mix[1].colour]", "unknown key 'colour' in a mix entry"),
        (15, "[traffic.lanes[0].shares.bus]", "share of 'bus', which is not a mix name"),
        (16, "[traffic.lanes[0].headway]", "'headway' must be > 0, got 0"),
        (18, "[traffic.lanes[0].min_gapp]", "did you mean 'min_gap'?"),
        (19, "[traffic.lanes[1].lane]", "no lane 'lane9' in the bridge file"),
        (20, "[traffic.lanes[1].headway.min]", "does not exceed min = 7 s"),
        (21, "[traffic.lanes[1].speed.min]", "with probability"),
        (23, "[traffic.lanes[2].headway]", "did you mean 'exponential'?"),
        (24, "[traffic.lanes[2].speed.min]", "can come out ≤ 0"),
    ]
    for line, key, text in expected:
        assert any(m.startswith(file) and f":{line}: {key}" in m and text in m for m in msgs), \
            (line, key, text, msgs)
    assert all("Fix:" in m for m in msgs)
    assert len(msgs) == len(expected) - 1       # the Mv9 lines are one problem


@pytest.mark.parametrize("block, line, key, text", [
    ("traffic:\n  seed: 1\n  mix: [{name: a, module: vbgen_generated.two_axle_truck, share: 1}]\n"
     "  lanes: [{lane: lane1, headway: 3, speed: 20}]\n", 1, "[traffic]", "neither 'duration'"),
    ("traffic:\n  duration: 5\n  mix: [{name: a, module: vbgen_generated.two_axle_truck}]\n"
     "  lanes: [{lane: lane1, headway: 3, speed: 20}]\n", 1, "[traffic]", "missing key 'seed'"),
    ("traffic:\n  seed: -1\n  duration: 5\n"
     "  mix: [{name: a, module: vbgen_generated.two_axle_truck, share: 1}]\n"
     "  lanes: [{lane: lane1, headway: 3, speed: 20}, {lane: lane1, headway: 3, speed: 2}]\n",
     2, "[traffic.seed]", "'seed' must be ≥ 0"),
    ("traffic:\n  seed: 1\n  duration: 5\n"
     "  mix: [{name: a, module: vbgen_generated.two_axle_truck, share: 1}]\n"
     "  lanes: [{lane: lane1, headway: 3, speed: 20}, {lane: lane1, headway: 3, speed: 2}]\n",
     5, "[traffic.lanes[1].lane]", "lane 'lane1' is given twice"),
    ("traffic:\n  seed: 1\n  duration: 5\n  replay: x.csv\n"
     "  mix: [{name: a, module: vbgen_generated.two_axle_truck}]\n", 4, "[traffic.replay]",
     "replay file 'x.csv' not found"),
    ("traffic:\n  seed: 1\n  duration: 5\n"
     "  mix: [{name: a, module: vbgen_generated.two_axle_truck, share: 1,\n"
     "         parameters: {Ms: {distribution: exponential, mean: 3}}}]\n"
     "  lanes: [{lane: lane1, headway: 3, speed: 20, speed_kmh: 70}]\n", 5,
     "[traffic.mix[0].parameters.Ms]", "must be a number or a distribution (normal, lognormal,"
     " uniform)"),
])
def test_single_mistakes(work, lanes, block, line, key, text):
    spec, problems = parse(work, block, lanes)
    assert spec is None
    assert any(f":{line}: {key}" in m and text in m for m in messages(problems)), \
        messages(problems)


def test_replay_excludes_the_generation_keys(work, lanes):
    (work / "empty.csv").write_text(",".join(tr.COLUMNS) + "\n")
    block = ("traffic:\n  replay: empty.csv\n  seed: 3\n  lanes: []\n"
             "  mix: [{name: a, module: vbgen_generated.two_axle_truck}]\n")
    spec, problems = parse(work, block, lanes)
    msgs = messages(problems)
    assert any(":3: [traffic.seed] 'seed' with 'replay'" in m for m in msgs), msgs
    assert any(":4: [traffic.lanes] 'lanes' with 'replay'" in m for m in msgs), msgs


def test_unphysical_draws_name_the_entry_the_vehicle_and_its_values(work, lanes):
    block = {"seed": 3, "duration": 200.0,
             "mix": [{"name": "van", "module": MODULES["van"], "share": 1.0,
                      "parameters": {"Ms": {"distribution": "uniform", "min": -2.0e4,
                                            "max": 2.0e4}}}],
             "lanes": [{"lane": "lane1", "headway": 4.0, "speed": 20.0}]}
    spec, problems = parse(work, block, lanes)
    assert not problems
    rows = tr.realise(spec, lanes, problems)
    bad = [r for r in rows if r.parameters["Ms"] <= 0]
    assert len(bad) > tr.MAX_REPORTED
    msgs = messages(problems)
    first = bad[0]
    assert any(f"traffic vehicle {first.id} (type 'van'" in m and
               f"Ms = {first.parameters['Ms']:.6g}" in m and "[traffic.mix[0].parameters]" in m
               for m in msgs), msgs
    assert any(f"and {len(bad) - tr.MAX_REPORTED} more vehicles of type 'van'" in m
               for m in msgs), msgs


def test_an_empty_stream_is_a_problem(work, lanes):
    block = {"seed": 3, "duration": 5.0,
             "mix": [{"name": "van", "module": MODULES["van"], "share": 1.0}],
             "lanes": [{"lane": "lane1", "headway": 6.0, "speed": 20.0}]}
    spec, problems = parse(work, block, lanes)
    assert tr.realise(spec, lanes, problems) == []
    assert any("[traffic.duration] no vehicle enters in the duration" in m
               for m in messages(problems)), messages(problems)


def stream_file(work, lanes) -> tuple[Path, dict, list]:
    block = {"seed": 11, "duration": 60.0,
             "mix": [{"name": "truck", "module": MODULES["truck"], "share": 1.0,
                      "parameters": {"Mv2": {"distribution": "uniform", "min": 2.0e4,
                                             "max": 3.0e4}}},
                     {"name": "van", "module": MODULES["van"], "share": 1.0}],
             "lanes": [{"lane": "lane1", "headway": 5.0, "speed": 20.0}]}
    rows = realised(work, block, lanes)[1]
    path = work / f"stream{next(_counter)}.csv"
    tr.write_stream(path, rows)
    return path, {"mix": block["mix"], "replay": path.name}, rows


def tamper(path: Path, changes: dict) -> None:
    """Replace fields of the stream file: {row index: {column: text}} (row k is on line k + 2)."""
    table = list(csv.reader(io.StringIO(path.read_text(), newline="")))
    for k, fields in changes.items():
        for column, text in fields.items():
            table[k + 1][tr.COLUMNS.index(column)] = text
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(table)
    path.write_text(buf.getvalue())


def test_a_tampered_replay_file_is_reported_by_line_and_column(work, lanes):
    path, replay, rows = stream_file(work, lanes)
    truck = next(i for i, r in enumerate(rows) if r.type == "truck" and i > 7)
    changes = {2: {"entry_time_s": "abc"}, 3: {"type": "bus"}, 4: {"lane": "lane7"},
               5: {"direction": "up"}, 6: {"speed_m_s": "-3.0"}, 7: {"slowed": "yes"},
               truck: {"parameters": '{"Mv2": NaN}'}}
    tamper(path, changes)
    spec, problems = parse(work, replay, lanes)
    assert not problems, messages(problems)
    tr.realise(spec, lanes, problems)
    msgs = messages(problems)
    for k, fields in changes.items():
        column = next(iter(fields))
        assert any(m.startswith(f"{path}:{k + 2}: [{column}]") for m in msgs), (column, msgs)
    assert any(m.startswith(f"{path}:{truck + 2}: [parameters]") and "NaN" in m
               for m in msgs), msgs
    assert all("Fix:" in m for m in msgs)


@pytest.mark.parametrize("changes, line, column, text", [
    # row 1 (line 3) weighs what no vehicle of its type weighs
    ({1: {"gross_weight_N": "1000.0"}}, 3, "gross_weight_N", "gross weight 1000.0 N"),
    # row 3 (line 5) enters with the row ahead of it on the lane
    ({3: {"entry_time_s": "ROW2"}}, 5, "entry_time_s", "runs into vehicle 2"),
    ({3: {"entry_time_s": "0.5"}}, 5, "entry_time_s", "before the row above's"),
    ({3: {"id": "7"}}, 5, "id", "id '7' where 3 comes"),
    ({4: {"parameters": '{"Mv2": 1e400}'}}, 6, "parameters", "is not a finite number"),
    ({4: {"parameters": '{"Mv22": 1.0}'}}, 6, "parameters", "did you mean 'Mv2'?"),
    ({4: {"parameters": "[1, 2]"}}, 6, "parameters", "is not a JSON object"),
])
def test_a_replay_row_that_no_run_could_write(work, lanes, changes, line, column, text):
    path, replay, rows = stream_file(work, lanes)
    assert rows[3].lane == rows[2].lane and rows[4].type == "truck"
    for fields in changes.values():
        if fields.get("entry_time_s") == "ROW2":
            fields["entry_time_s"] = repr(rows[2].entry_time)
    tamper(path, changes)
    spec, problems = parse(work, replay, lanes)
    assert not problems, messages(problems)
    tr.realise(spec, lanes, problems)
    msgs = messages(problems)
    assert any(m.startswith(f"{path}:{line}: [{column}]") and text in m for m in msgs), msgs
    # one tampered field, one problem: no cascade onto the rows after it
    assert len(msgs) == 1, msgs


def test_lognormal_is_converted_to_the_underlying_normal(work, lanes):
    block = {"seed": 1, "duration": 10.0,
             "mix": [{"name": "van", "module": MODULES["van"], "share": 1.0,
                      "parameters": {"Ms": {"distribution": "lognormal", "mean": 13500.0,
                                            "sd": 2000.0, "min": 9000.0}}}],
             "lanes": [{"lane": "lane1", "headway": 5.0, "speed": 20.0}]}
    spec = parse(work, block, lanes)[0]
    dist = spec.mix["van"].parameters["Ms"]
    sigma2 = math.log(1 + (2000 / 13500) ** 2)
    assert dist.scale == pytest.approx(math.sqrt(sigma2), rel=1e-14)
    assert dist.loc == pytest.approx(math.log(13500) - sigma2 / 2, rel=1e-14)
    ref = stats.lognorm(s=math.sqrt(sigma2), scale=math.exp(dist.loc))
    a = ref.cdf(9000.0)
    expect = ref.expect(lambda x: x, lb=9000.0, conditional=False) / (1 - a)
    assert dist.mean == pytest.approx(expect, rel=1e-9)
