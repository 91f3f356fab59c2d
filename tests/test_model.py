"""Force laws, isolators and the assembled System against independent references."""

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from hslds import (
    CubicLaw,
    Excitation,
    Isolator,
    LinearLaw,
    PolynomialLaw,
    RigidBody,
    SnubberLaw,
    System,
    ThreeSpringLaw,
    hslds_coefficients,
    hslds_law,
)
from hslds.model.isolator import orientation_from_euler
from hslds.paper import standard_system

finite = st.floats(-3.0, 3.0, allow_nan=False)


# ---------------------------------------------------------------- laws
@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-5, 5, allow_nan=False), min_size=1, max_size=7),
       st.floats(-2.0, 2.0, allow_nan=False))
def test_polynomial_horner_equals_power_sum(coeffs, u):
    # compiled Horner form (laws._poly) vs the plain power sum of force_reference
    law = PolynomialLaw(tuple(coeffs))
    f, k = law(u)
    fr, kr = law.force_reference(u)
    scale_f = sum(abs(c) * abs(u) ** (n + 1) for n, c in enumerate(coeffs)) + 1e-300
    scale_k = sum((n + 1) * abs(c) * abs(u) ** n for n, c in enumerate(coeffs)) + 1e-300
    assert abs(f - fr) <= 1e-14 * scale_f
    assert abs(k - kr) <= 1e-14 * scale_k


def test_polynomial_tangent_is_derivative():
    law = PolynomialLaw((1.3, -0.4, 2.0, 0.0, -0.7, 0.2, 0.05))
    u = np.linspace(-1.5, 1.5, 31)
    h = 1e-6
    fd = (law(u + h)[0] - law(u - h)[0]) / (2 * h)
    assert np.allclose(law(u)[1], fd, rtol=1e-8, atol=1e-8)


def test_linear_and_cubic_laws():
    assert LinearLaw(2.5).coefficients == (2.5,)
    assert LinearLaw(2.5).is_linear and not CubicLaw(1.0, 2.0).is_linear
    f, k = CubicLaw(1.5, 2.0)(0.3)
    assert f == pytest.approx(1.5 * 0.3 + 2.0 * 0.027, rel=1e-15)
    assert k == pytest.approx(1.5 + 6.0 * 0.09, rel=1e-15)


def test_hslds_coefficients_paper_values():
    # PHYSICS.md §1: k_lz = 1 - 2(1 - l)/l, k_nz = (1 - l^2)/l^3; QZS at 2/3, ELS at 1
    assert hslds_coefficients(2 / 3) == pytest.approx((0.0, 1.875), abs=1e-14)
    assert hslds_coefficients(1.0) == (1.0, 0.0)
    klz, _ = hslds_coefficients(0.667)
    assert klz == pytest.approx(0.0015, abs=1e-6)  # the paper's "QZS" value 0.667
    # stiffness ratio alpha scales the oblique springs' share
    klz, knz = hslds_coefficients(0.8, stiffness_ratio=0.5)
    assert (klz, knz) == pytest.approx((1 - 2 * 0.5 * 0.2 / 0.8, 0.5 * 0.36 / 0.512), rel=1e-15)


