"""The compiled flow map (hslds.solvers.timeint.flow), the primitive of shooting.

Independent references: scipy's solve_ivp (DOP853) on the plain-NumPy model, and the
exact flow of a linear system, ``expm`` of its first-order matrix.
"""

import importlib
import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

import hslds
from hslds.paper import eccentric_excitation, standard_system, vertical_excitation
from hslds.solvers.timeint import flow, flow_jacobian, steady_state


def _reference_rhs(system, excitation, omega):
    """``y' = f(t, y)`` of Eq. (1) from the plain-NumPy model (the reference path)."""
    A = excitation.amplitude_at(omega)
    Minv = np.linalg.inv(system.mass_matrix)

    def rhs(t, y):
        F = A.real * math.cos(omega * t) - A.imag * math.sin(omega * t)
        R = system.restoring_force(y[:6], y[6:], method="reference")
        return np.concatenate([y[6:], Minv @ (F - R)])

    return rhs


def _scipy_flow(system, excitation, omega, y0, t0, t1, t_eval=None):
    rhs = _reference_rhs(system, excitation, omega)
    sol = solve_ivp(rhs, (t0, t1), y0, method="DOP853", rtol=1e-12, atol=1e-15,
                    t_eval=t_eval)
    return sol.y.T


def _general_system():
    from test_timeint import _general_system as make

    return make()


@pytest.mark.parametrize("make, exc, tol", [
    (lambda: standard_system(0.667, H_z=1.0), eccentric_excitation(), 1e-7),
    # products of inertia (the engine's mass-normalised state p = U q) and a snubber law
    # with a gap, whose kink limits a 5th-order method's accuracy where a start crosses it
    (_general_system, hslds.Excitation(force=(0.02, 0.01, 0.05), moment=(0.01, 0.0, 0.005)),
     1e-5),
], ids=["QZS raft", "general mass matrix"])
@pytest.mark.parametrize("method", ["DormandPrince", "DormandPrince853"])
def test_flow_equals_scipy_on_the_same_physics(make, exc, tol, method):
    system = make()
    omega = 0.8
    rng = np.random.default_rng(3)
    y0 = rng.normal(scale=0.05, size=(3, 12))
    t1 = 2 * 2 * np.pi / omega
    t_eval = np.linspace(0.3, t1, 7)
    res = flow(system, exc, omega, y0, t1, rtol=1e-10, t_eval=t_eval, method=method)
    assert res.success and res.statuses == ("completed",) * 3
    assert np.allclose(res.t_end, t1)
    for i in range(3):
        ref = _scipy_flow(system, exc, omega, y0[i], 0.0, t1, t_eval)
        scale = np.max(np.abs(ref), axis=0)
        assert np.max(np.abs(res.y[i] - ref[-1]) / scale) < tol
        assert np.max(np.abs(res.y_at[i] - ref) / scale) < 10 * tol  # dense output, order 4


def test_compiled_dop853_takes_scipys_steps_and_dense_output():
    # the compiled DOP853 (the default steady-state solver) against scipy's own DOP853
    # (scipy.integrate.DOP853: its Runge-Kutta step and 7th-order dense output, in Python,
    # on the plain-NumPy model): replaying scipy's accepted steps, both give the same
    # states at the step ends and inside the steps, to round-off
    from scipy.integrate import DOP853

    # the module (the package's name ``flow`` is the function)
    flow_module = importlib.import_module("hslds.solvers.timeint.flow")

    system, exc = standard_system(0.667, H_z=1.0), eccentric_excitation()
    omega = 0.47  # near the QZS raft's jump from rest
    rhs = _reference_rhs(system, exc, omega)
    y0 = np.random.default_rng(5).normal(scale=0.05, size=12)
    t1 = 2 * 2 * np.pi / omega
    ref = DOP853(rhs, 0.0, y0, t1, rtol=1e-5, atol=1e-8)
    ts, dense = [0.0], []
    while ref.status == "running":
        ref.step()
        ts.append(ref.t)
        dense.append(ref.dense_output())
    ts = np.array(ts)
    assert len(ts) > 10
    # two samples inside every step
    t_eval = np.sort(np.r_[ts[:-1] + 0.3 * np.diff(ts), ts[:-1] + 0.8 * np.diff(ts)])
    p = flow_module._prepare(system, exc, omega, y0, t1, 0.0, 1e-5, None,
                             "DormandPrince853", 10_000)
    steps = np.diff(ts)[None, :]
    y_at, y_end, counts, _, _ = flow_module._run(p, "DormandPrince853", 1e-5, 10_000, steps,
                                                 np.array([steps.shape[1]]), t_eval, 0)
    assert counts[0, 1] == steps.shape[1]
    expect = np.array([dense[np.searchsorted(ts, t) - 1](t) for t in t_eval])
    scale = np.max(np.abs(expect), axis=0)
    assert np.max(np.abs(y_end[0] - ref.y) / scale) < 1e-11
    assert np.max(np.abs(y_at[0] - expect) / scale) < 1e-11


