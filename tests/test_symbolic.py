"""Paper Eq. (1) derived symbolically (sympy) against the model, Eq. (11) and Eq. (13).

Independent references:
- Eq. (1) built here from its printed definition: u_i = T_i G_i q, f_i = K_il u_i +
  K_in u_i^3 + C_i du_i (diagonal in the isolator axes), R = sum_i G_i^T T_i^T f_i;
- Eq. (11) and Eq. (13) typed from the paper's text;
- exact rational arithmetic for random layouts (no round-off in the reference).
"""

import numpy as np
import pytest
import sympy as sp
from scipy.spatial.transform import Rotation

from hslds import Isolator, PolynomialLaw, RigidBody, System, hslds_coefficients
from hslds.paper import standard_system

q_sym = sp.symbols("x y z alpha beta gamma", real=True)
qd_sym = sp.symbols("xd yd zd alphad betad gammad", real=True)
x, y, z, al, be, ga = q_sym
xd, yd, zd, ald, bed, gad = qd_sym
a_x, a_y1, a_y2, a_z, k_lx, k_ly, k_lz, k_nz, xi = sp.symbols(
    "a_x a_y1 a_y2 a_z k_lx k_ly k_lz k_nz xi", real=True)


def G_matrix(px, py, pz):
    """G_i of paper Eq. (1) as printed (position of the isolator's upper end)."""
    return sp.Matrix([[1, 0, 0, 0, pz, -py],
                      [0, 1, 0, -pz, 0, px],
                      [0, 0, 1, py, -px, 0]])


def eq1(positions, T_list, laws, dampings):
    """Symbolic Eq. (1) restoring force R (6,) and transmitted force sum_i T^T f (3,).

    ``laws[i][a]`` is a list of polynomial coefficients (c_1, c_2, ...) on local axis a.
    """
    q = sp.Matrix(q_sym)
    qd = sp.Matrix(qd_sym)
    R = sp.zeros(6, 1)
    Ft = sp.zeros(3, 1)
    for p, T, law, c in zip(positions, T_list, laws, dampings, strict=True):
        G = G_matrix(*p)
        u = T * G * q
        du = T * G * qd
        f = sp.Matrix([sum(ck * u[a] ** (k + 1) for k, ck in enumerate(law[a])) + c[a] * du[a]
                       for a in range(3)])
        R += G.T * T.T * f
        Ft += T.T * f
    return R, Ft


# ---------------------------------------------------------------- paper layout
def paper_positions():
    # PHYSICS.md §1: isolator tops at z = -a_z (a_z = H_z h_c > 0), Fig. 1 numbering
    xy = [(a_x, -a_y1), (a_x, -a_y2), (a_x, a_y2), (a_x, a_y1),
          (-a_x, a_y1), (-a_x, a_y2), (-a_x, -a_y2), (-a_x, -a_y1)]
    return [(px, py, -a_z) for px, py in xy]


@pytest.fixture(scope="module")
def paper_eq1():
    n = 8
    law = [[k_lx / n], [k_ly / n], [k_lz / n, 0, k_nz / n]]
    R, Ft = eq1(paper_positions(), [sp.eye(3)] * n, [law] * n, [[xi / n] * 3] * n)
    return sp.expand(R), sp.expand(Ft)


def eq11_printed():
    """Paper Eq. (11) as printed, without the accelerations (left side minus M q'')."""
    R = half = sp.Rational(1, 2)
    th = sp.Rational(3, 2)
    R = [
        xi * xd - xi * a_z * bed + k_lx * x - k_lx * a_z * be,
        xi * yd + xi * a_z * ald + k_ly * y + k_ly * a_z * al,
        xi * zd + k_lz * z + k_nz * z**3 + th * k_nz * a_y1**2 * z * al**2
        + th * k_nz * a_y2**2 * z * al**2 + 3 * k_nz * a_x**2 * z * be**2,
        a_z * k_ly * y + a_z * xi * yd + a_z**2 * k_ly * al + half * a_y1**2 * k_lz * al
        + half * a_y2**2 * k_lz * al
        + th * a_y1**2 * k_nz * z**2 * al + th * a_y2**2 * k_nz * z**2 * al
        + half * a_y1**4 * k_nz * al**3 + half * a_y2**4 * k_nz * al**3
        + half * xi * a_y1**2 * ald + half * xi * a_y2**2 * ald + xi * a_z**2 * ald
        + th * a_x**2 * a_y1**2 * k_nz * al * be**2 + th * a_x**2 * a_y2**2 * k_nz * al * be**2,
        -a_z * k_lx * x - xi * a_z * xd + a_z**2 * k_lx * be + a_x**2 * k_lz * be
        + 3 * a_x**2 * k_nz * z**2 * be
        + th * a_x**2 * a_y1**2 * k_nz * al**2 * be + th * a_x**2 * a_y2**2 * k_nz * al**2 * be
        + a_x**4 * k_nz * be**3 + xi * a_x**2 * bed + xi * a_z**2 * bed,
        half * a_y1**2 * k_lx * ga + half * a_y2**2 * k_lx * ga + a_x**2 * k_ly * ga
        + xi * a_x**2 * gad + half * xi * a_y1**2 * gad + half * xi * a_y2**2 * gad,
    ]
    return sp.Matrix(R)


