"""Compiled steady-state time integration of ``M q'' + R(q, q') = F(t)`` (paper Eq. 1, 11).

Solvers (swappable objects, see :class:`TimeIntegrator` for the contract):

``DormandPrince853(rtol, atol)``  adaptive Dormand-Prince 8(5,3), dense output, compiled (default)
``DormandPrince(rtol, atol)``  adaptive Dormand-Prince 5(4), dense output, compiled
``Tsit5(rtol, atol)``          adaptive Tsitouras 5(4), dense output, compiled
``RK4(steps_per_period)``      classical fixed-step RK4, compiled
``ScipyReference(method, rtol, atol)``  ``scipy.integrate.solve_ivp`` on the same physics

The compiled engine (:mod:`._core`) runs the integration loop, the right-hand side (the
model kernels, inlined: :func:`hslds.model.kernels.polynomial_block_sums` for the
polynomial axes of degree <= 3, vectorised, :func:`hslds.model.kernels.generalized_sums`
for every other axis; the linear part and the inverse mass matrix), the excitation and
the RMS / stroboscopic bookkeeping in one numba function per frequency point, in
parallel over points (one ``numba.prange`` lane per thread).

:func:`steady_state` is the entry point (:func:`steady_state_many` for many systems at
once); :func:`hslds.transmissibility` builds on it. :func:`flow` and :func:`flow_jacobian`
give the flow map and its Jacobian (shooting, Floquet multipliers) on the same engine.
"""

from .flow import FlowResult, flow, flow_jacobian
from .solvers import (
    RK4,
    CompiledIntegrator,
    DormandPrince,
    DormandPrince853,
    EmbeddedPair,
    EngineParameters,
    ScipyReference,
    TimeIntegrator,
    Tsit5,
    default_solver,
)
from .steady import (
    PROTOCOLS,
    STATUS_NAMES,
    DecayRate,
    SteadyStateInterrupted,
    SteadyStateRun,
    SteadyStateSettings,
    slowest_decay_rate,
    steady_state,
    steady_state_many,
)

__all__ = [
    "TimeIntegrator", "CompiledIntegrator", "EngineParameters", "EmbeddedPair", "Tsit5",
    "DormandPrince", "DormandPrince853", "RK4",
    "ScipyReference", "SteadyStateSettings", "SteadyStateRun", "SteadyStateInterrupted",
    "DecayRate", "slowest_decay_rate", "steady_state", "steady_state_many", "STATUS_NAMES",
    "PROTOCOLS", "flow", "flow_jacobian", "FlowResult", "default_solver",
]
