"""Linear analysis (modes, transmissibility) against closed forms and brute force."""

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

import hslds
from hslds import Excitation, Isolator, RigidBody, System
from hslds.paper import eccentric_excitation, standard_system, vertical_excitation

BLOCKS = ([0, 4], [1, 3], [2], [5])  # x-beta, y-alpha, z, gamma


@pytest.mark.parametrize("l_hat,H_z,D_r", [(2 / 3, 1.0, 0.5), (0.8, 0.5, 0.25), (1.0, 2.0, 0.75)])
def test_paper_raft_blocks_separate(l_hat, H_z, D_r):
    # Eq. (11): x couples only to beta, y only to alpha; z and gamma alone (at rest)
    s = standard_system(l_hat, H_z, D_r, xi=0.06)
    K = s.tangent_stiffness()
    C = s.damping_matrix
    mask = np.ones((6, 6), bool)
    for b in BLOCKS:
        mask[np.ix_(b, b)] = False
    # zero up to the round-off of summing the symmetric +-a_y terms
    assert np.all(np.abs(K[mask]) <= 1e-14 * np.abs(K).max())
    assert np.all(np.abs(C[mask]) <= 1e-14 * np.abs(C).max())
    if H_z > 0:
        assert K[0, 4] != 0 and K[1, 3] != 0  # and the couplings are really there
    if l_hat == 2 / 3:
        return  # exact QZS: z, alpha, beta all have zero stiffness, the mode basis is free
    m = hslds.modes(s)
    for j in range(6):
        e = np.abs(m.energy[:, j])
        inside = [sum(e[b]) for b in BLOCKS]
        assert max(inside) == pytest.approx(1.0, abs=1e-12)


def test_els_vertical_frequency_one_and_nonlinear_ones():
    # PHYSICS.md §1: stiffness sums normalised by 8 k_z, so the ELS has omega_n = 1;
    # the linearised HSLDS raft's vertical mode is sqrt(k_lz)
    for l_hat in (1.0, 0.9, 0.8):
        m = hslds.modes(standard_system(l_hat))
        jz = int(np.argmax(m.energy[2]))
        klz, _ = hslds.hslds_coefficients(l_hat)
        assert m.frequencies[jz] == pytest.approx(np.sqrt(klz), rel=1e-13)
        assert m.energy[2, jz] == pytest.approx(1.0, abs=1e-13)
    m = hslds.modes(standard_system(1.0, H_z=0.0))
    # H_z = 0, ELS, Eq. (11) decoupled: x, y, z: 1; beta: a_x^2 = 1;
    # alpha: (a_y1^2 + a_y2^2)/2 = 3.6; gamma: a_x^2 + (a_y1^2 + a_y2^2)/2 = 4.6
    assert np.allclose(m.eigenvalues, [1, 1, 1, 1, 3.6, 4.6], rtol=1e-13)


def test_els_tz_crosses_zero_db_at_sqrt2():
    # PHYSICS.md §3: the ELS T_z under Eq. (14) crosses 0 dB at exactly sqrt(2)
    # (single-DOF transmissibility is 1 at Omega = sqrt(2) for every damping)
    s = standard_system(1.0, xi=0.06)
    exc = vertical_excitation()

    def tz(W):
        return hslds.linear_transmissibility(s, exc, [W]).db[0, 2]

    root = brentq(tz, 1.2, 1.6, xtol=1e-14, rtol=1e-15)
    assert abs(root - np.sqrt(2)) < 1e-9
    # and the whole curve is the single-DOF closed form (xi = c omega_n / k: 2 zeta = xi)
    W = np.linspace(0.05, 4.0, 80)
    T = hslds.linear_transmissibility(s, exc, W)
    closed = 10 * np.log10((1 + (0.06 * W) ** 2) / ((1 - W**2) ** 2 + (0.06 * W) ** 2))
    assert np.allclose(T.db[:, 2], closed, rtol=0, atol=1e-10)
    assert np.all(np.isnan(T.db[:, :2]))  # no x, y force: no reference, reported as NaN
    # Eq. (14) through the CG: alpha, beta stay exactly zero (PHYSICS.md §1)
    # (to round-off: the off-block stiffness entries are ~1e-17, see the blocks test)
    assert np.max(np.abs(T.response[:, [0, 1, 3, 4, 5]])) < 1e-15 * np.max(np.abs(T.response))


