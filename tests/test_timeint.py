"""Compiled steady-state time integration (hslds.solvers.timeint).

Independent references: the model's plain-NumPy restoring force, the exact linear steady
state (``-Omega^2 M + i Omega C + K``), scipy's DOP853 at rtol 1e-10 on the same protocol,
and the modal decay rates of proportional damping.
"""

import math

import numpy as np
import pytest
import scipy.linalg

import hslds
from hslds.model import Isolator, PolynomialLaw, RigidBody, SnubberLaw, System, ThreeSpringLaw
from hslds.paper import eccentric_excitation, standard_system, vertical_excitation
from hslds.solvers.timeint import (
    RK4,
    STATUS_NAMES,
    DormandPrince,
    DormandPrince853,
    ScipyReference,
    SteadyStateInterrupted,
    SteadyStateSettings,
    Tsit5,
    slowest_decay_rate,
    steady_state,
)
from hslds.solvers.timeint.lowering import evaluate, lower_rhs


def _T(run):
    """T [dB] of the final window of each point (NaN where no reference)."""
    i = np.arange(run.omega.size)
    rms = run.window_rms[i, np.maximum(run.n_windows - 1, 0)]
    ref = run.excitation_rms
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(ref > 0, 20 * np.log10(rms / np.where(ref > 0, ref, 1)), np.nan)


def _exact_linear_db(system, excitation, omega):
    """Exact steady state of the linear system, written out here independently."""
    K = system.tangent_stiffness(np.zeros(6), method="reference")
    C = np.asarray(system.damping_matrix)
    M = np.asarray(system.mass_matrix)
    out = []
    for w in omega:
        A = excitation.amplitude_at(w)
        Q = np.linalg.solve(-w * w * M + 1j * w * C + K, A)
        # transmitted force of a linear system: the real isolator forces of Re and Im parts
        Zr = system.transmitted_force(Q.real, (1j * w * Q).real, method="reference")
        Zi = system.transmitted_force(Q.imag, (1j * w * Q).imag, method="reference")
        out.append(20 * np.log10(np.abs(Zr + 1j * Zi) / np.abs(A[:3])))
    return np.array(out)


def _general_system():
    """Rotated isolators, three law kinds, products of inertia: no paper symmetry."""
    body = RigidBody.from_moments(3.0, 2.0, 1.5, 2.5, Ixy=0.2, Ixz=-0.1, Iyz=0.05)
    c, s = math.cos(0.4), math.sin(0.4)
    R = np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])
    laws = (PolynomialLaw((2.0,)), SnubberLaw(1.5, 0.8, gap=0.05, k_snubber=20.0),
            ThreeSpringLaw(k_v=3.0, l_hat=0.75, alpha=0.8, h=0.2))
    pos = [(0.6, 0.4, -0.1), (-0.6, 0.4, -0.1), (-0.6, -0.4, -0.12), (0.6, -0.4, -0.08)]
    isos = [Isolator(p, laws=laws, damping=(0.05, 0.04, 0.06), orientation=R if k % 2 else None)
            for k, p in enumerate(pos)]
    return System(body, isos)


# ----------------------------------------------------------------- right-hand side
@pytest.mark.parametrize("make", [
    lambda: standard_system(2 / 3), lambda: standard_system(1.0),
    lambda: standard_system(0.8, H_z=0.5, D_r=0.25), _general_system])
@pytest.mark.parametrize("split", [True, False])
def test_lowered_rhs_equals_the_model_reference_path(make, split):
    # the compiled RHS (linear part extracted from the kernel + kernel on the nonlinear
    # axes) must equal the plain-NumPy restoring force of Eq. (1) to rounding
    system = make()
    lo = lower_rhs(system, split=split)
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = rng.normal(scale=0.08, size=6)
        v = rng.normal(scale=0.08, size=6)
        ref = system.restoring_force(q, v, method="reference")
        assert np.allclose(evaluate(lo, q, v), ref, rtol=1e-12, atol=1e-14)
    if split and system.n_isolators == 8:
        # 8 nonlinear vertical axes packed 3 per slot; none for the linear ELS
        assert lo.n_kernel_axes == (0 if system.is_linear else 9)


