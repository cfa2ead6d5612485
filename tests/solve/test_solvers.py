"""The three coupled solvers against each other on random sparse bridges and random vehicles.

Reference for (b) and (c): solver (a), which assembles and factorises the whole matrix; and for
(a) itself a dense numpy solve of the same system assembled separately here.
"""

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from vbgen.solve.solvers import (CouplingBlock, FastSolver, ModalSolver, ReferenceSolver,
                                   lowest_modes, make_solver)

COEFFS = (6.0 / (1.4 * 0.01) ** 2, 3.0 / (1.4 * 0.01), 1.0)  # Wilson-θ, θ = 1.4, dt = 0.01 s


def random_bridge(rng, n=120, density=0.04):
    """A random sparse SPD stiffness, diagonal mass, Rayleigh damping."""
    R = sp.random(n, n, density=density, random_state=rng)
    K = (R @ R.T + sp.diags(rng.uniform(1.0, 2.0, n))) * 1e6
    M = sp.diags(rng.uniform(100.0, 200.0, n))
    C = 0.1 * M + 1e-4 * K
    return sp.csc_matrix(M), sp.csc_matrix(C), sp.csc_matrix(K)


def random_blocks(rng, n, sizes):
    """One step's coupling blocks for vehicles of the given sizes (DOF sets overlap; the
    last vehicle is on the ground)."""
    blocks = []
    for i, nv in enumerate(sizes):
        m = 0 if i == len(sizes) - 1 else int(rng.integers(3, 13))
        dofs = np.sort(rng.choice(n // 2, size=m, replace=False)).astype(np.int64)
        blocks.append(CouplingBlock(dofs, 1e4 * rng.normal(size=(m, m)),
                                    1e3 * rng.normal(size=(m, nv)), 1e3 * rng.normal(size=(nv, m))))
    return blocks


def random_vehicles(rng, n, count=3):
    """Effective vehicle matrices, one step's coupling blocks and vehicle right-hand sides."""
    A_vv = []
    for _ in range(count):
        nv = int(rng.integers(2, 7))
        Q = rng.normal(size=(nv, nv))
        A_vv.append(Q @ Q.T + nv * np.eye(nv) * 1e3 + 1e2 * rng.normal(size=(nv, nv)))
    blocks = random_blocks(rng, n, [a.shape[0] for a in A_vv])
    return A_vv, blocks, [rng.normal(size=a.shape[0]) for a in A_vv]


def dense_solve(M, C, K, A_vv, blocks, r_b, r_v):
    """The coupled system assembled densely, independently of the solvers."""
    n = M.shape[0]
    sizes = [a.shape[0] for a in A_vv]
    N = n + sum(sizes)
    A = np.zeros((N, N))
    cM, cC, cK = COEFFS
    A[:n, :n] = (cM * M + cC * C + cK * K).toarray()
    off = n
    for Avv, blk in zip(A_vv, blocks):
        nv = Avv.shape[0]
        A[off:off + nv, off:off + nv] = Avv
        for a, da in enumerate(blk.dofs):
            A[off:off + nv, da] += blk.C[:, a]
            A[da, off:off + nv] += blk.B[a]
            for b, db in enumerate(blk.dofs):
                A[da, db] += blk.D[a, b]
        off += nv
    x = np.linalg.solve(A, np.concatenate([r_b] + r_v))
    return x


def stack(x_b, x_v):
    return np.concatenate([x_b] + list(x_v))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_reference_matches_dense(seed):
    rng = np.random.default_rng(seed)
    M, C, K = random_bridge(rng)
    A_vv, blocks, r_v = random_vehicles(rng, M.shape[0])
    r_b = rng.normal(size=M.shape[0])
    ref = ReferenceSolver()
    ref.setup(M, C, K, COEFFS, A_vv)
    x = stack(*ref.solve(blocks, r_b, r_v))
    xd = dense_solve(M, C, K, A_vv, blocks, r_b, r_v)
    assert np.linalg.norm(x - xd) <= 1e-10 * np.linalg.norm(xd)


@pytest.mark.parametrize("mode", ["partial", "resolve"])
@pytest.mark.parametrize("seed", [3, 4, 5])
def test_fast_matches_reference(seed, mode):
    rng = np.random.default_rng(seed)
    M, C, K = random_bridge(rng)
    A_vv, blocks, r_v = random_vehicles(rng, M.shape[0])
    ref, fast = ReferenceSolver(), FastSolver(mode=mode)
    for s in (ref, fast):
        s.setup(M, C, K, COEFFS, A_vv)
    fast.prepare(np.arange(0, M.shape[0] // 2, 2))  # part precomputed, the rest added lazily
    for step in range(3):  # several steps with new blocks: the lazy extension is exercised
        r_b = rng.normal(size=M.shape[0])
        xa = stack(*ref.solve(blocks, r_b, r_v))
        xb = stack(*fast.solve(blocks, r_b, r_v))
        assert np.linalg.norm(xb - xa) <= 1e-8 * np.linalg.norm(xa)
        blocks = random_blocks(rng, M.shape[0], [A.shape[0] for A in A_vv])
        r_v = [rng.normal(size=A.shape[0]) for A in A_vv]
    if mode == "resolve":
        assert fast.timers.second_solves == fast.timers.steps
    else:
        assert fast.timers.second_solves == 0


def banded_bridge(rng, n, half_band, symmetric=True):
    """A random banded bridge (a chain of DOFs, as along a deck): SPD stiffness, or with a
    non-symmetric part; diagonal mass, Rayleigh damping."""
    diags = [rng.uniform(0.1, 1.0, n - k) * rng.choice([-1.0, 1.0]) for k in range(1, half_band + 1)]
    R = sp.diags(diags, list(range(1, half_band + 1)), shape=(n, n))
    K = (R @ R.T + R + R.T + sp.diags(np.full(n, 4.0 * half_band + 1.0))) * 1e6
    if not symmetric:
        K = K + sp.diags(diags[0], 1, shape=(n, n)) * 3e5
    M = sp.diags(rng.uniform(100.0, 200.0, n))
    C = 0.1 * M + 1e-4 * K
    return sp.csc_matrix(M), sp.csc_matrix(C), sp.csc_matrix(K)


def hop_neighbourhood(A, lane, U, hops):
    """U and the lane DOFs within ``hops`` edges of U in A's graph restricted to the lane,
    by powers of the dense adjacency matrix (independent of the solver's search)."""
    adj = (np.abs(A.toarray()) + np.abs(A.toarray()).T) > 0
    adj = adj[np.ix_(lane, lane)]
    reach = np.isin(lane, U)
    for _ in range(hops):
        reach = reach | (adj[:, reach].any(axis=1))
    return np.union1d(lane[reach], U)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2 ** 31 - 1), hops=st.integers(0, 4), symmetric=st.booleans(),
       stride=st.integers(1, 3), speed=st.integers(1, 6), room=st.sampled_from([None, 30, 12]))
def test_moving_window_matches_dense(seed, hops, symmetric, stride, speed, room):
    """With no memory for the whole G the fast solver keeps G over a window that moves with
    the contacts: every step must equal a dense solve of the coupled system (1e-8), G must be
    (A_b⁻¹)_DD (1e-10 of its largest entry), and D must be exactly the window around the
    DOFs touched when it last moved (an adjacency search written here), reaching ``hops``
    steps, or as many fewer (halved) as keep it within ``room`` DOFs (at least the touched)."""
    rng = np.random.default_rng(seed)
    n = 150
    M, C, K = banded_bridge(rng, n, int(rng.integers(1, 4)), symmetric)
    lane = np.arange(0, n, stride)
    sizes = [int(rng.integers(2, 6)) for _ in range(2)]
    A_vv = [np.diag(rng.uniform(1e3, 2e3, nv)) + 50.0 * rng.normal(size=(nv, nv))
            for nv in sizes]
    limit = 64 << 20 if room is None else 8 * room ** 2
    fast = FastSolver(memory_limit=0, window_hops=hops, window_limit=limit)
    fast.setup(M, C, K, COEFFS, A_vv)
    fast.prepare(lane)
    A_b = COEFFS[0] * M + COEFFS[1] * C + K
    Ainv = np.linalg.inv(A_b.toarray())
    starts = [int(rng.integers(0, 20)), int(rng.integers(60, 90))]
    moves = 0
    for step in range(12):
        blocks = []
        for v, nv in enumerate(sizes):
            first = (starts[v] + speed * step) % (len(lane) - 6)
            dofs = np.sort(rng.choice(lane[first: first + 6], size=3, replace=False))
            blocks.append(CouplingBlock(dofs.astype(np.int64), 1e4 * rng.normal(size=(3, 3)),
                                        1e3 * rng.normal(size=(3, nv)),
                                        1e3 * rng.normal(size=(nv, 3))))
        r_b = rng.normal(size=n)
        r_v = [rng.normal(size=nv) for nv in sizes]
        xd = dense_solve(M, C, K, A_vv, blocks, r_b, r_v)
        xb = stack(*fast.solve(blocks, r_b, r_v))
        assert np.linalg.norm(xb - xd) <= 1e-8 * np.linalg.norm(xd)
        U = np.unique(np.concatenate([b.dofs for b in blocks]))
        assert fast.windowed and np.all(fast.pos[U] >= 0)
        if fast.timers.window_moves > moves:      # it moved in this step: around this U
            moves = fast.timers.window_moves
            reach = hops
            while reach > 0 and 8 * len(hop_neighbourhood(A_b, lane, U, reach)) ** 2 > limit:
                reach //= 2
            assert np.array_equal(np.sort(fast.D), hop_neighbourhood(A_b, lane, U, reach))
        G = Ainv[np.ix_(fast.D, fast.D)]
        k = len(fast.D)
        assert np.abs(fast.G[:k, :k] - G).max() <= 1e-10 * np.abs(G).max()
        # one compiled specialisation: numba must always see a Fortran-ordered G
        assert fast.G.flags.f_contiguous and not fast.G.flags.c_contiguous
        assert np.array_equal(fast.pos[fast.D], np.arange(len(fast.D)))
        assert np.count_nonzero(fast.pos >= 0) == len(fast.D)
    assert moves >= 1


def test_whole_G_within_the_memory_limit():
    """Within ``memory_limit`` the whole G over the lane DOFs is precomputed, exactly."""
    rng = np.random.default_rng(7)
    M, C, K = random_bridge(rng)
    A_vv, blocks, r_v = random_vehicles(rng, M.shape[0])
    fast = FastSolver()
    fast.setup(M, C, K, COEFFS, A_vv)
    lane = np.arange(0, M.shape[0], 2)
    fast.prepare(lane)
    assert not fast.windowed and np.array_equal(np.sort(fast.D), lane)
    A_b = (COEFFS[0] * M + COEFFS[1] * C + K).toarray()
    G = np.linalg.inv(A_b)[np.ix_(fast.D, fast.D)]
    k = len(fast.D)
    assert np.abs(fast.G[:k, :k] - G).max() <= 1e-10 * np.abs(G).max()
    r_b = rng.normal(size=M.shape[0])
    xd = dense_solve(M, C, K, A_vv, blocks, r_b, r_v)
    assert np.linalg.norm(stack(*fast.solve(blocks, r_b, r_v)) - xd) <= 1e-8 * np.linalg.norm(xd)


def test_fast_nonsymmetric_bridge():
    """A non-symmetric A_b (e.g. an imported model) takes the A_b⁻ᵀ path for the rows of G."""
    rng = np.random.default_rng(8)
    M, C, K = random_bridge(rng)
    K = sp.csc_matrix(K + sp.random(K.shape[0], K.shape[0], density=0.01, random_state=rng) * 1e5)
    A_vv, blocks, r_v = random_vehicles(rng, M.shape[0])
    r_b = rng.normal(size=M.shape[0])
    ref, fast = ReferenceSolver(), FastSolver()
    for s in (ref, fast):
        s.setup(M, C, K, COEFFS, A_vv)
    fast.prepare(blocks[0].dofs[:2])
    xa = stack(*ref.solve(blocks, r_b, r_v))
    xb = stack(*fast.solve(blocks, r_b, r_v))
    assert np.linalg.norm(xb - xa) <= 1e-8 * np.linalg.norm(xa)


def chain_bridge(n=80):
    """A fixed–fixed spring–mass chain: a structured spectrum, so modal truncation converges."""
    k, m = 1e7, 500.0
    K = sp.diags([2 * k * np.ones(n), -k * np.ones(n - 1), -k * np.ones(n - 1)], [0, 1, -1])
    M = sp.diags(m * np.ones(n))
    C = 0.2 * M + 1e-4 * K
    return sp.csc_matrix(M), sp.csc_matrix(C), sp.csc_matrix(K)


def test_modal_converges_to_reference():
    """Error of the modal solver falls as N grows and vanishes with every mode kept."""
    M, C, K = chain_bridge()
    n = M.shape[0]
    rng = np.random.default_rng(9)
    A_vv = [np.array([[3e6, -1e5], [-1e5, 2e6]])]
    dofs = np.array([n // 3, n // 3 + 1])
    blocks = [CouplingBlock(dofs, 1e5 * np.eye(2), -1e5 * np.ones((2, 2)), -1e5 * np.ones((2, 2)))]
    # a smooth (low-wavenumber) bridge load, as traffic gives
    xs = np.arange(n) / n
    r_b = 1e3 * np.sin(np.pi * xs) + 5e2 * np.sin(2 * np.pi * xs)
    r_v = [rng.normal(size=2) * 1e3]
    ref = ReferenceSolver()
    ref.setup(M, C, K, COEFFS, A_vv)
    xa = stack(*ref.solve(blocks, r_b, r_v))
    modes = lowest_modes(K, M, n)
    errors = []
    for N in (5, 10, 20, 40, n):
        mod = ModalSolver(N, modes=modes)
        mod.setup(M, C, K, COEFFS, A_vv)
        xc = stack(*mod.solve(blocks, r_b, r_v))
        errors.append(np.linalg.norm(xc - xa) / np.linalg.norm(xa))
    print("modal solver relative error for N = 5, 10, 20, 40, all:", errors)
    assert all(e2 < e1 for e1, e2 in zip(errors[:-1], errors[1:]))
    assert errors[-1] < 1e-9
    assert errors[0] > 1e-6  # the test can fail: truncation really changes the answer


def test_modal_with_modal_damping_is_consistent():
    """With ζ the modal damping operator equals Φ diag(2ζω) Φᵀ in modal coordinates."""
    M, C, K = chain_bridge(30)
    modes = lowest_modes(K, M, 30)
    mod = ModalSolver(10, modes=modes, zeta=0.02)
    mod.setup(M, C, K, COEFFS, [np.eye(1)])
    Phi, om = modes[0][:, :10], modes[1][:10]
    eta = np.arange(1.0, 11.0)
    got = Phi.T @ mod.bridge_damping(Phi @ eta)
    assert np.allclose(got, 2 * 0.02 * om * eta, rtol=1e-10)


def test_lowest_modes_sparse_path_matches_dense():
    M, C, K = chain_bridge(700)
    Phi, om = lowest_modes(K, M, 5)
    n, k, m = 700, 1e7, 500.0
    # closed form of a fixed–fixed chain: ω_j = 2√(k/m) sin(jπ / (2(n+1)))
    exact = 2 * np.sqrt(k / m) * np.sin(np.arange(1, 6) * np.pi / (2 * (n + 1)))
    assert np.allclose(om, exact, rtol=1e-8)
    assert np.allclose(Phi.T @ (M @ Phi), np.eye(5), atol=1e-8)


def test_bad_solver_name_and_vehicle_count():
    with pytest.raises(ValueError, match="unknown solver"):
        make_solver("cholesky")
    rng = np.random.default_rng(1)
    M, C, K = random_bridge(rng, n=20)
    s = make_solver("fast")
    s.setup(M, C, K, COEFFS, [np.eye(2)])
    with pytest.raises(ValueError, match="expected 1 vehicles"):
        s.solve([], np.zeros(20), [])


@pytest.mark.parametrize("mode", ["partial", "resolve"])
def test_fast_low_rank_path_matches_reference(mode):
    """Blocks with their factor L (D, B in range L, rank ≤ contacts): the k×k Woodbury path."""
    rng = np.random.default_rng(11)
    M, C, K = random_bridge(rng)
    n = M.shape[0]
    A_vv, blocks, r_v = random_vehicles(rng, n)
    lowrank = []
    for blk, A in zip(blocks, A_vv):
        m, nv = len(blk.dofs), A.shape[0]
        if m == 0:                                  # on the ground: inactive
            lowrank.append(blk)
            continue
        k = 3
        L = rng.normal(size=(m, k))
        L[:, 2] = L[:, 0]                           # a repeated column: rank-deficient L
        lowrank.append(CouplingBlock(blk.dofs, L @ (1e4 * rng.normal(size=(k, m))),
                                     L @ (1e3 * rng.normal(size=(k, nv))), blk.C, L))
    r_b = rng.normal(size=n)
    ref, fast = ReferenceSolver(), FastSolver(mode=mode)
    for s in (ref, fast):
        s.setup(M, C, K, COEFFS, A_vv)
    xa = stack(*ref.solve(lowrank, r_b, r_v))
    xb = stack(*fast.solve(lowrank, r_b, r_v))
    assert np.linalg.norm(xb - xa) <= 1e-8 * np.linalg.norm(xa)


@pytest.mark.parametrize("case", ["full", "dependent", "more_contacts_than_dofs", "nearly"])
def test_condensed_factor_reproduces_S(case):
    """F Q = S = D − B A_vv⁻¹ C (formed here densely) for every kind of contact factor L: full
    column rank, a repeated column, more contacts than DOFs (five axles on one element), and
    two nearly parallel columns."""
    from vbgen.solve.solvers import _condense_lowrank
    rng = np.random.default_rng(11)
    m, k, nv = {"more_contacts_than_dofs": (4, 6, 5)}.get(case, (12, 5, 7))
    L = rng.normal(size=(m, k))
    if case == "dependent":
        L[:, 3] = 2.0 * L[:, 1]
    if case == "nearly":
        L[:, 4] = L[:, 0] + 1e-7 * rng.normal(size=m)
    D = L @ rng.normal(size=(k, m))
    B = L @ rng.normal(size=(k, nv))
    C = rng.normal(size=(nv, m))
    A = rng.normal(size=(nv, nv)) + 5 * np.eye(nv)
    Ainv = np.linalg.inv(A)
    rv = rng.normal(size=nv)
    F, Q, br = _condense_lowrank(Ainv, D, B, C, L, rv)
    S = D - B @ np.linalg.solve(A, C)
    assert F.shape == (m, k) and Q.shape == (k, m)
    assert np.allclose(F @ Q, S, rtol=0, atol=1e-9 * np.abs(S).max())
    assert np.allclose(br, B @ np.linalg.solve(A, rv), rtol=0, atol=1e-12 * np.abs(br).max())


@pytest.mark.parametrize("all_off", [False, True])
def test_packed_blocks_path_matches_reference(all_off):
    """solve_packed (flat arrays, no per-vehicle objects) equals the reference's solve of the
    same blocks, for the fast solver's own path and for the base class's unpacking (reference);
    with every vehicle off the bridge too."""
    from vbgen.solve.solvers import PackedBlocks
    rng = np.random.default_rng(21)
    M, C, K = random_bridge(rng)
    n = M.shape[0]
    A_vv, blocks, r_v = random_vehicles(rng, n)
    lowrank = []
    for blk, A in zip(blocks, A_vv):
        m, nv = len(blk.dofs), A.shape[0]
        if m == 0 or all_off:
            lowrank.append(CouplingBlock.empty(nv))
            continue
        L = rng.normal(size=(m, 3))
        lowrank.append(CouplingBlock(blk.dofs, L @ (1e4 * rng.normal(size=(3, m))),
                                     L @ (1e3 * rng.normal(size=(3, nv))), blk.C, L))
    r_b = rng.normal(size=n)
    ref, fast, twice = ReferenceSolver(), FastSolver(), FastSolver(mode="resolve")
    for s in (ref, fast, twice):
        s.setup(M, C, K, COEFFS, A_vv)
    packed = PackedBlocks.from_blocks(lowrank)
    rv_flat = np.concatenate(r_v)
    xa = stack(*ref.solve(lowrank, r_b, r_v))
    for s in (fast, ref, twice):
        xb = stack(*s.solve_packed(packed, r_b, rv_flat))
        assert np.linalg.norm(xb - xa) <= 1e-10 * np.linalg.norm(xa)
    assert twice.timers.second_solves == (0 if all_off else 1)   # "resolve" keeps its path