def _random_body(rng):
    # three point masses at A's columns plus a sphere: a body's inertia (I1 + I2 >= I3)
    A = rng.normal(size=(3, 3))
    return RigidBody(float(rng.uniform(0.5, 3.0)),
                     np.trace(A @ A.T) * np.eye(3) - A @ A.T + 0.5 * np.eye(3))


def _random_linear_system(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(4, 9))
    T = Rotation.random(n, random_state=seed).as_matrix()
    iso = [Isolator(rng.uniform(-2, 2, 3), rng.uniform(0.3, 2, 3),
                    damping=rng.uniform(0.0, 0.2, 3), orientation=T[i]) for i in range(n)]
    return System(_random_body(rng), iso), rng


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_energy_fractions_sum_to_one(seed):
    s, _ = _random_linear_system(seed)
    m = hslds.modes(s)
    assert np.allclose(m.energy.sum(axis=0), 1.0, rtol=0, atol=1e-13)
    # mass-normalised shapes: Phi^T M Phi = I, Phi^T K Phi = diag(omega^2)
    Phi = m.shapes
    assert np.allclose(Phi.T @ s.mass_matrix @ Phi, np.eye(6), atol=1e-12)
    assert np.allclose(Phi.T @ s.tangent_stiffness() @ Phi, np.diag(m.eigenvalues), atol=1e-11)


