"""Layer 3, analyses: linear modes and transmissibility, sweeps, design checks.

``hslds.analysis.transmissibility`` is the nonlinear transmissibility function (its module is
:mod:`hslds.analysis.forced_response`); like the other analyses that need the compiled
solvers, it is imported on first use so that ``import hslds.analysis`` stays light.
"""

from .._lazy import lazy_attributes
from .linear import LinearTransmissibility, Modes, linear_transmissibility, modes

# analyses that load the compiled solvers, imported on first use: name -> module
_LAZY = {
    "transmissibility": ".forced_response",
    "transmissibility_many": ".forced_response",
    "TransmissibilityResult": ".forced_response",
    "Multistability": ".forced_response",
    "harmonic_balance": ".frf",
    "onset_frequency": ".onset",
    "inclination_check": ".inclination",
}


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY)


__all__ = ["Modes", "modes", "LinearTransmissibility", "linear_transmissibility", *_LAZY]