def test_polynomial_block_gives_the_kernels_sums_bit_for_bit():
    # the integrator evaluates undamped polynomial axes of degree <= 3 in a vectorised
    # block and every other entry through the general kernel: the block's sums must be
    # generalized_sums' own, bit for bit, when it holds every entry, and block + rest
    # must equal them to rounding when laws of other kinds, higher degrees and dampers
    # are mixed in
    from hslds.model import kernels

    rng = np.random.default_rng(7)
    for mixed in (False, True):
        for _ in range(10):
            S = int(rng.integers(1, 5))
            B = rng.normal(size=(S, 3, 6))
            W = rng.normal(size=(S, 3, 6))
            kind = np.zeros((S, 3), dtype=np.int64)
            params = np.zeros((S, 3, 8))
            damp = np.zeros((S, 3))
            for i in range(S):
                for a in range(3):
                    deg = int(rng.integers(0, 4))  # 0: the zero law (padding)
                    params[i, a, 0] = deg
                    params[i, a, 1:1 + deg] = rng.normal(size=deg)
                    if deg:
                        params[i, a, deg] = rng.uniform(0.5, 2.0)
            if mixed:
                params[0, 0, :6] = (5, 1.0, 0.0, 0.3, 0.0, 0.2)    # degree 5
                damp[0, 1] = 0.3                                   # a damped axis
                snub = SnubberLaw(1.5, 0.8, gap=0.05, k_snubber=20.0)
                kind[-1, 2], params[-1, 2] = snub.kind, snub.lower()
            q = rng.normal(scale=0.3, size=6)
            v = rng.normal(scale=0.3, size=6)
            ref = np.array(kernels.generalized_sums(q, v, B, W, kind, params, damp))
            Bt, Wt, P, Br, Wr, kr, pr, dr = kernels.polynomial_block(B, W, kind, params, damp)
            assert Bt.shape[1] % kernels.BLOCK_LANES == 0
            block = np.array(kernels.polynomial_block_sums(q, Bt, Wt, P, np.empty(Bt.shape[1])))
            assert np.all(block[6:] == 0.0)
            rest = np.array(kernels.generalized_sums(q, v, Br, Wr, kr, pr, dr))
            if mixed:
                assert Br.shape[0] >= 1
                assert np.allclose(block[:6] + rest, ref, rtol=1e-13, atol=1e-13)
            else:
                assert Br.shape[0] == 0
                assert np.array_equal(block[:6], ref)


# ----------------------------------------------------------------- decay rate
def test_decay_rate_of_proportional_damping_is_modal():
    # ELS: C = xi K exactly (PHYSICS.md §1), so each mode decays at xi omega_j^2 / 2
    system = standard_system(1.0)
    m = hslds.modes(system)
    expected = np.min(0.06 * m.frequencies**2 / 2)
    d = slowest_decay_rate(system)
    assert d.rate == pytest.approx(expected, rel=1e-9)
    assert d.eigenvalues.shape == (12,)


def test_decay_rate_with_zero_tangent_stiffness_uses_modal_damping():
    # exact QZS l = 2/3: z and the rocking about the isolator plane have zero stiffness at
    # rest (lambda = 0); their rate is the modal damping rate phi^T C phi / 2
    system = standard_system(2 / 3)
    K = system.tangent_stiffness()
    kk, phi = scipy.linalg.eigh(K, system.mass_matrix)
    soft = kk < 1e-9 * kk.max()
    modal = np.einsum("ij,ik,kj->j", phi, system.damping_matrix, phi)[soft] / 2
    d = slowest_decay_rate(system)
    assert soft.sum() == 3
    assert d.rate <= modal.min() + 1e-12
    assert d.rate > 0.02
    assert "zero tangent stiffness" in d.note


def test_transient_and_windows_follow_the_decay_rate():
    system = standard_system(0.9)
    w = np.array([0.05, 0.3, 1.0, 2.9])
    run = steady_state(system, eccentric_excitation(), w)
    rate = run.decay.rate
    delta = 10 ** (0.01 / 20) - 1
    t_tr = math.log(1 / delta) / rate
    P = 2 * np.pi / w
    # whole periods; the earliest reportable window (the second) starts after the
    # settling time ln(1/delta)/rate, and no later than one period after it
    settle = run.transient_time + run.window_time
    assert np.all(settle >= t_tr - 1e-9)
    for i in range(w.size):
        if run.transient_time[i] > 0:
            assert settle[i] < t_tr + P[i] + 1e-9
    # windows: the fewest whole periods covering half an e-fold, 1/(2 rate)
    assert np.all(run.window_time >= np.minimum(0.5 / rate, P) - 1e-9)
    assert np.all(run.window_time < np.maximum(0.5 / rate, P) + P + 1e-9)
    assert np.allclose(run.transient_time / P, np.round(run.transient_time / P))
    assert np.all(run.n_windows >= 2)


