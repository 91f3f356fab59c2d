"""Harmonic balance against independent references (issue 12, item 7).

References: finite differences of the residual (the exact Jacobian), the exact linear
frequency response (the ELS), the single-harmonic Duffing amplitude equation and its
fold condition (closed form), steady-state time integration at periodic points, and the
Floquet multipliers of a shooting solver (Hill's method).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import hslds
from hslds import Isolator, RigidBody, SnubberLaw, System, ThreeSpringLaw
from hslds.model import PolynomialLaw
from hslds.paper import eccentric_excitation, standard_system, vertical_excitation
from hslds.solvers.harmonic.balance import HarmonicBasis, HarmonicProblem


def _mixed_system():
    """Three isolators, tilted axes, snubber, three-spring and an asymmetric law."""
    body = RigidBody(2.0, np.diag([0.5, 0.7, 0.9]))
    laws = [(PolynomialLaw((1.0, 0.4, 2.0)), SnubberLaw(0.8, 0.5, 0.05, 4.0),
             ThreeSpringLaw(1.0, 0.7, 1.0, 0.3)),
            (SnubberLaw(1.2, 0.0, 0.1, 3.0), PolynomialLaw((0.9,)),
             PolynomialLaw((0.3, -0.5, 1.5))),
            (ThreeSpringLaw(1.0, 0.68, 0.8, 0.4), PolynomialLaw((1.1, 0.0, 0.7)),
             PolynomialLaw((0.7, 0.2)))]
    pos = [(0.6, 0.0, -0.1), (-0.3, 0.5, -0.1), (-0.3, -0.5, -0.1)]
    iso = [Isolator(p, laws=l, damping=(0.05, 0.04, 0.06),
                    orientation=hslds.orientation_from_euler((5.0 * i, -7.0, 3.0 * i)))
           for i, (p, l) in enumerate(zip(pos, laws, strict=True))]
    return System(body, iso)


def test_jacobian_is_the_exact_derivative_of_the_residual_for_any_law():
    sysm = _mixed_system()
    exc = hslds.Excitation(force=(0.01, 0.02, 0.03), moment=(0.0, 0.01, 0.0))
    pr = HarmonicProblem(sysm, exc, static_force=[0.0, 0.0, 0.02, 0.0, 0.0, 0.0])
    H = 4
    basis = HarmonicBasis(H)
    rng = np.random.default_rng(1)
    Z = rng.normal(size=(2 * H + 1, 6)) * 0.05
    w = 0.9
    R, J, dR = pr.residual_jacobian(Z, w, basis)
    h = 1e-6
    z = Z.reshape(-1)
    Jfd = np.empty_like(J)
    for i in range(z.size):
        e = np.zeros_like(z)
        e[i] = h
        Jfd[:, i] = ((pr.residual((z + e).reshape(Z.shape), w, basis)
                      - pr.residual((z - e).reshape(Z.shape), w, basis)) / (2 * h)).ravel()
    # the snubber's kink makes central differences O(h) wrong only at samples crossing it
    assert np.max(np.abs(J - Jfd)) < 1e-5 * np.max(np.abs(J))
    dfd = ((pr.residual(Z, w + h, basis) - pr.residual(Z, w - h, basis)) / (2 * h)).ravel()
    assert np.max(np.abs(dR - dfd)) < 1e-6 * max(1.0, np.max(np.abs(dR)))
    # the mean (DC) row balances the static force: the constant term is in the residual
    assert np.allclose(R[0], basis.P[0] @ pr.restoring_samples(Z, w, basis)
                       - pr.static_force)


def test_asymmetric_law_and_static_force_shift_the_mean():
    """The DC term: an asymmetric (quadratic) law responds with a non-zero mean."""
    sysm = _mixed_system()
    exc = hslds.Excitation(force=(0.0, 0.0, 0.05))
    res = hslds.harmonic_balance(sysm, exc, (0.5, 0.6), stability=False,
                                 static_force=[0, 0, 0.01, 0, 0, 0])
    assert res.success, res.message
    assert np.all(np.abs(res.coefficients[:, 0, 2]) > 1e-4)


def test_linear_system_equals_the_exact_linear_frf():
    els = standard_system(1.0)
    at = [0.3, 0.9, 1.0, 1.41, 2.5]
    res = hslds.harmonic_balance(els, eccentric_excitation(), (0.2, 3.0), at=at)
    assert res.success, res.message
    lin = hslds.linear_transmissibility(els, eccentric_excitation(), res.omega)
    assert np.nanmax(np.abs(res.db - lin.db)) < 1e-8
    for a in at:
        assert res.points_at(a).size == 1
    # a linear system's Floquet multipliers are exp(lambda T) of the eigenvalues of its
    # first-order form: the monodromy (RK4, 0.2 rad per step at the fastest mode) to
    # 1e-5 in the exponents' real parts; Hill's method (exact for a linear system) to 1e-9
    lam = els.linearised().first_order_eigenvalues
    i = res.points_at(0.9)[0]
    T = 2 * np.pi / 0.9
    assert np.allclose(np.sort(np.log(np.abs(res.multipliers[i])) / T), np.sort(lam.real),
                       atol=1e-5)
    assert np.allclose(np.sort(np.abs(res.multipliers[i])), np.sort(np.abs(np.exp(lam * T))),
                       atol=1e-4)
    assert res.stable.all() and not res.bifurcations
    hill = hslds.harmonic_balance(els, eccentric_excitation(), (0.85, 0.95), at=[0.9],
                                  stability="hill")
    j = hill.points_at(0.9)[0]
    assert np.allclose(np.sort_complex(hill.exponents[j]), np.sort_complex(lam), atol=1e-9)


def _duffing_amplitude(res):
    """Amplitude of z from the single-harmonic coefficients."""
    return np.hypot(res.coefficients[:, 1, 2], res.coefficients[:, 2, 2])


def test_single_harmonic_duffing_amplitude_equation_and_folds():
    """Vertical excitation of the raft at H_z = 0: z'' + xi z' + k z + k3 z^3 = f cos.

    With one harmonic, HB is the classical Duffing amplitude equation
    ``G = [(k + 3/4 k3 A^2 - W^2)^2 + (xi W)^2] A^2 - f^2 = 0`` and its folds satisfy
    ``dG/d(A^2) = 0`` (closed form; e.g. Nayfeh & Mook, Nonlinear Oscillations, 4.1).
    """
    l_hat, xi, f = 0.7, 0.06, 0.01
    k, k3 = hslds.hslds_coefficients(l_hat)
    raft = standard_system(l_hat, H_z=0.0, xi=xi)
    res = hslds.harmonic_balance(raft, vertical_excitation(), (0.2, 2.0), harmonics=1,
                                 stability=False)
    assert res.success, res.message
    A = _duffing_amplitude(res)
    W = res.omega
    G = ((k + 0.75 * k3 * A**2 - W**2) ** 2 + (xi * W) ** 2) * A**2 - f**2
    assert np.max(np.abs(G)) < 1e-10 * f**2
    folds = [b for b in res.bifurcations if b.kind == "fold"]
    assert len(folds) == 2
    for b in folds:
        Ab = _duffing_amplitude(res)[b.index]
        u = Ab**2
        dG = ((k + 0.75 * k3 * u - b.omega**2) ** 2 + (xi * b.omega) ** 2
              + 2 * u * 0.75 * k3 * (k + 0.75 * k3 * u - b.omega**2))
        # dG/du is O(1e-2) away from the fold: located to 1e-8 of that
        assert abs(dG) < 1e-8, (b, dG)
    # backbone: the peak sits on W^2 = k + 3/4 k3 A^2 with A = f / (xi W)
    i = int(np.argmax(A))
    assert abs(W[i] ** 2 - (k + 0.75 * k3 * A[i] ** 2)) < 2e-3
    assert abs(A[i] - f / (xi * W[i])) < 2e-3 * A[i]


def test_auto_harmonics_converge_t_to_the_tolerance():
    raft = standard_system(0.667)
    res = hslds.harmonic_balance(raft, eccentric_excitation(), (0.15, 0.4), stability=False,
                                 at=[0.2, 0.33])
    assert res.success, res.message
    assert np.nanmax(res.harmonics_error_db) <= 0.01
    assert res.harmonics.max() > res.harmonics.min()  # chosen per point
    # an independent check: the same points with many more harmonics
    for a in (0.2, 0.33):
        fine = hslds.harmonic_balance(raft, eccentric_excitation(), (a, a + 1e-3),
                                      harmonics=int(res.harmonics.max()) + 10,
                                      stability=False)
        i = res.points_at(a)
        if i.size == 1:
            assert np.nanmax(np.abs(res.db[i[0]] - fine.db[0])) <= 0.01


@pytest.mark.slow
def test_time_integration_agrees_at_periodic_points():
    """T from time integration from rest equals HB on the branch it reaches (<= 0.01 dB)."""
    raft = standard_system(0.9)
    exc = eccentric_excitation()
    at = [0.6, 1.5, 2.5]
    hb = hslds.harmonic_balance(raft, exc, (0.5, 3.0), at=at)
    ti = hslds.transmissibility(raft, exc, np.array(at), tol_db=1e-4)
    for n, a in enumerate(at):
        i = hb.points_at(a)
        assert i.size == 1 and hb.stable[i[0]]
        assert ti.periodic[n]
        assert np.nanmax(np.abs(hb.db[i[0]] - ti.db[n])) <= 0.01, (a, hb.db[i[0]], ti.db[n])


def _reference_shooting(system, excitation, omega, y0, rtol=1e-11, atol=1e-13, iters=25):
    """Independent reference of hslds.shooting: Newton on the period map with the
    variational equations integrated alongside by scipy's DOP853 (Python right-hand
    side on the System's restoring force and tangent stiffness). Returns (state,
    monodromy, residual)."""
    from scipy.integrate import solve_ivp

    Minv = np.linalg.inv(system.mass_matrix)
    C = np.asarray(system.damping_matrix, dtype=float)
    A = excitation.amplitude_at(omega).reshape(6)
    T = 2 * np.pi / omega

    def rhs(t, s):
        q, qd = s[:6], s[6:12]
        F = (A * np.exp(1j * omega * t)).real
        Ja = np.zeros((12, 12))
        Ja[:6, 6:] = np.eye(6)
        Ja[6:, :6] = -Minv @ system.tangent_stiffness(q)
        Ja[6:, 6:] = -Minv @ C
        return np.concatenate([qd, Minv @ (F - system.restoring_force(q, qd)),
                               (Ja @ s[12:].reshape(12, 12)).ravel()])

    y = np.asarray(y0, dtype=float).copy()
    for _ in range(iters):
        end = solve_ivp(rhs, (0.0, T), np.concatenate([y, np.eye(12).ravel()]),
                        method="DOP853", rtol=rtol, atol=atol).y[:, -1]
        g, mono = end[:12] - y, end[12:].reshape(12, 12)
        res = np.linalg.norm(g) / np.linalg.norm(y)
        if res <= 1e-10:
            return y, mono, res
        y = y + np.linalg.solve(mono - np.eye(12), -g)
    raise AssertionError("reference shooting did not converge")


@pytest.mark.parametrize("method", ["monodromy", "hill"])
def test_floquet_multipliers_match_shooting(method):
    raft = standard_system(0.667)
    exc = vertical_excitation()
    hb = hslds.harmonic_balance(raft, exc, (0.3, 0.5), at=[0.4], stability=method)
    idx = hb.points_at(0.4)
    assert idx.size == 3  # upper (stable), middle (unstable), lower (stable)
    assert list(hb.stable[idx]) == [True, False, True]
    for i in idx[:2]:
        sh = hslds.shooting(raft, exc, 0.4, hb.initial_state(i))
        assert sh.status == "converged"
        mu_hill = np.sort(np.abs(hb.multipliers[i]))
        mu_shoot = np.sort(np.abs(sh.multipliers))
        # Hill truncated at twice the orbit's harmonics, or the monodromy of the HB orbit
        # (the two agree to 1e-6 here): agreement to the accuracy of the HB orbit
        # (T-converged to 0.01 dB, 4-5 harmonics), measured 1e-4 on the stable upper
        # branch, 5e-3 relative on the unstable middle one (|mu| up to 2.2)
        tol = 5e-4 if hb.stable[i] else 1e-2 * np.max(mu_shoot)
        assert np.max(np.abs(mu_hill - mu_shoot)) < tol
        assert sh.stable == hb.stable[i]


def test_neimark_sacker_is_located_where_shooting_multipliers_cross_the_unit_circle():
    """A hard point: the eccentric QZS raft's upper branch loses its NS instability near
    Omega = 0.6224. Located with the H harmonics that converge T (4 here) it sat at
    0.62297; re-located with more harmonics it settles where shooting (an orbit refined
    to round-off, DOP853 rtol 1e-11) has |mu|max = 1.0006 at 0.6222 and 0.9992 at 0.6227.
    """
    raft = standard_system(0.667)
    exc = eccentric_excitation()
    hb = hslds.harmonic_balance(raft, exc, (0.55, 0.7), at=[0.6222, 0.6227])
    ns = [b for b in hb.bifurcations if b.kind == "neimark-sacker"]
    assert len(ns) == 1 and 0.6222 < ns[0].omega < 0.6227, hb.describe_bifurcations()
    for a, unstable in ((0.6222, True), (0.6227, False)):
        # the upper branch: the largest T_x of the coexisting orbits' ... the one whose
        # stability changes at the NS (harmonics above the fold branch's)
        i = [j for j in hb.points_at(a) if hb.harmonics[j] == hb.harmonics[hb.points_at(a)].max()]
        sh = hslds.shooting(raft, exc, a, hb.initial_state(i[0]))
        assert sh.status == "converged"
        assert (np.max(np.abs(sh.multipliers)) > 1.0) == unstable
        assert hb.stable[i[0]] == (not unstable)


def test_compiled_shooting_equals_the_solve_ivp_reference_on_an_unstable_orbit():
    """The compiled shooting (flow and its internal-differentiation Jacobian) against the
    scipy DOP853 variational reference, from the same HB start, on the unstable middle
    orbit of the vertical QZS raft at Omega = 0.4 (|mu| up to 2.2: a saddle, which time
    integration cannot reach)."""
    raft = standard_system(0.667)
    exc = vertical_excitation()
    hb = hslds.harmonic_balance(raft, exc, (0.3, 0.5), at=[0.4])
    i = [j for j in hb.points_at(0.4) if not hb.stable[j]][0]
    y0 = hb.initial_state(i)
    sh = hslds.shooting(raft, exc, 0.4, y0)
    assert sh.success and sh.status == "converged", sh.message
    assert sh.residual < 1e-11  # refined to round-off of the rtol 1e-12 flow
    y_ref, mono_ref, _ = _reference_shooting(raft, exc, 0.4, y0)
    # two integrators at rtol 1e-11/1e-12: the orbits agree to ~1e-9, the monodromy
    # (central differences, eps 1e-5, vs variational equations) to ~1e-8
    assert np.linalg.norm(sh.state - y_ref) < 1e-8 * np.linalg.norm(y_ref)
    assert np.max(np.abs(sh.monodromy - mono_ref)) < 1e-6 * np.max(np.abs(mono_ref))
    mu_ref = np.linalg.eigvals(mono_ref)
    assert np.allclose(np.sort(np.abs(sh.multipliers)), np.sort(np.abs(mu_ref)), rtol=1e-7)
    assert not sh.stable


@pytest.mark.parametrize("excitation, lo, hi, a, b, ns", [
    # eccentric l_hat 0.667: the Neimark-Sacker points 0.50035 (stable -> unstable) and
    # 0.62242 (unstable -> stable), each bracketed by two frequencies
    ("eccentric", 0.45, 0.56, 0.5003, 0.5004, True),
    ("eccentric", 0.58, 0.66, 0.6222, 0.6227, True),
    # vertical l_hat 0.667: beside the folds 0.31210 (the middle orbit, max |mu| 1.29)
    # and 0.44703 (the z-only upper orbit, unstable there with a multiplier 1.04:
    # Phi' - I nearly singular)
    ("vertical", 0.30, 0.46, 0.3122, 0.4470, False),
])
def test_compiled_shooting_on_hard_points_against_solve_ivp_and_hill(excitation, lo, hi, a, b,
                                                                     ns):
    """Orbits next to the bifurcations, the compiled shooting from the HB start: the state
    and multipliers equal the solve_ivp DOP853 variational reference (measured: states
    2e-10, |mu| 4e-8) and those of Hill's method on the HB orbit to the HB truncation
    (measured 3e-4); the stability is HB's (monodromy, its verdict converged in the
    harmonics); across each Neimark-Sacker bracket shooting's max |mu| crosses 1 where HB
    located it. (Hill's verdict at 0.6227 is the 4-harmonic orbit's, whose NS sits at
    0.62297: not compared.)"""
    from hslds.solvers.harmonic.continuation import ContinuationSettings

    raft = standard_system(0.667)
    exc = eccentric_excitation() if excitation == "eccentric" else vertical_excitation()
    hb = hslds.harmonic_balance(raft, exc, (lo, hi), at=[a, b])
    hill = hslds.harmonic_balance(raft, exc, (lo, hi), at=[a, b],
                                  settings=ContinuationSettings(stability_method="hill"))
    if ns:
        found = [x for x in hb.bifurcations if x.kind == "neimark-sacker"]
        assert len(found) == 1 and a < found[0].omega < b, hb.describe_bifurcations()
    verdicts = []
    for w in (a, b):
        # the orbit whose largest multiplier is nearest the unit circle: the hard one
        i = min(hb.points_at(w),
                key=lambda j: abs(np.max(np.abs(hb.multipliers[j])) - 1.0))
        k = min(hill.points_at(w), key=lambda j: np.nanmax(np.abs(hill.db[j] - hb.db[i])))
        y0 = hb.initial_state(i)
        sh = hslds.shooting(raft, exc, w, y0)
        assert sh.status == "converged" and sh.residual <= 1e-10, sh.message
        y_ref, mono_ref, _ = _reference_shooting(raft, exc, w, y0)
        assert np.linalg.norm(sh.state - y_ref) < 1e-8 * np.linalg.norm(y_ref)
        mu = np.sort(np.abs(sh.multipliers))
        assert np.max(np.abs(mu - np.sort(np.abs(np.linalg.eigvals(mono_ref))))) < 1e-6
        assert np.max(np.abs(mu - np.sort(np.abs(hill.multipliers[k])))) < 2e-3
        assert sh.stable == hb.stable[i]
        verdicts.append(sh.stable)
    if ns:
        assert verdicts[0] != verdicts[1]
    else:
        assert verdicts == [False, False]  # the middle and the z-only upper orbit


def test_shooting_from_rest_finds_the_attractor_and_its_multipliers():
    """From rest (far from the orbit: the damped Newton) to the stable orbit that HB
    gives at Omega = 1.5 on the eccentric l_hat = 0.9 raft; multipliers equal the HB
    orbit's monodromy (RK4, 0.2 rad per step) to 1e-4."""
    raft = standard_system(0.9)
    exc = eccentric_excitation()
    sh = hslds.shooting(raft, exc, 1.5, np.zeros(12))
    assert sh.status == "converged" and sh.residual < 1e-11, sh.message
    hb = hslds.harmonic_balance(raft, exc, (1.45, 1.55), at=[1.5])
    i = hb.points_at(1.5)
    assert i.size == 1 and hb.stable[i[0]] and sh.stable
    # HB truncation: T converged to 0.01 dB, the state to ~1e-3 of its amplitude
    y_hb = hb.initial_state(i[0])
    assert np.linalg.norm(sh.state - y_hb) < 2e-3 * np.linalg.norm(sh.state)
    assert np.max(np.abs(np.sort(np.abs(sh.multipliers))
                        - np.sort(np.abs(hb.multipliers[i[0]])))) < 1e-4