def eq13_printed():
    """Paper Eq. (13) as printed: forces transmitted to the foundation."""
    th = sp.Rational(3, 2)
    return sp.Matrix([
        xi * xd - xi * a_z * bed + k_lx * x - k_lx * a_z * be,
        xi * yd + xi * a_z * ald + k_ly * y + k_ly * a_z * al,
        xi * zd + k_lz * z + k_nz * z**3 + th * k_nz * a_y1**2 * z * al**2
        + th * k_nz * a_y2**2 * z * al**2 + 3 * k_nz * a_x**2 * z * be**2,
    ])


def test_eq1_equals_eq11_and_eq13_symbolically(paper_eq1):
    # PHYSICS.md §1: with z_i = -a_z, Eq. (11) and (13) equal Eq. (1) term by term
    R, Ft = paper_eq1
    assert sp.expand(R - eq11_printed()) == sp.zeros(6, 1)
    assert sp.expand(Ft - eq13_printed()) == sp.zeros(3, 1)


def test_sign_of_a_z_matters(paper_eq1):
    # PHYSICS.md §1: with the tops at z = +a_z the x-beta / y-alpha couplings flip sign,
    # so the test above can fail (it is not vacuous)
    n = 8
    law = [[k_lx / n], [k_ly / n], [k_lz / n, 0, k_nz / n]]
    flipped = [(px, py, a_z) for px, py, _ in paper_positions()]
    R, _ = eq1(flipped, [sp.eye(3)] * n, [law] * n, [[xi / n] * 3] * n)
    assert sp.expand(R - eq11_printed()) != sp.zeros(6, 1)


CASES = [(2 / 3, 1.0, 0.5, 0.06), (0.667, 0.0, 0.25, 0.06), (0.8, 0.5, 0.75, 0.1),
         (1.0, 1.0, 0.5, 0.0), (0.9, 2.0, 1.0, 0.03)]


@pytest.mark.parametrize("l_hat,H_z,D_r,xi_v", CASES)
def test_standard_system_equals_eq1_eq11_eq13(paper_eq1, l_hat, H_z, D_r, xi_v):
    R1, Ft1 = paper_eq1
    klz, knz = hslds_coefficients(l_hat)
    # Table 1 geometry, PHYSICS.md §1: k_lx = k_ly = 1
    vals = {a_x: 1.0, a_y1: 2.4, a_y2: D_r * 2.4, a_z: H_z * 0.07, k_lx: 1.0, k_ly: 1.0,
            k_lz: klz, k_nz: knz, xi: xi_v}
    args = list(q_sym) + list(qd_sym)
    f_eq1 = sp.lambdify(args, list(R1.subs(vals)) + list(Ft1.subs(vals)), "numpy")
    f_eq11 = sp.lambdify(args, list(eq11_printed().subs(vals)) + list(eq13_printed().subs(vals)),
                         "numpy")
    rng = np.random.default_rng(1)
    q = rng.normal(scale=0.2, size=(20, 6))
    qd = rng.normal(scale=0.2, size=(20, 6))
    sysm = standard_system(l_hat, H_z, D_r, xi_v)
    ours = np.concatenate([sysm.restoring_force(q, qd), sysm.transmitted_force(q, qd)], axis=1)
    ref = np.concatenate([sysm.restoring_force(q, qd, method="reference"),
                          sysm.transmitted_force(q, qd, method="reference")], axis=1)
    for f in (f_eq1, f_eq11):
        want = np.array([np.broadcast_to(v, (20,)) for v in f(*q.T, *qd.T)]).T
        for got in (ours, ref):
            err = np.max(np.abs(got - want), axis=1) / np.max(np.abs(want), axis=1)
            assert np.all(err < 1e-12), err.max()


# ---------------------------------------------------------------- random layouts
def _random_layout(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 11))
    pos = rng.uniform(-2, 2, size=(n, 3))
    T = Rotation.random(n, random_state=seed).as_matrix()
    laws = [[list(rng.uniform(0.2, 2.0, size=1)) + list(rng.normal(size=int(rng.integers(0, 7))))
             for _ in range(3)] for _ in range(n)]
    damp = rng.uniform(0, 0.5, size=(n, 3))
    # inertia with products of inertia (Eq. 2) of three point masses at A's columns, plus
    # a sphere's: symmetric positive definite and a body's (I1 + I2 >= I3)
    A = rng.normal(size=(3, 3))
    J = np.trace(A @ A.T) * np.eye(3) - A @ A.T + np.eye(3)
    body = RigidBody(float(rng.uniform(0.5, 5.0)), J)
    isolators = [Isolator(pos[i], laws=tuple(PolynomialLaw(tuple(laws[i][a])) for a in range(3)),
                          damping=damp[i], orientation=T[i]) for i in range(n)]
    return System(body, isolators), pos, T, laws, damp, rng