# ----------------------------------------------------------------- accuracy
def test_rk4_converges_at_fourth_order_to_the_exact_linear_steady_state():
    system = standard_system(1.0)
    exc = eccentric_excitation()
    w = np.array([0.6, 1.0, 1.8])
    exact = _exact_linear_db(system, exc, w)
    settings = SteadyStateSettings(transient_time=700.0, min_windows=2, max_windows=2)
    err = []
    for n in (16, 32):
        run = steady_state(system, exc, w, solver=RK4(steps_per_period=n), settings=settings)
        err.append(np.max(np.abs(_T(run) - exact)))
    assert err[1] < 2e-3
    assert err[0] / err[1] > 10  # 16 for 4th order


def test_compiled_solvers_agree_with_scipy_dop853_reference():
    # Must show: the compiled solvers at their defaults are within tol_db = 0.01 dB of the
    # steady state at periodic points: against DOP853 at rtol 1e-10 run 10x tighter in
    # tol_db (a converged reference). QZS (l = 0.667) eccentric at the 1/5 and 1/3
    # superharmonics (where windows beat and converge slowly), below and above
    # resonance; l = 0.9 near its peaks.
    exc = eccentric_excitation()
    cases = [(0.667, np.array([0.2, 0.334, 0.8, 1.5, 3.0])), (0.9, np.array([0.9, 1.6]))]
    for l_hat, w in cases:
        system = standard_system(l_hat)
        ref = steady_state(system, exc, w, solver=ScipyReference("DOP853", 1e-10, 1e-12),
                           settings=SteadyStateSettings(tol_db=1e-3))
        assert np.all(ref.status == 0)
        for solver in (DormandPrince853(), DormandPrince(), RK4(steps_per_period=64)):
            run = steady_state(system, exc, w, solver=solver)
            assert np.all(run.status == 0), (solver, run.status_names)
            assert np.max(np.abs(_T(run) - _T(ref))) <= 0.01, (l_hat, solver)


def test_sampled_steps_are_short_enough_for_the_dense_output():
    # the paper's raft, l_hat 0.9, vertical force (Eq. 14), Omega 0.66-0.70: DOP853's steps
    # are limited by accuracy only, and in the transient reach half a period; in the
    # sampled windows steps that long let its dense output err inside them by 0.01 dB
    # (windows alternating with the phase of the steps: 0.016 dB off, "not converged" at
    # 0.699). Capped at a quarter period there, the default is within 0.003 dB of DOP853
    # at rtol 1e-10 (a converged reference)
    system, exc = standard_system(0.9), vertical_excitation()
    w = np.linspace(0.05, 3.0, 151)[31:34]
    ref = steady_state(system, exc, w, solver=ScipyReference("DOP853", 1e-10, 1e-12),
                       settings=SteadyStateSettings(tol_db=1e-3))
    run = steady_state(system, exc, w)
    assert run.solver.name == "DormandPrince853"
    assert np.all(run.status == 0) and np.all(ref.status == 0)
    assert np.nanmax(np.abs(_T(run) - _T(ref))) <= 0.003


def test_dense_output_samples_are_the_model_forces():
    # the first sample of the final window is the force of the model at the stroboscopic
    # state there (dense output at theta = 0 or 1 is the step state)
    system = standard_system(0.667, H_z=0.5)
    w = np.array([0.45, 1.3])
    run = steady_state(system, eccentric_excitation(), w)
    for i in range(w.size):
        P = run.window_periods[i]
        y = run.strobe[i, (run.n_windows[i] - 1) * P]
        Ft = system.transmitted_force(y[:6], y[6:], method="reference")
        assert np.allclose(run.final_samples(i)[0], Ft, rtol=1e-6, atol=1e-12)
        # per-isolator RMS forces add up, in mean square, no higher than their sum's bound
        iso = run.isolator_rms[i]
        assert np.all(np.sum(iso, axis=0) >= run.window_rms[i, run.n_windows[i] - 1] - 1e-12)