def test_flow_of_many_starts_equals_each_start_alone():
    system, exc = standard_system(0.667), vertical_excitation()
    y0 = np.random.default_rng(0).normal(scale=0.1, size=(5, 12))
    together = flow(system, exc, 0.4, y0, 30.0, rtol=1e-8)
    for i in range(5):
        alone = flow(system, exc, 0.4, y0[i], 30.0, rtol=1e-8)
        assert np.array_equal(alone.y[0], together.y[i])
        assert alone.steps[0] == together.steps[i]


def test_monodromy_of_a_linear_system_is_the_matrix_exponential():
    # the ELS is linear: its flow over one period is affine, y(T) = expm(A T) y0 + b,
    # exactly; the finite differences along one step sequence recover expm(A T)
    system, exc = standard_system(1.0), vertical_excitation()
    omega = 1.2
    T = 2 * np.pi / omega
    Minv = np.linalg.inv(system.mass_matrix)
    A = np.zeros((12, 12))
    A[:6, 6:] = np.eye(6)
    A[6:, :6] = -Minv @ system.tangent_stiffness(method="reference")
    A[6:, 6:] = -Minv @ system.damping_matrix
    exact = scipy.linalg.expm(A * T)
    y0 = np.full(12, 0.01)
    for central in (False, True):
        y, J, base = flow_jacobian(system, exc, omega, y0, T, rtol=1e-11, central=central)
        assert base.success
        assert np.max(np.abs(J[0] - exact)) < (1e-6 if central else 2e-5)
    # multipliers: |mu| = exp(-decay T) for each mode of proportional damping
    mu = np.abs(np.linalg.eigvals(J[0]))
    assert np.all(mu < 1.0) and np.all(mu > 0.0)


def test_periodic_orbit_of_the_steady_state_is_a_fixed_point_of_the_flow():
    # the steady-state engine ends every point at phase 0 on its (period-1) orbit: one
    # period of the flow from there returns to it, to the engine's accuracy; and the
    # monodromy matrix of a stable orbit has its multipliers inside the unit circle
    system, exc = standard_system(0.9), eccentric_excitation()
    omega = 1.6
    run = steady_state(system, exc, [omega], settings=hslds.solvers.timeint.SteadyStateSettings(
        tol_db=1e-4))
    assert run.status_names == ["converged"] and run.period[0] == 1
    y_star = run.y_end[0]
    T = 2 * np.pi / omega
    y, J, _ = flow_jacobian(system, exc, omega, y_star, T, rtol=1e-11)
    scale = np.maximum(np.abs(y_star), 1e-3 * np.max(np.abs(y_star)))
    assert np.max(np.abs(y[0] - y_star) / scale) < 1e-3
    assert np.max(np.abs(np.linalg.eigvals(J[0]))) < 1.0


@pytest.mark.parametrize("kwargs, name", [
    (dict(y0=np.zeros(11)), "y0"), (dict(omega=-1.0), "omega"), (dict(t1=-1.0), "t1"),
    (dict(rtol=0.0), "rtol"), (dict(method="RK45"), "method"),
    (dict(t_eval=[5.0, 1.0]), "t_eval"), (dict(t_eval=[100.0]), "t_eval"),
])
def test_flow_rejects_bad_input(kwargs, name):
    args = dict(y0=np.zeros(12), omega=1.0, t1=10.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=f"'{name}'"):
        flow(standard_system(0.9), vertical_excitation(), args.pop("omega"), args.pop("y0"),
             args.pop("t1"), **args)
