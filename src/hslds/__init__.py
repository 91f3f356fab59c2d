"""hslds: floating-raft vibration isolation on nonlinear HSLDS (quasi-zero-stiffness) isolators.

Layers, each depending only on those above it in this list:

``hslds.model``     rigid body, isolators, force laws, System (paper Eq. 1-2), excitation
``hslds.solvers``   statics, time integration
``hslds.analysis``  modes, transmissibility, sweeps, design checks
``hslds.paper``     the seed paper's raft, reduced models and figures
``hslds.config``    TOML configuration files (a user's raft, or the paper's)
``hslds.cli``       the ``hslds`` command line
"""

from .analysis import linear_transmissibility, modes
from .model import (
    CubicLaw,
    Excitation,
    ForceLaw,
    Isolator,
    IsolatorLimits,
    LinearLaw,
    PaperUnits,
    PolynomialLaw,
    RigidBody,
    SnubberLaw,
    System,
    ThreeSpringLaw,
    hslds_coefficients,
    hslds_law,
    orientation_from_euler,
)

__version__ = "0.1.0"

# Higher-layer entry points, imported on first use so that `import hslds` stays light.
_LAZY = {
    "static_equilibrium": ".solvers.statics",
    "inclination_check": ".analysis.inclination",
    "transmissibility": ".analysis.forced_response",
    "transmissibility_many": ".analysis.forced_response",
    "parameter_study": ".study",
    "load_config": ".config",
    "harmonic_balance": ".analysis.frf",
    "shooting": ".solvers.shooting",
    "optimize_design": ".design",
}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module 'hslds' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_LAZY))

__all__ = [
    "RigidBody", "Isolator", "IsolatorLimits", "System", "Excitation", "PaperUnits",
    "ForceLaw", "PolynomialLaw", "LinearLaw", "CubicLaw", "SnubberLaw", "ThreeSpringLaw",
    "hslds_coefficients", "hslds_law", "orientation_from_euler", "modes", "linear_transmissibility", "__version__",
    *_LAZY,
]