def test_sweep_carries_the_final_state_to_the_next_point():
    system = standard_system(0.667)
    exc = vertical_excitation()
    w = np.array([0.3, 0.35, 0.4])
    run = steady_state(system, exc, w, protocol="sweep-up")
    # continuing from point 0's final state reproduces point 1 exactly
    cont = steady_state(system, exc, w[1:2], protocol="sweep-up", initial=run.y_end[0])
    assert np.allclose(cont.window_rms[0], run.window_rms[1], rtol=1e-12, equal_nan=True)
    # a sweep down visits the points in decreasing order
    down = steady_state(system, exc, w, protocol="sweep-down")
    cont = steady_state(system, exc, w[1:2], protocol="sweep-down", initial=down.y_end[2])
    assert np.allclose(cont.window_rms[0], down.window_rms[1], rtol=1e-12, equal_nan=True)


# ----------------------------------------------------------------- failure modes
def _softening_system(k1=1.0, k3=-40.0):
    body = RigidBody(1.0, np.eye(3))
    vert = PolynomialLaw((k1 / 8, 0.0, k3 / 8))
    lat = PolynomialLaw((1 / 8,))
    pos = standard_system().positions
    return System(body, [Isolator(p, laws=(lat, lat, vert), damping=(0.06 / 8,) * 3)
                         for p in pos])


@pytest.mark.parametrize("system", [_softening_system(), _softening_system(k1=-0.2, k3=0.0)],
                         ids=["softening-cubic", "negative-stiffness"])
def test_divergence_stops_with_a_status(system):
    # a softening spring under a large force escapes; negative stiffness grows
    # exponentially: both must stop, flagged, quickly (never hang, never NaN unannounced)
    import time

    t0 = time.perf_counter()
    run = steady_state(system, hslds.Excitation(force=(0, 0, 0.3)), [0.5, 2.0])
    assert time.perf_counter() - t0 < 60
    names = run.status_names
    assert all(n in ("diverged", "step size too small") for n in names), names
    res = hslds.transmissibility(system, hslds.Excitation(force=(0, 0, 0.3)), [0.5])
    assert np.all(np.isnan(res.db))
    assert res.failed.all()
    assert "T is NaN there" in res.message and res.statuses[0] in res.message


def test_step_limit_is_a_status():
    run = steady_state(standard_system(0.9), eccentric_excitation(), [1.0],
                       solver=DormandPrince(max_steps=50))
    assert run.status_names == ["step limit"]
    assert run.steps[0] + run.rejected[0] <= 50


def test_status_names_cover_codes():
    assert STATUS_NAMES[0] == "converged" and "not run" in STATUS_NAMES


# ----------------------------------------------------------------- validation
@pytest.mark.parametrize("make, name", [
    (lambda: DormandPrince(rtol=0.0), "rtol"),
    (lambda: DormandPrince(atol=-1.0), "atol"),
    (lambda: RK4(steps_per_period=2), "steps_per_period"),
    (lambda: RK4(steps_per_period=20.5), "steps_per_period"),
    (lambda: ScipyReference(method="LSODA"), "method"),
    (lambda: ScipyReference(physics="fast"), "physics"),
    (lambda: SteadyStateSettings(max_windows=1), "max_windows"),
    (lambda: SteadyStateSettings(tol_db=-1.0), "tol_db"),
    (lambda: SteadyStateSettings(samples_per_period=2), "samples_per_period"),
])
def test_bad_solver_and_settings_parameters(make, name):
    with pytest.raises(ValueError, match=f"'{name}'"):
        make()


@pytest.mark.parametrize("omega, name", [([0.0, 1.0], "omega"), ([], "omega"),
                                         ([1.0, np.nan], "omega"), ([[1.0]], "omega")])
def test_bad_frequencies(omega, name):
    with pytest.raises(ValueError, match=f"'{name}'"):
        steady_state(standard_system(), eccentric_excitation(), omega)