@pytest.mark.parametrize("kw, match", [
    (dict(omega=0.0), "omega"),
    (dict(y0=np.zeros(5)), "y0"),
    (dict(periods=0), "periods"),
    (dict(rtol=1e-3), "rtol"),
    (dict(method="RK45"), "method"),
    (dict(max_iter=0), "max_iter"),
    (dict(static_force=np.ones(6)), "static_force"),
])
def test_shooting_bad_input_names_the_parameter(kw, match):
    args = dict(omega=1.0, y0=None)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        hslds.shooting(standard_system(0.8), vertical_excitation(), args.pop("omega"),
                       args.pop("y0"), **args)


def test_parameter_continuation_in_amplitude_and_in_l_hat():
    raft = standard_system(0.8)
    amp = hslds.harmonic_balance(raft, vertical_excitation(), 1.0, parameter="amplitude",
                                 parameter_range=(0.2, 3.0), stability=False, at=[1.0])
    assert amp.success, amp.message and amp.parameter_name == "amplitude"
    direct = hslds.harmonic_balance(raft, vertical_excitation(), (1.0, 1.01),
                                    stability=False)
    i = amp.points_at(1.0)
    assert i.size >= 1
    assert np.nanmin(np.abs(amp.db[i, 2] - direct.db[0, 2])) < 0.01
    lh = hslds.harmonic_balance(raft, vertical_excitation(), 1.0,
                                parameter=("l_hat", lambda v: standard_system(v)),
                                parameter_range=(0.95, 0.75), stability=False, at=[0.8])
    assert lh.success, lh.message
    j = lh.points_at(0.8)
    assert j.size >= 1 and np.nanmin(np.abs(lh.db[j, 2] - direct.db[0, 2])) < 0.01