def _brute_force(system, excitation, omega, q0=None):
    """12-state first-order system x' = A x + b e^{i W t}, steady state by a linear solve.

    K and C come from finite differences / unit states of restoring_force (not from
    tangent_stiffness), the transmitted force from System.transmitted_force applied to the
    real and imaginary parts of the complex response (linear in the increment).
    """
    q0 = np.zeros(6) if q0 is None else q0
    h = 1e-6
    K = np.empty((6, 6))
    C = np.empty((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = 1.0
        K[:, j] = (system.restoring_force(q0 + h * e)
                   - system.restoring_force(q0 - h * e)) / (2 * h)
        C[:, j] = system.restoring_force(q0, e) - system.restoring_force(q0)
    Minv = np.linalg.inv(system.mass_matrix)
    A = np.block([[np.zeros((6, 6)), np.eye(6)], [-Minv @ K, -Minv @ C]])
    X = np.empty((len(omega), 12), complex)
    Ft = np.empty((len(omega), 3), complex)
    eps = 1e-6

    def increment(part):
        # linear increment of the transmitted force along a real state (central difference)
        dq, dqd = eps * part[:6], eps * part[6:]
        return (system.transmitted_force(q0 + dq, dqd)
                - system.transmitted_force(q0 - dq, -dqd)) / (2 * eps)

    for n, W in enumerate(omega):
        b = np.concatenate([np.zeros(6), Minv @ excitation.amplitude_at(W)])
        X[n] = np.linalg.solve(1j * W * np.eye(12) - A, b)
        Ft[n] = increment(X[n].real) + 1j * increment(X[n].imag)
    return X[:, :6], Ft


@pytest.mark.parametrize("seed", [0, 1])
def test_linear_transmissibility_equals_first_order_brute_force(seed):
    s, rng = _random_linear_system(seed)
    exc = Excitation(force=rng.normal(size=3), moment=rng.normal(size=3))
    W = np.array([0.1, 0.7, 1.3, 2.9])
    T = hslds.linear_transmissibility(s, exc, W)
    Q, Ft = _brute_force(s, exc, W)
    assert np.allclose(T.response, Q, rtol=1e-7, atol=1e-9 * np.max(np.abs(Q)))
    assert np.allclose(T.transmitted, Ft, rtol=1e-6, atol=1e-8 * np.max(np.abs(Ft)))
    want_db = 20 * np.log10(np.abs(Ft) / np.abs(exc.amplitude[:3]))
    assert np.allclose(T.db, want_db, atol=1e-6)


def test_linear_transmissibility_about_an_offset_state():
    # nonlinear raft linearised at a static offset q0 (e.g. a swing equilibrium): the
    # tangent at q0 is used; brute force with finite-difference K at q0 agrees
    s = standard_system(0.8, xi=0.06)
    q0 = np.array([0.02, -0.01, 0.15, 0.01, 0.02, 0.0])
    exc = eccentric_excitation()
    W = np.array([0.3, 0.8, 1.5])
    T = hslds.linear_transmissibility(s, exc, W, q0=q0)
    Q, Ft = _brute_force(s, exc, W, q0=q0)
    assert np.allclose(T.response, Q, rtol=1e-6, atol=1e-8)
    assert np.allclose(T.transmitted, Ft, rtol=1e-5, atol=1e-8)
    # and it differs from the rest-state linearisation (the test can fail)
    T0 = hslds.linear_transmissibility(s, exc, W)
    assert np.max(np.abs(T0.db - T.db)) > 0.1


def test_exact_qzs_modes_are_zero_not_unstable():
    # l_hat = 2/3: k_lz = 0, the z, alpha, beta tangent stiffness vanishes at rest
    m = hslds.modes(standard_system(2 / 3))
    assert not np.any(m.unstable)
    assert np.sum(m.zero) == 3 and np.all(m.frequencies[m.zero] == 0.0)
    # a negative-stiffness direction is reported unstable
    s = System(RigidBody(1.0, np.eye(3)),
               [Isolator(p, (1.0, 1.0, -0.5 if p[0] > 0 else 1.0))
                for p in [(1, 1, 0), (1, -1, 0), (-1, 1, 0), (-1, -1, 0), (2, 0, 0)]])
    m = hslds.modes(s)
    assert np.any(m.unstable) and np.all(m.frequencies[m.unstable] < 0)


def test_plots_and_html():
    s = standard_system(0.8)
    m = hslds.modes(s)
    ax = m.plot()
    assert len(ax.patches) == 36 and ax.figure is not None
    html = m._repr_html_()
    # the contract table (status, message) then the mode table: header + 6 modes
    assert html.startswith("<table>") and "converged" in html
    assert html.split("</table>", 1)[1].count("<tr>") == 7
    T = hslds.linear_transmissibility(s, eccentric_excitation(), np.linspace(0.1, 3, 40))
    ax2 = T.plot()
    assert len(ax2.get_lines()) == 4  # T_x, T_y, T_z and the 0 dB line
    assert np.allclose(ax2.get_lines()[2].get_ydata(), T.db[:, 2])
    # drawing on given axes returns those axes
    from hslds.plotting import new_axes

    _, ax3 = new_axes()
    assert T.plot(ax=ax3, xscale="log") is ax3 and ax3.get_xscale() == "log"
    assert "T_z" in T._repr_html_()
    Tv = hslds.linear_transmissibility(s, vertical_excitation(), np.linspace(0.1, 3, 40))
    assert len(Tv.plot().get_lines()) == 2 and "not excited" in Tv._repr_html_()
    ds = T.to_xarray()
    assert ds["T"].shape == (40, 3)
    assert m.to_xarray()["energy_fraction"].shape == (6, 6)
    with pytest.raises(ValueError, match="xscale"):
        T.plot(xscale="db")


def test_unbalance_excitation_grows_with_omega_squared():
    s = standard_system(1.0, xi=0.06)
    u = Excitation.rotating_unbalance(1e-3, axis="x")
    W = np.array([0.5, 1.0, 2.0])
    T = hslds.linear_transmissibility(s, u, W)
    ref = np.abs(T.transmitted[:, 2]) / np.abs(u.amplitude_at(W)[:, 2])
    assert np.allclose(20 * np.log10(ref), T.db[:, 2], atol=1e-12)
    # the transmissibility itself is that of a unit harmonic force (same T_z curve)
    Tf = hslds.linear_transmissibility(s, Excitation(force=(0, 1e-3, 1e-3)), W)
    assert np.allclose(T.db[:, 2], Tf.db[:, 2], atol=1e-10)


def test_modes_match_scipy_generalized_eigenproblem_with_products_of_inertia():
    s, _ = _random_linear_system(5)
    lam = scipy.linalg.eigvals(s.tangent_stiffness(), s.mass_matrix)
    assert np.allclose(np.sort(lam.real), hslds.modes(s).eigenvalues, rtol=1e-10)