def test_bad_types_and_protocols():
    s, e = standard_system(), eccentric_excitation()
    with pytest.raises(ValueError, match="'solver'"):
        steady_state(s, e, [1.0], solver="RK45")
    with pytest.raises(ValueError, match="'protocol'"):
        steady_state(s, e, [1.0], protocol="from-rest")
    with pytest.raises(ValueError, match="'excitation'"):
        steady_state(s, np.ones(6), [1.0])
    with pytest.raises(ValueError, match="'initial'"):
        steady_state(s, e, [1.0], initial=np.zeros((1, 12)))
    with pytest.raises(ValueError, match="'initial'"):
        steady_state(s, e, [1.0, 2.0], protocol="linear", initial=np.zeros((3, 12)))


# ----------------------------------------------------------------- progress, interrupt
def test_progress_is_reported_per_chunk_and_interrupt_keeps_finished_points():
    system, exc = standard_system(0.9), eccentric_excitation()
    w = np.linspace(0.5, 2.0, 8)
    seen = []
    steady_state(system, exc, w, chunk_size=3, progress=lambda d, n: seen.append((d, n)))
    assert seen == [(3, 8), (6, 8), (8, 8)]

    def stop(done, total):
        raise KeyboardInterrupt

    with pytest.raises(SteadyStateInterrupted) as info:
        steady_state(system, exc, w, chunk_size=3, progress=stop)
    part = info.value.partial
    assert isinstance(info.value, KeyboardInterrupt)
    assert part.status_names[:3] == ["converged"] * 3
    assert part.status_names[3:] == ["not run"] * 5
    assert np.all(np.isfinite(part.window_rms[:3, 0]))


def test_small_angle_cos_sin_of_the_stage_times_matches_libm():
    # the inner DP5/RK4 stage times rotate (cos, sin)(Omega t) by Omega c h <= pi/2
    from hslds.solvers.timeint._core import _cos_sin_small

    for x in np.linspace(0.0, np.pi / 2, 257):
        c, s = _cos_sin_small(x)
        assert abs(c - math.cos(x)) <= 1e-15 and abs(s - math.sin(x)) <= 1e-15
    c, s = _cos_sin_small(2.5)  # outside the series' range: libm
    assert (c, s) == (math.cos(2.5), math.sin(2.5))


@pytest.mark.parametrize("solver", [DormandPrince(), DormandPrince(relax_transient=True),
                                    RK4(steps_per_period=32)], ids=["uniform", "relaxed", "RK4"])
def test_residual_transient_is_extrapolated_with_the_decay_rate(solver):
    # the convergence test extrapolates the change between the last two windows to the
    # whole remaining transient, a geometric series at the slowest decay rate r:
    # residual = |20 log10(a_w / a_{w-1})| / (1 - exp(-r L)); for every solver (a uniform
    # tolerance once switched the extrapolation off, and points stopped early)
    system, exc = standard_system(1.0), vertical_excitation()
    w = np.array([0.9, 1.0, 1.2])
    run = steady_state(system, exc, w, solver=solver)
    r = run.decay.rate
    for i in range(w.size):
        nw = run.n_windows[i]
        a1, a0 = run.window_rms[i, nw - 1, 2], run.window_rms[i, nw - 2, 2]
        expected = abs(20 * np.log10(a1 / a0)) / (1 - np.exp(-r * run.window_time[i]))
        assert run.residual_db[i] == pytest.approx(expected, rel=1e-9)


def test_general_mass_matrix_and_rotated_isolators_against_the_reference_path():
    # products of inertia (M not diagonal), rotated isolators, three law kinds: the
    # compiled engine integrates the mass-normalised state p = U q (M = U^T U); SciPy's
    # DOP853 integrates q with M^-1 and the plain-NumPy model (independent)
    system = _general_system()
    exc = hslds.Excitation(force=(0.02, 0.01, 0.05), moment=(0.01, 0.0, 0.005))
    w = np.array([0.7, 1.3])
    ref = steady_state(system, exc, w, solver=ScipyReference("DOP853", 1e-10, 1e-12,
                                                             physics="reference"),
                       settings=SteadyStateSettings(tol_db=1e-3))
    assert np.all(ref.status == 0)
    assert not np.allclose(system.mass_matrix, np.diag(np.diag(system.mass_matrix)))
    for solver in (Tsit5(), DormandPrince(), DormandPrince853(), RK4(steps_per_period=64)):
        run = steady_state(system, exc, w, solver=solver)
        assert np.all(run.status == 0), (solver, run.status_names)
        assert np.nanmax(np.abs(_T(run) - _T(ref))) <= 0.01, solver
        # states and per-isolator forces come back in q
        assert np.allclose(run.isolator_rms, ref.isolator_rms, rtol=2e-3)
        assert np.allclose(run.peak_deflection, ref.peak_deflection, rtol=2e-3)


