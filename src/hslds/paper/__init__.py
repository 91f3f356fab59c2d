"""The seed paper: Li, Shuai & Ma, Sci. Rep. 14:8212 (2024), its raft, models and figures."""

from .raft import (
    ECCENTRICITY,
    TABLE_1,
    eccentric_excitation,
    raft_geometry,
    standard_system,
    standard_system_si,
    vertical_excitation,
)
from .swing import SwingResponse, swing_response

__all__ = [
    "swing_response", "SwingResponse",
    "TABLE_1", "ECCENTRICITY", "raft_geometry", "standard_system", "standard_system_si",
    "vertical_excitation", "eccentric_excitation",
]
