"""Smoke tests of the package surface (the detailed model tests live beside)."""

import numpy as np

import hslds
from hslds.paper import standard_system


def test_els_vertical_frequency_is_one():
    # PHYSICS.md §1: stiffness sums normalised by 8 k_z so the ELS has omega_n = 1
    m = hslds.modes(standard_system(l_hat=1.0))
    assert np.any(np.isclose(m.frequencies, 1.0, atol=1e-12))