def _order_conditions(A, b, c, order):
    """Residuals of the Butcher order conditions up to ``order`` (<= 5), one per tree."""
    e = np.ones_like(c)
    Ac, Ac2, Ac3 = A @ c, A @ c**2, A @ c**3
    AAc = A @ Ac
    conds = [(b @ e, 1)]
    if order >= 2:
        conds += [(b @ c, 1 / 2)]
    if order >= 3:
        conds += [(b @ c**2, 1 / 3), (b @ Ac, 1 / 6)]
    if order >= 4:
        conds += [(b @ c**3, 1 / 4), (b @ (c * Ac), 1 / 8), (b @ Ac2, 1 / 12), (b @ AAc, 1 / 24)]
    if order >= 5:
        conds += [(b @ c**4, 1 / 5), (b @ (c**2 * Ac), 1 / 10), (b @ (c * Ac2), 1 / 15),
                  (b @ (c * AAc), 1 / 30), (b @ (Ac * Ac), 1 / 20), (b @ Ac3, 1 / 20),
                  (b @ (A @ (c * Ac)), 1 / 40), (b @ (A @ Ac2), 1 / 60),
                  (b @ (A @ AAc), 1 / 120)]
    return np.array([v - x for v, x in conds])


@pytest.mark.parametrize("which", ["DP", "TS"])
def test_tableaus_satisfy_their_order_conditions(which):
    # the coefficients as transcribed: 5th-order solution (the FSAL row), 4th-order
    # embedded solution (b - E), and a dense output of order 4 at every theta
    from hslds.solvers.timeint import _core

    C = getattr(_core, f"_{which}_C")
    A = np.zeros((7, 7))
    A[:, :6] = getattr(_core, f"_{which}_A")
    E = getattr(_core, f"_{which}_E")
    P = getattr(_core, f"_{which}_P")
    b = A[6]
    assert np.allclose(A.sum(axis=1), C, atol=1e-14)  # row sums (consistency)
    assert np.max(np.abs(_order_conditions(A, b, C, 5))) < 1e-13
    b_hat = b - E if which == "TS" else b + E
    assert np.max(np.abs(_order_conditions(A, b_hat, C, 4))) < 1e-13
    assert np.max(np.abs(_order_conditions(A, b_hat, C, 5))) > 1e-5  # order 4, not 5
    for theta in (0.2, 0.5, 0.9, 1.0):
        bt = P @ theta ** np.arange(1, 5)  # b_i(theta)
        # order conditions of the continuous extension: sum b_i(theta) phi_i = theta^k/...
        res = _order_conditions(A, bt / theta, C, 4)
        scale = np.array([1, theta, theta**2, theta**2, theta**3, theta**3, theta**3,
                          theta**3])
        expect = np.array([1, 1 / 2, 1 / 3, 1 / 6, 1 / 4, 1 / 8, 1 / 12, 1 / 24])
        assert np.allclose(res + expect, expect * scale, atol=1e-12), (theta, res + expect)
    assert np.allclose(P.sum(axis=1), b, atol=1e-14)  # theta = 1: the step's solution


def test_dop853_tableau_in_the_engine():
    # the engine's DOP853 rows (scipy's coefficients): consistent row sums, the weights
    # (row 12, the FSAL stage on the new state) of order >= 5 by the conditions above
    # (order 8 is shown against scipy's own step in tests/test_flow.py), and both error
    # estimates annihilate the constant (they are differences of two solutions)
    from hslds.solvers.timeint import _core

    k = 2  # _core._tableau(METHOD_DOP853)
    A, C = _core._TAB_A[k], _core._TAB_C[k]
    assert np.allclose(A.sum(axis=1), C, atol=1e-13)
    b = A[_core.N_ST_8, :_core.N_ST_8 + 1]
    A13 = A[:_core.N_ST_8 + 1, :_core.N_ST_8 + 1]
    assert np.max(np.abs(_order_conditions(A13, b, C[:_core.N_ST_8 + 1], 5))) < 1e-12
    assert abs(_core._D8_E5.sum()) < 1e-13 and abs(_core._D8_E3.sum()) < 1e-13