def test_three_spring_taylor_series_is_hslds_coefficients():
    # symbolic series of the exact three-spring force (PHYSICS.md §1: the paper's law is its
    # cubic Taylor expansion) for symbolic l and alpha
    u, l, a, kv, h = sp.symbols("u l alpha k_v h", positive=True)
    f = kv * u * (1 + 2 * a * (1 - 1 / sp.sqrt((1 - l**2) * (u / h) ** 2 + l**2)))
    ser = sp.series(f, u, 0, 5).removeO()
    c1 = sp.simplify(ser.coeff(u, 1))
    c3 = sp.simplify(ser.coeff(u, 3))
    assert sp.simplify(ser.coeff(u, 2)) == 0 and sp.simplify(ser.coeff(u, 4)) == 0
    assert sp.simplify(c1 - kv * (1 - 2 * a * (1 - l) / l)) == 0
    assert sp.simplify(c3 - kv * a * (1 - l**2) / l**3 / h**2) == 0
    for lv, av in [(2 / 3, 1.0), (0.8, 1.0), (0.9, 0.5)]:
        klz, knz = hslds_coefficients(lv, av)
        assert float(c1.subs({kv: 1, l: lv, a: av})) == pytest.approx(klz, abs=1e-14)
        assert float(c3.subs({kv: 1, l: lv, a: av, h: 1})) == pytest.approx(knz, rel=1e-13)
    # the compiled exact law evaluates the same expression; and matches the series at small u
    law = ThreeSpringLaw(k_v=2.0, l_hat=0.75, alpha=0.8, h=0.3)
    fnum = sp.lambdify(u, f.subs({kv: 2.0, l: 0.75, a: 0.8, h: 0.3}))
    dnum = sp.lambdify(u, sp.diff(f, u).subs({kv: 2.0, l: 0.75, a: 0.8, h: 0.3}))
    for uv in (-0.5, -0.01, 0.003, 0.2, 1.0):
        fc, kc = law(uv)
        assert fc == pytest.approx(fnum(uv), rel=1e-13)
        assert kc == pytest.approx(dnum(uv), rel=1e-12)
        fr, kr = law.force_reference(uv)
        assert fr == pytest.approx(fc, rel=1e-14) and kr == pytest.approx(kc, rel=1e-14)
    cubic = hslds_law(0.75, k_z=2.0, length=0.3, stiffness_ratio=0.8)
    uv = 1e-3
    assert law(uv)[0] == pytest.approx(cubic(uv)[0], rel=1e-9)  # O(u^4) relative difference


def test_snubber_law():
    law = SnubberLaw(k1=2.0, k3=0.5, gap=0.1, k_snubber=50.0)
    u = np.array([-0.3, -0.1 - 1e-12, -0.05, 0.0, 0.05, 0.1 + 1e-12, 0.3])
    f, k = law(u)
    fr, kr = law.force_reference(u)
    assert np.allclose(f, fr, rtol=1e-15, atol=0) and np.array_equal(k, kr)
    # odd, continuous at the gap, slope jumps by k_snubber there
    assert np.allclose(law(-u)[0], -f, rtol=1e-15)
    base = 2.0 * 0.3 + 0.5 * 0.027
    assert f[-1] == pytest.approx(base + 50.0 * 0.2, rel=1e-14)
    fg_in, kg_in = law(0.1 - 1e-9)
    fg_out, kg_out = law(0.1 + 1e-9)
    assert fg_out - fg_in == pytest.approx(0.0, abs=1e-6)
    assert kg_out - kg_in == pytest.approx(50.0, rel=1e-6)
    fd = (law(0.3 + 1e-6)[0] - law(0.3 - 1e-6)[0]) / 2e-6
    assert fd == pytest.approx(law(0.3)[1], rel=1e-8)


# ---------------------------------------------------------------- orientation
def test_orientation_from_euler():
    # (0, 30, 0) tilts the isolator's z axis by 30 degrees towards +x: row 2 of T
    T = orientation_from_euler((0.0, 30.0, 0.0))
    assert np.allclose(T[2], [np.sin(np.pi / 6), 0.0, np.cos(np.pi / 6)], atol=1e-15)
    assert np.allclose(T @ T.T, np.eye(3), atol=1e-15)
    # same as scipy's matrix transposed, intrinsic variant
    R = Rotation.from_euler("ZYX", [10, 20, 30], degrees=True).as_matrix()
    assert np.allclose(orientation_from_euler((10, 20, 30), "ZYX"), R.T, atol=1e-15)
    assert np.array_equal(orientation_from_euler((0, 0, 90)),
                          np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]))
    with pytest.raises(ValueError, match="sequence"):
        orientation_from_euler((0, 0, 0), "xxy")


def test_inclined_isolator_force_direction():
    # an isolator whose own z axis is tilted: pushing along global z deflects its z axis
    # by cos(theta) and returns the force T^T f
    th = np.deg2rad(25.0)
    T = orientation_from_euler((0.0, 25.0, 0.0))
    iso = Isolator((0.0, 0.0, 0.0), (0.0, 0.0, 3.0), orientation=T)
    body = RigidBody(1.0, np.eye(3))
    others = [Isolator(p, (1.0, 1.0, 1.0)) for p in [(1, 1, 0), (-1, 1, 0), (0, -1, 0)]]
    sysm = System(body, [iso, *others])
    q = np.array([0.0, 0.0, 0.01, 0.0, 0.0, 0.0])
    u = sysm.deflections(q)[0]
    assert u == pytest.approx(0.01 * np.array([-np.sin(th), 0.0, np.cos(th)]), abs=1e-16)
    f = sysm.isolator_forces(q)[0]
    assert f == pytest.approx(T[2] * 3.0 * np.cos(th) * 0.01, abs=1e-16)