def test_plot_overlays_on_the_linear_frf_with_the_shared_keywords():
    from hslds.plotting import new_axes

    raft = standard_system(0.667)
    hb = hslds.harmonic_balance(raft, vertical_excitation(), (0.3, 0.6))
    lin = hslds.linear_transmissibility(raft, vertical_excitation(), np.linspace(0.3, 0.6, 9))
    _, ax = new_axes()
    kw = dict(directions=["z"], xscale="log", frequency_scale=2.0, unit="Hz")
    assert lin.plot(ax=ax, **kw) is ax
    assert hb.plot(ax=ax, label="HB", **kw) is ax
    styles = {ln.get_linestyle() for ln in ax.get_lines() if len(ln.get_xdata()) > 1}
    assert {"-", "--"} <= styles  # stable solid, unstable dashed
    assert "Hz" in ax.get_xlabel() and ax.get_xscale() == "log"
    assert any(ln.get_label() == "fold" for ln in ax.get_lines())


@pytest.mark.parametrize("kw, match", [
    (dict(omega_range=(1.0, 1.0)), "omega_range"),
    (dict(omega_range=(-1.0, 1.0)), "omega_range"),
    (dict(omega_range=(0.5, 1.0), harmonics=0), "harmonics"),
    (dict(omega_range=(0.5, 1.0), harmonics="many"), "harmonics"),
    (dict(omega_range=(0.5, 1.0), at=[2.0]), "at"),
    (dict(omega_range=(0.5, 1.0), tol_db=0.0), "tol_db"),
    (dict(omega_range=(0.5, 1.0), stability="floquet"), "stability"),
    (dict(omega_range=1.0, parameter="stiffness", parameter_range=(0, 1)), "parameter"),
    (dict(omega_range=1.0, parameter="amplitude"), "parameter_range"),
])
def test_bad_input_is_a_value_error_naming_the_parameter(kw, match):
    with pytest.raises(ValueError, match=match):
        hslds.harmonic_balance(standard_system(0.8), vertical_excitation(), **kw)


def test_interrupt_keeps_the_partial_branch():
    from hslds.results import Interrupted

    calls = []

    def stop(point):
        calls.append(point)
        if len(calls) == 5:
            raise KeyboardInterrupt

    with pytest.raises(Interrupted) as info:
        hslds.harmonic_balance(standard_system(0.8), vertical_excitation(), (0.5, 2.0),
                               progress=stop)
    part = info.value.partial
    assert part.status == "interrupted" and part.omega.size >= 5
    assert math.isfinite(part.db[0, 2])
