"""hslds: floating-raft vibration isolation on nonlinear HSLDS (quasi-zero-stiffness) isolators.

Layers, each depending only on those above it in this list:

``hslds.model``     rigid body, isolators, force laws, System (paper Eq. 1-2), its
                    linearisation, excitation
``hslds.solvers``   statics, time integration, harmonic balance, shooting
``hslds.results``   the result contract every analysis result follows
``hslds.analysis``  modes, transmissibility (time integration and harmonic balance),
                    onset frequency, swing and inclination checks
``hslds.study``     parameter studies (local or on a Dask cluster, Zarr stores)
``hslds.design``    design optimisation (Pareto fronts of isolation against swing)
``hslds.paper``     the seed paper's raft, reduced models and figures
``hslds.config``    TOML configuration files (a user's raft, or the paper's)
``hslds.cli``       the ``hslds`` command line

References
----------
B. Li, C. Shuai, J. Ma, "Mechanical characteristics analysis of high dimensional vibration
isolation systems based on high-static-low-dynamic stiffness technology", Scientific
Reports 14 (2024) 8212, published 8 April 2024 (the seed paper, cited as "paper Eq. N");
PHYSICS.md (the specification, cited as "PHYSICS.md §N").
"""

from ._lazy import lazy_attributes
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


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY)

__all__ = [
    "RigidBody", "Isolator", "IsolatorLimits", "System", "Excitation", "PaperUnits",
    "ForceLaw", "PolynomialLaw", "LinearLaw", "CubicLaw", "SnubberLaw", "ThreeSpringLaw",
    "hslds_coefficients", "hslds_law", "orientation_from_euler", "modes", "linear_transmissibility", "__version__",
    *_LAZY,
]