# ---------------------------------------------------------------- System
def _random_system(seed, n=None):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 10)) if n is None else n
    pos = rng.uniform(-2, 2, size=(n, 3))
    T = Rotation.random(n, random_state=seed).as_matrix()
    laws = []
    for _ in range(n):
        axes = []
        for _a in range(3):
            pick = rng.integers(0, 3)
            if pick == 0:
                axes.append(PolynomialLaw(tuple(rng.uniform(0.2, 2, size=rng.integers(1, 8)))))
            elif pick == 1:
                axes.append(SnubberLaw(float(rng.uniform(0.2, 2)), float(rng.uniform(0, 1)),
                                       gap=float(rng.uniform(0.05, 0.3)),
                                       k_snubber=float(rng.uniform(0, 10))))
            else:
                axes.append(ThreeSpringLaw(float(rng.uniform(0.5, 2)),
                                           float(rng.uniform(0.6, 1.0)),
                                           float(rng.uniform(0, 1.5)), float(rng.uniform(0.2, 2))))
        laws.append(tuple(axes))
    # three point masses at A's columns plus a sphere: a body's inertia (I1 + I2 >= I3)
    A = rng.normal(size=(3, 3))
    body = RigidBody(float(rng.uniform(0.5, 3)), np.trace(A @ A.T) * np.eye(3) - A @ A.T
                     + np.eye(3))
    iso = [Isolator(pos[i], laws=laws[i], damping=rng.uniform(0, 0.3, 3), orientation=T[i])
           for i in range(n)]
    return System(body, iso), rng


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_compiled_equals_reference_all_laws(seed):
    sysm, rng = _random_system(seed)
    q = rng.normal(scale=0.3, size=(4, 6))
    qd = rng.normal(scale=0.3, size=(4, 6))
    for name in ("restoring_force", "transmitted_force", "isolator_forces"):
        a = getattr(sysm, name)(q, qd)
        b = getattr(sysm, name)(q, qd, method="reference")
        assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(b))
    Ka = sysm.tangent_stiffness(q)
    Kb = sysm.tangent_stiffness(q, method="reference")
    assert np.max(np.abs(Ka - Kb)) <= 1e-12 * np.max(np.abs(Kb))


