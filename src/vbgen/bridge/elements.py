"""Element matrices, vectorised over all elements of one kind (stage 2 of the bridge model).

Every function takes arrays with one row per element and returns stacked matrices in *global*
axes over the element's 12 DOFs (node 1: ux uy uz rx ry rz, node 2: the same), shape (ne, 12, 12).
No Python loop runs over elements.

Local axes of a line element (docs/bridge-format.md, "Element local axes"): x' from node 1 to
node 2; the orientation vector v fixes the local x'–y' plane: z' = x' × v / |x' × v|,
y' = z' × x'. Bending about y' (displacement along z') uses Iy and the shear area Az; bending
about z' (displacement along y') uses Iz and Ay.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "local_axes",
    "beam_stiffness_local",
    "beam_mass_local",
    "rotate12",
    "beam_matrices",
    "truss_matrices",
    "ernst_modulus",
]


def local_axes(xyz1: np.ndarray, xyz2: np.ndarray, orient: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Element lengths (ne,) and rotation matrices (ne, 3, 3) whose rows are x', y', z'.

    ``orient`` (ne, 3) are the orientation vectors of the local y' axis; they must not be
    parallel to the element axis (checked by the spec stage).
    """
    d = np.asarray(xyz2, float) - np.asarray(xyz1, float)
    length = np.linalg.norm(d, axis=1)
    ex = d / length[:, None]
    ez = np.cross(ex, orient)
    ez /= np.linalg.norm(ez, axis=1)[:, None]
    ey = np.cross(ez, ex)
    lam = np.stack([ex, ey, ez], axis=1)
    return length, lam


