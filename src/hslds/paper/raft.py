"""The paper's standard 8-isolator floating raft (Table 1) and its excitations (Eq. 14-15).

The implementation lives in the model layer (:mod:`hslds.model.layout`) so that
configuration files (``[layout] type = "paper-raft"``) can build it without importing
upward; this module is the paper-facing name for it.
"""

from __future__ import annotations

from ..model.layout import (
    ECCENTRICITY,
    TABLE_1,
    eccentric_excitation,
    raft_geometry,
    standard_system,
    standard_system_si,
    vertical_excitation,
)

__all__ = [
    "TABLE_1",
    "ECCENTRICITY",
    "raft_geometry",
    "standard_system",
    "standard_system_si",
    "vertical_excitation",
    "eccentric_excitation",
]
