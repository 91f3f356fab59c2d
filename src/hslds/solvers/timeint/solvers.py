"""Swappable time-integration solvers for the steady-state engine.

A solver object only says *how* to integrate ``M q'' + R(q, q') = F(t)``; *what* is
integrated (the system, the excitation, the transient, the windows, the protocol) is
decided by :func:`hslds.solvers.timeint.steady_state`. Solvers are small frozen
dataclasses, in the spirit of ``scipy.integrate.solve_ivp``'s ``method=`` and diffrax's
solver objects, so they can be passed around, compared and recorded in provenance.

The contract (:class:`TimeIntegrator`) is two abstract methods: each solver supplies its
own engine parameters (:meth:`TimeIntegrator.engine_parameters`: method, tolerances,
step bounds, transient relaxation) and integrates a prepared batch of points
(:meth:`TimeIntegrator.integrate`); the steady-state driver never asks which solver it
holds.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import asdict, dataclass

import numpy as np

from ..._validation import check_in_range, check_positive
from . import _core

__all__ = ["TimeIntegrator", "CompiledIntegrator", "EngineParameters", "EmbeddedPair", "Tsit5",
           "DormandPrince", "DormandPrince853", "RK4", "ScipyReference",
           "default_solver"]

#: upper bound on a step of the 5(4) pairs [periods] (the engine computes the stages'
#: excitation phases by a series up to Omega h = pi / 2, beyond it with libm)
H_MAX_PERIODS = 0.25


@dataclass(frozen=True)
class EngineParameters:
    """How one solver integrates a set of frequency points (arrays: one entry per point).

    Attributes
    ----------
    method : int
        Compiled method code (``_core.METHOD_DP5``, ``_core.METHOD_RK4``; -1: not compiled).
    rtol : float
        Relative tolerance (0: no error control).
    atol : ndarray (F, 12)
        Absolute tolerance per state component.
    h_init, h_max : ndarray (F,)
        First step and largest step [time units] (equal for a fixed step).
    relax_rate : ndarray (F,)
        Rate of the transient's tolerance relaxation ``exp(rate (t_window - t))``
        (0: a uniform tolerance).
    relax_max : float
        Cap of that relaxation.
    max_steps : int
        Bound on accepted plus rejected steps per point.
    gated : bool
        Relax only after the contraction gate has opened (and go back to the gate's
        state, at the uniform tolerance, if the contraction then fails); False: from
        ``t = 0`` wherever ``relax_rate > 0``.
    """

    method: int
    rtol: float
    atol: np.ndarray
    h_init: np.ndarray
    h_max: np.ndarray
    relax_rate: np.ndarray
    relax_max: float
    max_steps: int
    gated: bool = False


@dataclass(frozen=True)
class TimeIntegrator(ABC):
    """Base class: the solver contract.

    A solver integrates the first-order form ``y = (q, q')``, ``y' = (q', M^-1 (F(t) -
    R(q, q')))`` of paper Eq. (1) from ``t = 0`` over a transient of whole excitation
    periods and then over RMS windows of whole periods. It must

    * evaluate the physics only through the model (the compiled kernels of
      :mod:`hslds.model.kernels`, or :meth:`hslds.System.restoring_force` and
      :meth:`hslds.System.isolator_forces` for the reference path);
    * provide the state at arbitrary times inside a step (dense output), so that the
      transmitted force can be sampled at uniform excitation phases;
    * stop with a status, never hang: a bound on steps (``max_steps``, rejected steps
      included), a bound on the state (divergence) and a lower bound on the step size;
    * count its work: accepted steps, rejected steps (``-1`` where the backend does not
      report them) and right-hand-side evaluations.

    Two abstract methods make a solver: :meth:`engine_parameters` and :meth:`integrate`.
    Subclasses: :class:`DormandPrince` (compiled, adaptive, the default), :class:`Tsit5`
    (compiled, adaptive), :class:`RK4` (compiled, fixed step), all
    :class:`CompiledIntegrator`, and :class:`ScipyReference` (``scipy.integrate.solve_ivp``).
    """

    #: short name recorded in results
    name = "base"
    #: True when the solver runs in the compiled (numba) engine
    compiled = True

    def describe(self) -> dict:
        """Parameters of the solver as a plain dict (for provenance attributes)."""
        return {"solver": self.name, **asdict(self)}

    @abstractmethod
    def engine_parameters(self, period, q_scale, v_scale, omega_max: float,
                          decay_rate: float) -> EngineParameters:
        """The solver's parameters at each point.

        Parameters
        ----------
        period : ndarray (F,)
            Excitation period of each point [time units].
        q_scale, v_scale : ndarray (F,)
            Largest displacement and velocity amplitude of the response linearised at
            rest, at each point (the scale of the state).
        omega_max : float
            Highest undamped natural frequency at rest [rad/time unit].
        decay_rate : float
            Slowest decay rate of the linearised damped system [1/time unit].
        """

    @abstractmethod
    def integrate(self, batch) -> None:
        """Integrate every point of ``batch`` and write its outputs.

        ``batch`` is a :class:`hslds.solvers.timeint.batch.EngineBatch`: the prepared
        designs and points, the sequences to run (independent points, sweeps), the
        output arrays and these solver's :meth:`engine_parameters`.
        """


class CompiledIntegrator(TimeIntegrator):
    """A solver of the compiled engine (:mod:`._core`): it integrates a batch there.

    Subclasses define ``split_linear`` (lowering of the right-hand side, see
    :mod:`hslds.solvers.timeint.lowering`) and :meth:`engine_parameters`.
    """

    def integrate(self, batch) -> None:
        batch.run_compiled(split_linear=bool(self.split_linear))


@dataclass(frozen=True)
class EmbeddedPair(CompiledIntegrator):
    """Adaptive explicit embedded Runge-Kutta pair with dense output, compiled: the shared
    part of :class:`DormandPrince853` (the default), :class:`DormandPrince` and
    :class:`Tsit5`, which differ in their coefficients (and DOP853 in its error estimate
    and step control) only.

    Parameters
    ----------
    rtol : float
        Relative tolerance of the local error (mixed error norm of Hairer et al.,
        ``atol + rtol |y|``), RMS over the state components that move: those whose
        ``rtol`` times amplitude exceeds their ``atol``. Components at rest would dilute
        the RMS: under a vertical force only z and z' move, and an RMS over all 12
        components let their error grow 2.4x (0.013-0.016 dB of T_z near the folds of
        the QZS resonance, 0.008 dB at the linear resonance).
    atol : float or None
        Absolute tolerance. ``None``: ``1e-3 rtol`` times the largest amplitude of the
        linearised response at that frequency (displacements; Omega times it for
        velocities). The error of each component is also measured against its running
        amplitude (about two periods of memory), so the relative tolerance acts on the
        oscillation amplitude rather than on the instantaneous value.
    relax_transient : bool
        Loosen the tolerance during the transient by ``exp(rate (t_window - t))`` (at most
        ``relax_max``) from ``t = 0``, on the argument that an error made at time t is
        damped by the slowest linear decay rate ``rate`` before the RMS window starts.
        Off by default: the argument holds only on a single attractor. Where the response
        is multistable (the QZS raft near its jumps) the transient decides which steady
        state is reached, and a loosened transient lands on another attractor (the
        paper's raft, l_hat = 0.667, vertical excitation, from rest at Omega = 0.318: -8
        dB relaxed against +12 dB from a tight integration). Use it only where the
        response is known to be unique (a linear system, a monostable range).
    contraction_gate : bool
        Loosen the tolerance (as ``relax_transient`` does, and never beyond the motion
        of the stroboscopic state per period) only once that state is seen contracting
        at least at the linearised decay rate, and keep the loosened run only if the
        contraction holds to the end: where it fails, the point goes back to the gate's
        state and runs on at the uniform tolerance, with the result of a run without the
        gate (``run.extra["contraction_gate"]`` says which, per point). Off by default
        (the uniform tolerance throughout): it saves 4-13 % of the steps and changed no
        attractor in the checks of docs/dynamics.md, but as first tried (two shrinking
        blocks) it let a relaxed run stop 0.038 dB off where the strobed state stalled,
        and the present rule is checked on fewer cases than the default. Ignored with
        ``relax_transient=True``.
    relax_max : float
        Cap of that loosening factor.
    max_steps : int
        Bound on accepted plus rejected steps per frequency point.
    split_linear : bool
        Evaluate the linear isolator axes and the dampers as one constant matrix (taken
        from the model kernel) and call the kernel only on the nonlinear axes (see
        :mod:`hslds.solvers.timeint.lowering`); identical physics, fewer operations.

    Notes
    -----
    The default ``rtol`` was chosen by measurement so that T is within 0.01 dB of a
    SciPy DOP853 ``rtol=1e-10`` reference on the paper's raft
    (``benchmarks/bench_dynamics.py``, ``tests/test_timeint.py``,
    ``tests/test_bistable.py``). With the uniform tolerance (``relax_transient=False``),
    gated or not, the steady state reached is that of a tight integration from the same
    initial state at every point tested near the jumps of the QZS raft, within 0.003 in
    Omega of them (docs/dynamics.md lists the points and errors).
    """

    rtol: float = 1e-4
    atol: float | None = None
    relax_transient: bool = False
    contraction_gate: bool = False
    relax_max: float = 100.0
    max_steps: int = 2_000_000
    split_linear: bool = True
    name = "EmbeddedPair"
    #: the compiled method (coefficient set)
    method_code = -1
    #: upper bound on a step [periods]
    h_max_periods = H_MAX_PERIODS

    def __post_init__(self):
        check_in_range("rtol", self.rtol, 1e-14, 1.0, low_open=True)
        if self.atol is not None:
            check_positive("atol", self.atol)
        check_in_range("relax_max", self.relax_max, 1.0, 1e12)
        check_positive("max_steps", self.max_steps)

    def engine_parameters(self, period, q_scale, v_scale, omega_max, decay_rate):
        """Adaptive steps: ``atol`` from the linear response scale unless given; the
        first step ``min(period / 20, 0.1 / omega_max)``, at most a quarter period."""
        period = np.asarray(period, dtype=float)
        F = period.size
        rtol = float(self.rtol)
        if self.atol is None:
            atol = 1e-3 * rtol * np.concatenate(
                [np.repeat(np.asarray(q_scale)[:, None], 6, axis=1),
                 np.repeat(np.asarray(v_scale)[:, None], 6, axis=1)], axis=1)
        else:
            atol = np.full((F, 12), float(self.atol))
        relax = bool(self.relax_transient) or bool(self.contraction_gate)
        rate = float(decay_rate) if relax else 0.0
        return EngineParameters(
            method=self.method_code, rtol=rtol, atol=np.ascontiguousarray(atol),
            h_init=np.minimum(period / 20.0, 0.1 / omega_max), h_max=period * self.h_max_periods,
            relax_rate=np.full(F, rate), relax_max=float(self.relax_max),
            max_steps=int(self.max_steps),
            gated=bool(self.contraction_gate) and not bool(self.relax_transient))


@dataclass(frozen=True)
class Tsit5(EmbeddedPair):
    """Adaptive Tsitouras 5(4) with 4th-order dense output, compiled.

    Parameters as :class:`EmbeddedPair` (``rtol=1e-4``, uniform tolerance).

    Notes
    -----
    Ch. Tsitouras, Runge-Kutta pairs of order 5(4) satisfying only the first column
    simplifying assumption, Comput. Math. Appl. 62 (2011) 770-775 (the default of
    DifferentialEquations.jl). Not the default, measured: on the paper's 100-point
    eccentric sweep at the same ``rtol`` it takes 12-13 % fewer steps than
    Dormand-Prince and is closer to the reference (0.0034 against 0.0048 dB at l_hat
    0.667), but within 0.002 in Omega of the folds of the vertical QZS resonance it is
    0.010-0.013 dB off (Dormand-Prince 0.004-0.005 dB), and it needs ``rtol=5e-5``, with
    as many steps as Dormand-Prince at 1e-4, to match there.
    """

    name = "Tsit5"
    method_code = _core.METHOD_TS5


@dataclass(frozen=True)
class DormandPrince(EmbeddedPair):
    """Adaptive Dormand-Prince 5(4) with 4th-order dense output, compiled (ode45's method).

    Parameters as :class:`EmbeddedPair` (``rtol=1e-4``, uniform tolerance).

    Notes
    -----
    Dormand & Prince, J. Comput. Appl. Math. 6 (1980) 19-26; dense output of Hairer,
    Norsett & Wanner, Solving ODEs I, §II.6 (scipy's RK45 and MATLAB's ode45, which the
    paper used). The default before :class:`DormandPrince853`: at the same ``rtol`` it
    is further from the tight reference than DOP853 at 165 of 170 hard points near the
    QZS raft's folds and basin edges (6.4x, median), 0.016 and 0.011 dB off at two of
    them and unsettled at three where the reference had settled, and about 10 % slower
    on the paper's sweeps (docs/dynamics.md).
    """

    name = "DormandPrince"
    method_code = _core.METHOD_DP5


@dataclass(frozen=True)
class DormandPrince853(EmbeddedPair):
    """Adaptive Dormand-Prince 8(5,3) with 7th-order dense output, compiled (scipy's
    ``DOP853``).

    Parameters as :class:`EmbeddedPair` (``rtol=1e-4``, uniform tolerance).

    Notes
    -----
    Hairer, Norsett & Wanner, Solving ODEs I (2nd ed.), Sec. II.10: 12 stages per step
    (the 13th, at ``t + h`` on the new state, is the next step's first), the 5th-order
    error estimate corrected by the 3rd-order one, PI step control (beta 0.04), and on
    the steps that are sampled three more stages for the 7th-order dense output. The
    coefficients are scipy's, so that the compiled and the reference paths integrate
    with one method: replaying scipy's steps, both give the same states and dense
    output to 1e-11 (tests/test_flow.py).

    The default. At ``rtol=1e-4`` it takes 2.4x fewer steps than :class:`DormandPrince`
    (12 stages each against 6, 15 on the sampled steps) for about 10 % less time on the
    paper's sweeps, and is closer to the tight reference, most of all near the folds and
    basin edges of the QZS raft, where the transient decides the attractor (checked at
    117 points along sweeps into the folds and 84 around the basin edges from rest,
    docs/dynamics.md). At ``rtol=3e-4`` it reached the other attractor at the basin
    edge 0.3219 (on a grid of 1e-4 in Omega); the default keeps 1e-4.
    """

    name = "DormandPrince853"
    method_code = _core.METHOD_DOP853
    #: in the transient its steps are limited by accuracy (at most half a period); in
    #: the sampled windows the engine caps every method at a quarter period
    #: (``_core.H_MAX_SAMPLED``, for the dense output)
    h_max_periods = 0.5


def default_solver() -> TimeIntegrator:
    """The time integrator used where none is given: :class:`DormandPrince853`."""
    return DormandPrince853()


@dataclass(frozen=True)
class RK4(CompiledIntegrator):
    """Classical fixed-step 4th-order Runge-Kutta, compiled, cubic Hermite dense output.

    Parameters
    ----------
    steps_per_period : int
        Steps per excitation period (at least). The step is ``period / n`` with the
        smallest integer ``n >= steps_per_period`` such that the step is also at most
        ``max_step``.
    max_step : float or None
        Upper bound on the step [time units]. ``None``: ``0.5 / omega_max`` with
        ``omega_max`` the highest undamped natural frequency at rest, which keeps RK4
        well inside its stability region for every mode at low excitation frequency.
    max_steps : int
        Bound on steps per frequency point.
    split_linear : bool
        As for :class:`DormandPrince`.

    Notes
    -----
    No error control: accuracy is the user's responsibility. Useful as an independent
    cross-check of :class:`DormandPrince` and for timing studies.
    """

    steps_per_period: int = 64
    max_step: float | None = None
    max_steps: int = 5_000_000
    split_linear: bool = True
    name = "RK4"

    def __post_init__(self):
        check_in_range("steps_per_period", self.steps_per_period, 4, 1e7)
        if int(self.steps_per_period) != self.steps_per_period:
            raise ValueError(
                f"parameter 'steps_per_period' = {self.steps_per_period!r}: must be an integer"
            )
        if self.max_step is not None:
            check_positive("max_step", self.max_step)
        check_positive("max_steps", self.max_steps)

    def engine_parameters(self, period, q_scale, v_scale, omega_max, decay_rate):
        """Fixed steps ``period / n``, the least ``n >= steps_per_period`` with a step of
        at most ``max_step`` (default ``0.5 / omega_max``)."""
        period = np.asarray(period, dtype=float)
        F = period.size
        max_step = 0.5 / omega_max if self.max_step is None else float(self.max_step)
        n_per = np.maximum(int(self.steps_per_period), np.ceil(period / max_step - 1e-9))
        h = period / n_per
        return EngineParameters(
            method=_core.METHOD_RK4, rtol=0.0, atol=np.ones((F, 12)), h_init=h,
            h_max=h.copy(), relax_rate=np.zeros(F), relax_max=1.0,
            max_steps=int(self.max_steps))


@dataclass(frozen=True)
class ScipyReference(TimeIntegrator):
    """Reference path: ``scipy.integrate.solve_ivp`` on the same physics.

    Parameters
    ----------
    method : str
        Any explicit ``solve_ivp`` method: "RK45", "DOP853", "RK23".
    rtol, atol : float
        Passed to ``solve_ivp``.
    physics : {"compiled", "reference"}
        How :meth:`hslds.System.restoring_force` and :meth:`~hslds.System.isolator_forces`
        are evaluated: the compiled kernels (fast) or the plain NumPy path (independent
        of the compiled kernels, slow).
    max_steps : int
        Bound on RHS evaluations per point (checked between windows).

    Notes
    -----
    Slow (Python right-hand side); meant for validating the compiled solvers. Same
    transient, windows, sampling and convergence test as the compiled path; the
    rejected-step counter is reported as -1 (solve_ivp does not expose it).
    """

    method: str = "DOP853"
    rtol: float = 1e-10
    atol: float = 1e-12
    physics: str = "compiled"
    max_steps: int = 50_000_000
    name = "ScipyReference"
    compiled = False

    def __post_init__(self):
        if self.method not in ("RK45", "DOP853", "RK23"):
            raise ValueError(
                f"parameter 'method' = {self.method!r}: must be 'RK45', 'DOP853' or 'RK23'"
            )
        check_in_range("rtol", self.rtol, 1e-14, 1.0, low_open=True)
        check_positive("atol", self.atol)
        if self.physics not in ("compiled", "reference"):
            raise ValueError(
                f"parameter 'physics' = {self.physics!r}: must be 'compiled' or 'reference'"
            )

    def engine_parameters(self, period, q_scale, v_scale, omega_max, decay_rate):
        """solve_ivp's own tolerances; step control is solve_ivp's."""
        period = np.asarray(period, dtype=float)
        F = period.size
        return EngineParameters(
            method=-1, rtol=float(self.rtol), atol=np.full((F, 12), float(self.atol)),
            h_init=np.full(F, math.nan), h_max=np.full(F, math.inf),
            relax_rate=np.zeros(F), relax_max=1.0, max_steps=int(self.max_steps))

    def integrate(self, batch) -> None:
        from .reference import run_reference

        run_reference(batch, self)