def _bending_block(c: np.ndarray, length: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """4×4 Timoshenko bending stiffness over (w1, w1', w2, w2') with w' = dw/dx (Φ = 0: EB).

    ``c`` = E·I per element, ``phi`` = 12 E I / (G A_s L²).
    """
    L = length
    f = c / ((1.0 + phi) * L**3)
    k = np.empty((len(L), 4, 4))
    k[:, 0, 0] = 12 * f
    k[:, 0, 1] = 6 * L * f
    k[:, 0, 2] = -12 * f
    k[:, 0, 3] = 6 * L * f
    k[:, 1, 1] = (4 + phi) * L**2 * f
    k[:, 1, 2] = -6 * L * f
    k[:, 1, 3] = (2 - phi) * L**2 * f
    k[:, 2, 2] = 12 * f
    k[:, 2, 3] = -6 * L * f
    k[:, 3, 3] = (4 + phi) * L**2 * f
    iu = np.triu_indices(4, 1)
    k[:, iu[1], iu[0]] = k[:, iu[0], iu[1]]
    return k


def _bending_mass_block(m: np.ndarray, length: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """4×4 consistent translational mass of a Timoshenko beam over (w1, w1', w2, w2').

    Przemieniecki's shear-deformable shape functions; Φ = 0 gives the cubic Hermite matrix
    mL/420·[156 22L 54 −13L; …]. Rotary inertia of the section is not included.
    """
    L = length
    s = m * L / (1.0 + phi) ** 2
    a = (13 / 35 + 7 / 10 * phi + phi**2 / 3) * s
    b = (11 / 210 + 11 / 120 * phi + phi**2 / 24) * L * s
    c = (9 / 70 + 3 / 10 * phi + phi**2 / 6) * s
    d = -(13 / 420 + 3 / 40 * phi + phi**2 / 24) * L * s
    e = (1 / 105 + 1 / 60 * phi + phi**2 / 120) * L**2 * s
    g = -(1 / 140 + 1 / 60 * phi + phi**2 / 120) * L**2 * s
    k = np.empty((len(L), 4, 4))
    k[:, 0, 0] = a
    k[:, 0, 1] = b
    k[:, 0, 2] = c
    k[:, 0, 3] = d
    k[:, 1, 1] = e
    k[:, 1, 2] = -d
    k[:, 1, 3] = g
    k[:, 2, 2] = a
    k[:, 2, 3] = -b
    k[:, 3, 3] = e
    iu = np.triu_indices(4, 1)
    k[:, iu[1], iu[0]] = k[:, iu[0], iu[1]]
    return k


# Local DOF positions in the 12-vector (u1 v1 w1 tx1 ty1 tz1 u2 v2 w2 tx2 ty2 tz2).
_AX = [0, 6]
_TOR = [3, 9]
_XY = [1, 5, 7, 11]   # v, θz = +dv/dx
_XZ = [2, 4, 8, 10]   # w, θy = −dw/dx  (sign flip below)
_SIGN_XZ = np.array([1.0, -1.0, 1.0, -1.0])
_XYr, _XYc = np.ix_(_XY, _XY)
_XZr, _XZc = np.ix_(_XZ, _XZ)


def _place_bar(out: np.ndarray, idx: list[int], coef: np.ndarray, pattern: np.ndarray) -> None:
    """Add coef[:, None, None]·pattern (2×2) at rows/cols ``idx``."""
    for a in range(2):
        for b in range(2):
            out[:, idx[a], idx[b]] += coef * pattern[a, b]


def beam_stiffness_local(length, E, G, A, Iy, Iz, J, phi_y, phi_z) -> np.ndarray:
    """Local 12×12 stiffness of 3D beams (ne, 12, 12).

    ``phi_y`` = 12 E Iz / (G Ay L²) (bending in x'–y'), ``phi_z`` = 12 E Iy / (G Az L²)
    (bending in x'–z'); zero for Euler–Bernoulli.
    """
    ne = len(length)
    k = np.zeros((ne, 12, 12))
    bar = np.array([[1.0, -1.0], [-1.0, 1.0]])
    _place_bar(k, _AX, E * A / length, bar)
    _place_bar(k, _TOR, G * J / length, bar)
    bxy = _bending_block(E * Iz, length, phi_y)
    bxz = _bending_block(E * Iy, length, phi_z) * np.outer(_SIGN_XZ, _SIGN_XZ)
    k[:, _XYr, _XYc] += bxy
    k[:, _XZr, _XZc] += bxz
    return k


def beam_mass_local(length, m, im, phi_y, phi_z, lumped: np.ndarray) -> np.ndarray:
    """Local 12×12 mass of 3D beams (ne, 12, 12).

    ``m`` mass per length (kg/m), ``im`` polar mass moment per length (kg·m²/m, torsion about
    x'). Consistent: linear axial and torsional fields, shear-deformable Hermite bending
    fields. ``lumped`` (bool per element): m·L/2 on each node's translations and im·L/2 on its
    rotation about x'; no rotary inertia about y', z'.
    """
    ne = len(length)
    M = np.zeros((ne, 12, 12))
    cons = ~np.asarray(lumped, bool)
    if cons.any():
        c = np.nonzero(cons)[0]
        Mc = np.zeros((len(c), 12, 12))
        lin = np.array([[2.0, 1.0], [1.0, 2.0]]) / 6.0
        _place_bar(Mc, _AX, m[c] * length[c], lin)
        _place_bar(Mc, _TOR, im[c] * length[c], lin)
        mxy = _bending_mass_block(m[c], length[c], phi_y[c])
        mxz = _bending_mass_block(m[c], length[c], phi_z[c]) * np.outer(_SIGN_XZ, _SIGN_XZ)
        Mc[:, _XYr, _XYc] += mxy
        Mc[:, _XZr, _XZc] += mxz
        M[c] = Mc
    if (~cons).any():
        l = np.nonzero(~cons)[0]
        half = m[l] * length[l] / 2.0
        ihalf = im[l] * length[l] / 2.0
        for j in (0, 1, 2, 6, 7, 8):
            M[l, j, j] = half
        for j in _TOR:
            M[l, j, j] = ihalf
    return M


def rotate12(k_local: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Global matrices Tᵀ k T for T = blockdiag(Λ, Λ, Λ, Λ); Λ rows are the local axes.

    Elements whose Λ is a signed permutation (members along the global axes: most deck,
    pylon and cross-beam elements) are rotated by re-indexing, exactly; the identity (members
    along +X) by a copy; the others by 3×3 products.
    """
    out = np.empty_like(k_local)
    absl = np.abs(lam)
    signed_perm = np.all((absl == 0.0) | (absl == 1.0), axis=(1, 2)) & np.all(absl.sum(axis=2) == 1.0, axis=1)
    ident = signed_perm & np.all(lam == np.eye(3)[None], axis=(1, 2))
    perm = signed_perm & ~ident
    gen = ~signed_perm
    if ident.any():
        out[ident] = k_local[ident]
    if perm.any():
        L = lam[perm]
        p = np.argmax(absl[perm], axis=2)                                  # local axis i ↔ global p[i]
        sgn = np.take_along_axis(L, p[:, :, None], axis=2)[:, :, 0]         # u_loc_i = sgn_i·u_glob_p[i]
        P = (3 * np.arange(4)[None, :, None] + p[:, None, :]).reshape(-1, 12)
        S = np.tile(sgn, (1, 4))
        kk = k_local[perm] * S[:, :, None] * S[:, None, :]
        res = np.empty_like(kk)
        res[np.arange(len(kk))[:, None, None], P[:, :, None], P[:, None, :]] = kk
        out[perm] = res
    if gen.any():
        kg, lg = k_local[gen], lam[gen]
        n = len(kg)
        # T is block-diagonal: left-multiply each 3-row band by Λᵀ, then each 3-column band by Λ
        left = np.matmul(np.swapaxes(lg, 1, 2)[:, None], kg.reshape(n, 4, 3, 12))   # (n, 4, 3, 12)
        both = np.matmul(left.reshape(n, 12, 4, 3), lg[:, None])                    # (n, 12, 4, 3)
        out[gen] = both.reshape(n, 12, 12)
    return out


def beam_matrices(xyz1, xyz2, orient, E, G, A, Iy, Iz, J, Ay, Az, m, im, timoshenko, lumped):
    """Global stiffness and mass (ne, 12, 12) of 3D (and 2D-in-plane) beams.

    ``Ay``/``Az`` shear areas are used where ``timoshenko`` is True (Φ = 12EI/(G A_s L²));
    elsewhere Φ = 0 (Euler–Bernoulli).
    """
    length, lam = local_axes(xyz1, xyz2, orient)
    timo = np.asarray(timoshenko, bool)
    # Φ only where the beam is Timoshenko and bends in that plane (a 2D beam has Iz = 0, Ay = 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        phi_y = np.where(timo & (Iz > 0) & (Ay > 0), 12 * E * Iz / (G * Ay * length**2), 0.0)
        phi_z = np.where(timo & (Iy > 0) & (Az > 0), 12 * E * Iy / (G * Az * length**2), 0.0)
    kl = beam_stiffness_local(length, E, G, A, Iy, Iz, J, phi_y, phi_z)
    ml = beam_mass_local(length, m, im, phi_y, phi_z, lumped)
    return rotate12(kl, lam), rotate12(ml, lam), length, lam


def ernst_modulus(E, gamma, horizontal_length, stress):
    """Ernst equivalent modulus E / (1 + (γ L_h)² E / (12 σ³)).

    ``gamma`` weight per volume (N/m³), ``horizontal_length`` L_h (m), ``stress`` σ (Pa, > 0).
    """
    return E / (1.0 + (gamma * horizontal_length) ** 2 * E / (12.0 * stress**3))


def truss_matrices(xyz1, xyz2, EA, tension, m, lumped):
    """Global stiffness and mass (ne, 12, 12) of truss/cable elements.

    Stiffness on the translations: (EA/L)·e eᵀ + (T/L)·(I − e eᵀ), e the unit chord, T the
    tension (N, positive in tension; 0 for a plain truss). ``EA`` already carries the Ernst
    modulus for cables. Mass: m·L over the translations, consistent (linear field:
    mL/6·[2I I; I 2I]) or lumped (mL/2 per node). Rotations get nothing.
    """
    d = np.asarray(xyz2, float) - np.asarray(xyz1, float)
    length = np.linalg.norm(d, axis=1)
    e = d / length[:, None]
    ee = e[:, :, None] * e[:, None, :]
    eye = np.eye(3)[None]
    k3 = (EA / length)[:, None, None] * ee + (tension / length)[:, None, None] * (eye - ee)
    K = np.zeros((len(length), 12, 12))
    K[:, 0:3, 0:3] = k3
    K[:, 6:9, 6:9] = k3
    K[:, 0:3, 6:9] = -k3
    K[:, 6:9, 0:3] = -k3
    mL = m * length
    lump = np.asarray(lumped, bool)
    diag = np.where(lump, mL / 2.0, mL / 3.0)
    off = np.where(lump, 0.0, mL / 6.0)
    M = np.zeros_like(K)
    for j in range(3):
        M[:, j, j] = diag
        M[:, 6 + j, 6 + j] = diag
        M[:, j, 6 + j] = off
        M[:, 6 + j, j] = off
    return K, M, length, e
