"""hslds: floating-raft vibration isolation on nonlinear HSLDS (quasi-zero-stiffness) isolators.

Layers, each depending only on those above it in this list:

``hslds.model``     rigid body, isolators, force laws, System (paper Eq. 1-2), excitation
``hslds.solvers``   statics, time integration, harmonic balance
``hslds.analysis``  modes, transmissibility, sweeps, design checks
``hslds.paper``     the seed paper's raft, reduced models and figures
``hslds.cli``       the ``hslds`` command line
"""

from .analysis import linear_transmissibility, modes
from .model import (
    CubicLaw,
    Excitation,
    ForceLaw,
    Isolator,
    LinearLaw,
    PaperUnits,
    PolynomialLaw,
    RigidBody,
    SnubberLaw,
    System,
    ThreeSpringLaw,
    hslds_coefficients,
    hslds_law,
)

__version__ = "0.1.0"

__all__ = [
    "RigidBody", "Isolator", "System", "Excitation", "PaperUnits",
    "ForceLaw", "PolynomialLaw", "LinearLaw", "CubicLaw", "SnubberLaw", "ThreeSpringLaw",
    "hslds_coefficients", "hslds_law", "modes", "linear_transmissibility", "__version__",
]
