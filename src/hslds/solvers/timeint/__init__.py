"""Compiled steady-state time integration of ``M q'' + R(q, q') = F(t)`` (paper Eq. 1, 11).

Solvers (swappable objects, see :class:`TimeIntegrator` for the contract):

``DormandPrince(rtol, atol)``  adaptive Dormand-Prince 5(4), dense output, compiled (default)
``RK4(steps_per_period)``      classical fixed-step RK4, compiled
``ScipyReference(method, rtol, atol)``  ``scipy.integrate.solve_ivp`` on the same physics

The compiled engine (:mod:`._core`) runs the integration loop, the right-hand side (the
model kernel :func:`hslds.model.kernels.generalized_sums`, inlined, and the inverse mass
matrix), the excitation and the RMS / stroboscopic bookkeeping in one numba function per
frequency point, in parallel over points (one ``numba.prange`` lane per thread).

:func:`steady_state` is the entry point; :func:`hslds.transmissibility` builds on it.
"""

from .solvers import RK4, DormandPrince, ScipyReference, TimeIntegrator
from .steady import (
    PROTOCOLS,
    STATUS_NAMES,
    DecayRate,
    SteadyStateInterrupted,
    SteadyStateRun,
    SteadyStateSettings,
    slowest_decay_rate,
    steady_state,
)

__all__ = [
    "TimeIntegrator", "DormandPrince", "RK4", "ScipyReference",
    "SteadyStateSettings", "SteadyStateRun", "SteadyStateInterrupted", "DecayRate",
    "slowest_decay_rate", "steady_state", "STATUS_NAMES", "PROTOCOLS",
]
