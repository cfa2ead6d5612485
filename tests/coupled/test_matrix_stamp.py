"""The compiled stamp of vehicles given by their matrices (vbgen.coupled.matrix_stamp).

Reference: :func:`vbgen.coupled.coupling.numpy_stamp`, the NumPy evaluation of the stamp
contract that ``MatrixVehicle.stamp`` is, called per vehicle on that vehicle's own slices.
The kernel evaluates the same expressions; only its matrix–vector sums may round otherwise
than NumPy's ``@`` (whose BLAS may fuse a multiply and an add), so the tolerance is a few ulps
of each output's scale.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _vbfakes import BeamLane, quarter_car, two_axle
from vbgen.coupled.coupling import (CoupledSystem, MatrixVehicle, SinusoidalRoad, SpeedLaw,
                                    Vehicle, numpy_stamp)
from vbgen.coupled.fleet import Fleet
from vbgen.coupled.matrix_stamp import matrix_stamp_many

ULPS = 1e-14


def _vehicle(draw, rng):
    """A random matrix vehicle: 0–3 DOFs, 1–4 contacts, sparse random couplings (so the pair
    lists are partial), diagonal contact masses (some zero), or a plain moving force."""
    if draw(st.booleans()) and draw(st.booleans()):
        return MatrixVehicle.moving_force(draw(st.floats(1e3, 1e5)))
    nv = draw(st.integers(0, 3))
    nc = draw(st.integers(1, 4))

    def sparse(shape, scale):
        A = rng.normal(size=shape) * scale
        return A * (rng.random(shape) < 0.6)

    M = np.diag(rng.uniform(100.0, 1e4, nv))
    return MatrixVehicle("v", M, sparse((nv, nv), 1e3), sparse((nv, nv), 1e5),
                         sparse((nv, nc), 1e5), sparse((nv, nc), 1e3), sparse((nc, nc), 1e5),
                         sparse((nc, nc), 1e3), rng.uniform(0.0, 80.0, nc) * (rng.random(nc) < 0.7),
                         rng.uniform(1e3, 5e4, nc), rng.uniform(-3.0, 3.0, nc))


@settings(max_examples=60, deadline=None)
@given(data=st.data(), seed=st.integers(0, 2**32 - 1), w=st.integers(1, 6))
def test_the_compiled_stamp_equals_numpy_stamp(data, seed, w):
    """Several matrix vehicles in one fleet layout (one left out of the call, as a generated
    module's vehicles would be), random kinematics: every output equals numpy_stamp's."""
    rng = np.random.default_rng(seed)
    draw = data.draw
    mods = [_vehicle(draw, rng) for _ in range(draw(st.integers(1, 4)))]
    lane = BeamLane(20.0, 2e9, 4000.0, n_el=4)
    vs = [Vehicle(f"v{i}", m, lane, None, start=0.0, speed=SpeedLaw.constant(10.0))
          for i, m in enumerate(mods)]
    nc = [v.nc for v in vs]
    nvs = [v.nv for v in vs]
    coff = np.concatenate([[0], np.cumsum(nc)]).astype(np.int64)
    ccoff = np.concatenate([[0], np.cumsum([len(v.cc_pairs) for v in vs])]).astype(np.int64)
    vcoff = np.concatenate([[0], np.cumsum([len(v.vc_pairs) for v in vs])]).astype(np.int64)
    nvoff = np.concatenate([[0], np.cumsum(nvs)]).astype(np.int64)
    cc = np.concatenate([v.cc_pairs for v in vs]).astype(np.int64).reshape(-1, 2)
    vc = np.concatenate([v.vc_pairs for v in vs]).astype(np.int64).reshape(-1, 2)
    nct, P, Q = int(coff[-1]), int(ccoff[-1]), int(vcoff[-1])
    N, dN, d2N = (rng.normal(size=(nct, w)) for _ in range(3))
    r, dr, d2r = (rng.normal(size=nct) * 1e-3 for _ in range(3))
    u, a = rng.uniform(0.0, 40.0, len(vs)), rng.normal(size=len(vs))
    dofs = np.zeros((nct, w), np.int64)
    sel = [i for i in range(len(vs)) if i != draw(st.integers(-1, len(vs) - 1))]
    outs = [np.full((P, w, w), np.nan) for _ in range(3)] + \
        [np.full((Q, w), np.nan) for _ in range(4)] + [np.full((nct, w), np.nan),
                                                       np.full(int(nvoff[-1]), np.nan)]
    # every vehicle's matrices flat in fleet order, row-major, as the fleet's force data
    flat = {n: np.concatenate([np.ascontiguousarray(getattr(v, n), float).ravel() for v in vs]
                              + [np.zeros(0)]) for n in ("Kcc", "Ccc", "Mc", "Fst", "Kvc", "Cvc")}
    kcoff = np.concatenate([[0], np.cumsum([v.nc * v.nc for v in vs])]).astype(np.int64)
    kvoff = np.concatenate([[0], np.cumsum([v.nv * v.nc for v in vs])]).astype(np.int64)
    matrix_stamp_many(np.array(sel, np.int64), coff, ccoff, vcoff, nvoff, cc, vc, kcoff, kvoff,
                      flat["Kcc"], flat["Ccc"], flat["Mc"], flat["Fst"], flat["Kvc"],
                      flat["Cvc"], N, dN, d2N, u, a, r, dr, d2r, *outs)
    mbb, cbb, kbb, cbv, kbv, cvb, kvb, pb, pv = outs
    for i, v in enumerate(vs):
        c, p, q, o = (slice(int(x[i]), int(x[i + 1])) for x in (coff, ccoff, vcoff, nvoff))
        if i not in sel:      # left alone: still the NaN it was given
            for arr, s in ((mbb, p), (cbv, q), (pb, c), (pv, o)):
                assert np.isnan(arr[s]).all()
            continue
        want = [np.zeros((len(v.cc_pairs), w, w)) for _ in range(3)] + \
            [np.zeros((len(v.vc_pairs), w)) for _ in range(4)] + [np.zeros((v.nc, w)),
                                                                  np.zeros(v.nv)]
        numpy_stamp(v.Kvc, v.Cvc, v.Kcc, v.Ccc, v.Mc, v.Fst, v.cc_pairs, v.vc_pairs, dofs[c],
                    N[c], dN[c], d2N[c], u[i], a[i], r[c], dr[c], d2r[c], *want)
        for name, got, ref in zip(("mbb", "cbb", "kbb", "cbv", "kbv", "cvb", "kvb", "pb", "pv"),
                                  (mbb[p], cbb[p], kbb[p], cbv[q], kbv[q], cvb[q], kvb[q], pb[c],
                                   pv[o]), want):
            scale = max(float(np.abs(ref).max(initial=0.0)), 1e-300)
            assert np.allclose(got, ref, rtol=0.0, atol=ULPS * scale), (name, i)


def test_a_fleet_stamps_matrix_vehicles_in_one_compiled_call():
    """Moving forces and matrix vehicles go to one compiled call; a subclass with a stamp of
    its own keeps it (called one by one, as before), and its blocks come out as it wrote them."""

    class OwnStamp(MatrixVehicle):
        def stamp(self, p, dofs, N, dN, d2N, u, a, r, dr, d2r, mbb, cbb, kbb, cbv, kbv, cvb,
                  kvb, pb, pv):
            super().stamp(p, dofs, N, dN, d2N, u, a, r, dr, d2r, mbb, cbb, kbb, cbv, kbv, cvb,
                          kvb, pb, pv)
            pb *= 2.0

    lane = BeamLane(30.0, 2e9, 4000.0, n_el=12)
    road = SinusoidalRoad(0.003, 3.0)
    q = quarter_car(900.0, 80.0, 6e4, 2e3, 5e5, 300.0)
    own = OwnStamp("own", q.M, q.C, q.K, q.Kvc, q.Cvc, q.Kcc, q.Ccc, q.Mc, q.Fst, q.CONTACT_X)
    mods = [MatrixVehicle.moving_force(3e4), two_axle(6e3, 9e3, 4e5, 5e5, 8e3, 9e3, 1.6, 2.4,
                                                      mc=40.0), own, q]
    assert [m.stamps_by_matrices() for m in mods] == [True, True, False, True]
    vs = [Vehicle(f"v{i}", m, lane, road, start=12.0 + 3 * i, speed=SpeedLaw.constant(12.0))
          for i, m in enumerate(mods)]
    fleet = Fleet(vs, list(range(4)), list(np.cumsum([lane.ndof] + [v.nv for v in vs[:-1]])),
                  lane.ndof)
    (group, kernel, _), = fleet.stamp_groups
    assert kernel is matrix_stamp_many and [v.name for v in group] == ["v0", "v1", "v3"]
    assert [i for i, *_ in fleet.stamp_args] == [2]
    t = 0.4
    fleet.stamp(t)
    for i, v in enumerate(vs):
        c, p, pq, o = (slice(int(x[i]), int(x[i + 1]))
                       for x in (fleet.coff, fleet.ccoff, fleet.vcoff, fleet.nvoff))
        v.step_blocks(t, np.full(lane.ndof, -1, np.int64))    # its own stamp into v._buf
        for name, at in (("mbb", p), ("cbb", p), ("kbb", p), ("cbv", pq), ("kbv", pq),
                         ("cvb", pq), ("kvb", pq), ("pb", c), ("pv", o)):
            ref = v._buf[name]
            scale = max(float(np.abs(ref).max(initial=0.0)), 1e-300)
            assert np.allclose(getattr(fleet, name)[at], ref, rtol=0.0, atol=ULPS * scale), \
                (v.name, name)
    assert np.abs(fleet.pb[fleet.coff[2]: fleet.coff[3]]).max() > 0.0


@pytest.mark.parametrize("overlap", [False, True])
def test_moving_forces_alone_take_the_compiled_step_and_agree_with_the_reference(overlap,
                                                                                  monkeypatch):
    """Three axle loads as moving forces on one lane, nothing else: every step on the compiled
    path, serial or overlapped (before, a vehicle without DOFs sent the run to the per-vehicle
    path), the same numbers as the stage-by-stage path, and the reference solver's to 1e-8."""
    from vbgen.coupled import fused
    from vbgen.solve.integrators import make_integrator
    from vbgen.solve.solvers import make_solver
    from vbgen.coupled.coupling import run

    monkeypatch.setattr(fused, "_overlap_default", lambda lu: overlap)

    lane = BeamLane(30.0, 2.0e9, 4000.0, n_el=12, approach=5.0, exit=5.0)
    road = SinusoidalRoad(0.003, 3.0)          # a moving force feels no roughness

    def system():
        vs = [Vehicle(f"axle{k}", MatrixVehicle.moving_force(f), lane, road, start=5.0 - x,
                      speed=SpeedLaw.constant(15.0))
              for k, (x, f) in enumerate(((0.0, 6e4), (3.5, 1.1e5), (4.8, 1.1e5)))]
        return CoupledSystem(lane.M, 2e-4 * lane.K + 0.3 * lane.M, lane.K, vs)

    def go(solver, **kw):
        rec = []
        log = run(system(), make_integrator("newmark", 5e-3), make_solver(solver), 500,
                  record=lambda k, s, F: rec.append(s.u.copy()), **kw)
        assert log.complete
        return log, np.array(rec)

    log, U = go("fast")
    assert log.timers["compiled_steps"] == 500
    assert (log.timers["overlapped_steps"] > 0) == overlap
    _, U_stage = go("fast", compiled_step=False)
    _, U_ref = go("reference")
    scale = np.abs(U_ref).max()
    assert scale > 1e-4                                  # the deck did deflect
    assert np.abs(U - U_stage).max() <= 1e-12 * scale
    assert np.abs(U - U_ref).max() <= 1e-8 * scale
