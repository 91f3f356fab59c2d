"""Layer 3, analyses: linear modes and transmissibility, sweeps, design checks.

``hslds.analysis.transmissibility`` is the nonlinear transmissibility function (its module is
:mod:`hslds.analysis.forced_response`); like the other analyses that need the compiled
solvers, it is imported on first use so that ``import hslds.analysis`` stays light.
"""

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


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module 'hslds.analysis' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_LAZY))


__all__ = ["Modes", "modes", "LinearTransmissibility", "linear_transmissibility", *_LAZY]