@pytest.fixture(scope="module")
def generic_isolator():
    """Eq. (1) for one isolator with symbolic position, orientation, law and damping.

    Returns an mpmath function of (q, qd, position, T, coefficients, damping) giving the
    isolator's contribution to R (6,), the transmitted force (3,) and dR/dq (36,); the
    random-layout reference sums these in 40-digit arithmetic (no round-off at 1e-12).
    """
    p = sp.symbols("p0:3", real=True)
    t = sp.symbols("t0:9", real=True)
    c = [sp.symbols(f"c{a}_1:8", real=True) for a in range(3)]
    d = sp.symbols("d0:3", real=True)
    law = [[c[a][k] for k in range(7)] for a in range(3)]
    R, Ft = eq1([p], [sp.Matrix(3, 3, t)], [law], [d])
    K = R.jacobian(sp.Matrix(q_sym))
    args = [*q_sym, *qd_sym, *p, *t, *c[0], *c[1], *c[2], *d]
    return sp.lambdify(args, [*R, *Ft, *K], "mpmath", cse=True)


def _eq1_exact(fn, q, qd, pos, T, laws, damp):
    import mpmath

    with mpmath.workdps(40):
        tot = [mpmath.mpf(0)] * 45
        for i in range(len(pos)):
            coef = [list(map(mpmath.mpf, law_a)) + [mpmath.mpf(0)] * (7 - len(law_a))
                    for law_a in laws[i]]
            vals = fn(*map(mpmath.mpf, q), *map(mpmath.mpf, qd), *map(mpmath.mpf, pos[i]),
                      *map(mpmath.mpf, T[i].ravel()), *coef[0], *coef[1], *coef[2],
                      *map(mpmath.mpf, damp[i]))
            tot = [a + b for a, b in zip(tot, vals, strict=True)]
        out = np.array([float(v) for v in tot])
    return out[:6], out[6:9], out[9:].reshape(6, 6)


@pytest.mark.parametrize("seed", range(8))
def test_random_layouts_compiled_reference_symbolic_agree(generic_isolator, seed):
    # random N, positions, orientations, polynomial laws (degree 1-7), damping, and an
    # inertia tensor with products of inertia
    sysm, pos, T, laws, damp, rng = _random_layout(seed)
    J = sysm.body.inertia
    assert np.array_equal(sysm.mass_matrix[3:, 3:], J) and np.any(J[np.triu_indices(3, 1)] != 0)
    for _ in range(3):
        q = rng.normal(scale=0.3, size=6)
        qd = rng.normal(scale=0.3, size=6)
        want_R, want_F, want_K = _eq1_exact(generic_isolator, q, qd, pos, T, laws, damp)
        for method in ("compiled", "reference"):
            got_R = sysm.restoring_force(q, qd, method=method)
            got_F = sysm.transmitted_force(q, qd, method=method)
            got_K = sysm.tangent_stiffness(q, method=method)
            assert np.max(np.abs(got_R - want_R)) <= 1e-12 * np.max(np.abs(want_R))
            assert np.max(np.abs(got_F - want_F)) <= 1e-12 * np.max(np.abs(want_F))
            # tangent stiffness = the symbolic Jacobian of Eq. (1)
            assert np.max(np.abs(got_K - want_K)) <= 1e-12 * np.max(np.abs(want_K))


def test_random_layout_mass_matrix_is_eq2():
    # Eq. (2): lower-right block [[Ixx, -Ixy, -Ixz], [-Iyx, Iyy, -Iyz], [-Izx, -Izy, Izz]]
    Ixx, Iyy, Izz, Ixy, Ixz, Iyz = 3.0, 4.0, 5.0, 0.4, -0.3, 0.2
    body = RigidBody.from_moments(2.5, Ixx, Iyy, Izz, Ixy=Ixy, Ixz=Ixz, Iyz=Iyz)
    want = np.zeros((6, 6))
    want[:3, :3] = 2.5 * np.eye(3)
    want[3:, 3:] = [[Ixx, -Ixy, -Ixz], [-Ixy, Iyy, -Iyz], [-Ixz, -Iyz, Izz]]
    sysm = System(body, [Isolator(p, (1, 1, 1)) for p in [(1, 1, 0), (-1, 1, 0), (0, -1, 0)]])
    assert np.array_equal(sysm.mass_matrix, want)
