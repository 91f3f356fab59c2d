"""Layer 3, analyses: linear modes and transmissibility, sweeps, design checks."""

from .linear import LinearTransmissibility, Modes, linear_transmissibility, modes

__all__ = ["Modes", "modes", "LinearTransmissibility", "linear_transmissibility"]