def test_tangent_stiffness_equals_finite_differences():
    # all three law families (polynomial, snubber, exact three-spring), off the rest state
    sysm, rng = _random_system(7, n=6)
    q = rng.normal(scale=0.2, size=6)
    h = 1e-6
    fd = np.empty((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        fd[:, j] = (sysm.restoring_force(q + e) - sysm.restoring_force(q - e)) / (2 * h)
    K = sysm.tangent_stiffness(q)
    assert np.max(np.abs(K - fd)) <= 1e-7 * np.max(np.abs(K))
    assert np.allclose(K, K.T, rtol=0, atol=1e-13 * np.max(np.abs(K)))
    # damping matrix = d R / d qdot
    C = np.array([sysm.restoring_force(q, np.eye(6)[j]) - sysm.restoring_force(q)
                  for j in range(6)]).T
    assert np.allclose(sysm.damping_matrix, C, rtol=1e-12, atol=1e-14)


def test_force_and_moment_balance():
    # independent statics: generalized force = (sum f_i, sum r_i x f_i) for any layout
    sysm, rng = _random_system(3)
    q = rng.normal(scale=0.2, size=6)
    qd = rng.normal(scale=0.2, size=6)
    f = sysm.isolator_forces(q, qd)
    R = sysm.restoring_force(q, qd)
    assert np.allclose(R[:3], f.sum(axis=0), rtol=1e-13, atol=1e-14)
    assert np.allclose(R[3:], np.cross(sysm.positions, f).sum(axis=0), rtol=1e-12, atol=1e-13)
    assert np.allclose(sysm.transmitted_force(q, qd), f.sum(axis=0), rtol=1e-13, atol=1e-14)


def test_deflection_is_translation_plus_rotation_cross_position():
    # PHYSICS.md §1: u_i = G_i q = u_c + theta x r_i (global axes, identity orientation)
    pos = np.array([(1.0, 2.0, -0.5), (-1.0, 0.5, 0.3), (0.2, -1.0, 0.0)])
    sysm = System(RigidBody(1.0, np.eye(3)), [Isolator(p, (1, 1, 1)) for p in pos])
    q = np.array([0.1, -0.2, 0.3, 0.01, -0.02, 0.03])
    want = q[:3] + np.cross(q[3:], pos)
    assert np.allclose(sysm.deflections(q), want, rtol=1e-15, atol=1e-17)


def test_batches_keep_leading_axes():
    sysm = standard_system(0.8)
    rng = np.random.default_rng(0)
    q = rng.normal(scale=0.1, size=(2, 3, 6))
    qd = rng.normal(scale=0.1, size=(2, 3, 6))
    assert sysm.restoring_force(q, qd).shape == (2, 3, 6)
    assert sysm.transmitted_force(q, qd).shape == (2, 3, 3)
    assert sysm.isolator_forces(q, qd).shape == (2, 3, 8, 3)
    assert sysm.tangent_stiffness(q).shape == (2, 3, 6, 6)
    assert sysm.deflections(q).shape == (2, 3, 8, 3)
    one = sysm.restoring_force(q[1, 2], qd[1, 2])
    assert np.array_equal(sysm.restoring_force(q, qd)[1, 2], one)


def test_linear_system_is_homogeneous():
    sysm, rng = _random_system(11)
    lin = System(sysm.body, [Isolator(p, rng.uniform(0.5, 2, 3), damping=(0.1, 0.2, 0.3),
                                      orientation=t)
                             for p, t in zip(sysm.positions, sysm.orientations, strict=True)])
    assert lin.is_linear and not sysm.is_linear
    q = rng.normal(size=6)
    qd = rng.normal(size=6)
    assert np.allclose(lin.restoring_force(3.0 * q, 3.0 * qd), 3.0 * lin.restoring_force(q, qd),
                       rtol=1e-13, atol=1e-13)
    # K q + C qd for a linear system
    assert np.allclose(lin.restoring_force(q, qd),
                       lin.tangent_stiffness() @ q + lin.damping_matrix @ qd, rtol=1e-12)


def test_standard_system_damping_is_xi_times_els_stiffness():
    # PHYSICS.md §1: damping matrix = xi * (ELS stiffness matrix), for any l_hat
    for l_hat, H_z, D_r in [(2 / 3, 1.0, 0.5), (0.9, 0.5, 0.25)]:
        s = standard_system(l_hat, H_z, D_r, xi=0.06)
        els = standard_system(1.0, H_z, D_r, xi=0.06)
        assert np.allclose(s.damping_matrix, 0.06 * els.tangent_stiffness(), rtol=1e-14,
                           atol=1e-16)


def test_excitation_at_point_and_unbalance():
    F = np.array([0.005, 0.005, 0.01])
    s = np.array([0.8, 1.92, -0.07])
    e = Excitation.at_point(F, s)
    # Eq. (15): Mx = sy Fz - sz Fy, My = sz Fx - sx Fz, Mz = sx Fy - sy Fx
    want = [s[1] * F[2] - s[2] * F[1], s[2] * F[0] - s[0] * F[2], s[0] * F[1] - s[1] * F[0]]
    assert np.allclose(e.amplitude[3:].real, want, rtol=1e-15)
    assert np.array_equal(e.force_magnitude, F)
    u = Excitation.rotating_unbalance(0.2, axis="x", point=(0.0, 0.0, 0.5))
    t = np.linspace(0, 2 * np.pi, 7)
    Ft = np.real(u.amplitude_at(3.0)[None, :3] * np.exp(1j * 3.0 * t)[:, None])
    # |F| = m e Omega^2 at every instant, rotating in the y-z plane
    assert np.allclose(np.linalg.norm(Ft, axis=1), 0.2 * 9.0, rtol=1e-14)
    assert np.allclose(Ft[:, 0], 0.0)
    assert u.amplitude_at(np.array([1.0, 2.0])).shape == (2, 6)


# ---------------------------------------------------------------- paper excitation, units
def test_eccentric_excitation_is_eq15_at_the_paper_point():
    # paper Eq. (15), PHYSICS.md section 1: F = (0.005, 0.005, 0.01) at
    # s = (0.8 a_x, 0.8 b_c, -h_c) = (0.8, 1.92, -0.07); moments typed from Eq. (15):
    # Mx = sy Fz - sz Fy = 1.92*0.01 + 0.07*0.005 = 0.01955
    # My = sz Fx - sx Fz = -0.07*0.005 - 0.8*0.01 = -0.00835
    # Mz = sx Fy - sy Fx = 0.8*0.005 - 1.92*0.005 = -0.0056
    from hslds.paper import eccentric_excitation

    exc = eccentric_excitation()
    ref = Excitation.at_point((0.005, 0.005, 0.01), (0.8, 1.92, -0.07))
    np.testing.assert_allclose(exc.amplitude, ref.amplitude, rtol=1e-15, atol=1e-18)
    typed = np.array([0.005, 0.005, 0.01, 0.01955, -0.00835, -0.0056])
    np.testing.assert_allclose(exc.amplitude.real, typed, rtol=1e-12, atol=1e-15)
    assert np.all(exc.amplitude.imag == 0) and exc.frequency_power == 0.0
    # the moment does not follow the installation height: s_z stays -h_c while the
    # isolator tops move to z = -H_z h_c (a point at -H_z h_c would give another moment)
    for H_z in (0.0, 0.5, 2.0):
        tops = standard_system(H_z=H_z).positions
        np.testing.assert_allclose(tops[:, 2], -H_z * 0.07, rtol=1e-15)
        np.testing.assert_allclose(eccentric_excitation().amplitude, exc.amplitude, rtol=0)
        if H_z != 1.0:
            moved = Excitation.at_point((0.005, 0.005, 0.01), (0.8, 1.92, -H_z * 0.07))
            assert np.max(np.abs(moved.amplitude[3:] - exc.amplitude[3:])) > 1e-5


def test_system_units_label_the_results_and_default_to_si():
    from hslds.model.system import UnitLabels
    from hslds.paper import TABLE_1, raft_geometry, standard_system_si

    body = RigidBody(2.0, np.eye(3))
    isos = [Isolator(p, laws=(LinearLaw(1.0),) * 3) for p in raft_geometry()]
    plain = System(body, isos)  # the positional call of before: SI
    assert plain.units == UnitLabels.si() and plain.units.length == "m"
    assert plain.units.stiffness == "N/m" and plain.units.angular_frequency == "rad/s"
    paper = System(body, isos, units="paper")
    assert paper.units == UnitLabels.paper(8) and "units='paper'" in repr(paper)
    # the paper's scales (text after Eq. 2): l_c, N k_z l_c, N k_z l_c^2, 1/omega_n
    p = standard_system().units
    assert (p.length, p.force, p.moment, p.time, p.angle) == (
        "l_c", "8 k_z l_c", "8 k_z l_c^2", "1/omega_n", "rad")
    assert p.stiffness == "8 k_z" and UnitLabels.paper(4).force == "4 k_z l_c"
    si, _ = standard_system_si(1.0e4, [1.0, 2.0, 3.0], 1.0e6, 1.5, 1.0, 0.3)
    assert (si.units.length, si.units.force, si.units.moment) == ("m", "N", "N m")
    for bad in ("imperial", 3, None):
        with pytest.raises(ValueError, match="'units'"):
            System(body, isos, units=bad)
    with pytest.raises(ValueError, match="n_isolators"):
        UnitLabels.paper(0)
    # raft_geometry's defaults are Table 1 (lengths in l_c, b_c = a_y1)
    np.testing.assert_array_equal(
        raft_geometry(),
        raft_geometry(TABLE_1["H_z"], TABLE_1["D_r"], a_x=TABLE_1["a_x"],
                      b_c=TABLE_1["a_y1"], h_c=TABLE_1["h_c"]))
    g = raft_geometry()
    assert g[0].tolist() == [1.0, -2.4, -0.07] and g[1, 1] == -1.2  # a_y2 = D_r b_c
