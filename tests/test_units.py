"""The dimensional route: SI raft vs the paper's dimensionless raft (paper text after Eq. 2)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hslds
from hslds import Excitation, PaperUnits
from hslds.paper import eccentric_excitation, standard_system, standard_system_si

# a 12 t raft, l_c = 1.5 m, k_z = 2e6 N/m per isolator
M, L_C, K_Z = 12000.0, 1.5, 2.0e6


def si_raft(l_hat=0.8, H_z=1.0, D_r=0.5, xi=0.06):
    # inertia m l_c^2 (PHYSICS.md §1: the unit coefficient in Eq. 11), Table 1 proportions
    return standard_system_si(M, M * L_C**2 * np.eye(3), K_Z, L_C, 2.4 * L_C, 0.07 * L_C,
                              l_hat, H_z, D_r, xi)


@pytest.mark.parametrize("l_hat,H_z,D_r", [(0.8, 1.0, 0.5), (1.0, 0.5, 0.25), (0.667, 2.0, 0.75)])
def test_si_frequencies_are_paper_frequencies_times_omega_n(l_hat, H_z, D_r):
    sys_si, units = si_raft(l_hat, H_z, D_r)
    assert units.omega_n == pytest.approx(np.sqrt(8 * K_Z / M), rel=1e-15)
    f_si = hslds.modes(sys_si).frequencies
    f_hat = hslds.modes(standard_system(l_hat, H_z, D_r)).frequencies
    assert np.allclose(f_si, f_hat * units.omega_n, rtol=1e-10)
    assert np.allclose(units.frequency_hz(f_hat), f_si / (2 * np.pi), rtol=1e-10)


def test_si_transmissibility_equals_paper_at_same_omega():
    sys_si, units = si_raft(0.8)
    exc_hat = eccentric_excitation()
    A = exc_hat.amplitude.real
    exc_si = Excitation(force=units.force_n(A[:3]), moment=units.moment_nm(A[3:]))
    assert np.allclose(units.generalized_force_hat(exc_si.amplitude.real), A, rtol=1e-15)
    Omega = np.linspace(0.1, 3.0, 40)
    T_hat = hslds.linear_transmissibility(standard_system(0.8), exc_hat, Omega)
    T_si = hslds.linear_transmissibility(sys_si, exc_si, Omega * units.omega_n)
    assert np.allclose(T_si.db, T_hat.db, rtol=0, atol=1e-9)
    # responses convert with the length scale (translations) and 1 rad (angles)
    assert np.allclose(T_si.response, units.state_si(T_hat.response.real)
                       + 1j * units.state_si(T_hat.response.imag), rtol=1e-9, atol=1e-15)


def test_si_restoring_force_scales_with_the_paper_units():
    # nonlinear and damped: R_SI(q, qd) = scales * R_hat(q_hat, qd_hat), with
    # q = l_c q_hat (translations), qd = l_c omega_n qd_hat
    sys_si, units = si_raft(0.7, xi=0.1)
    sys_hat = standard_system(0.7, xi=0.1)
    rng = np.random.default_rng(2)
    q_hat = rng.normal(scale=0.2, size=(5, 6))
    qd_hat = rng.normal(scale=0.2, size=(5, 6))
    q = units.state_si(q_hat)
    qd = units.state_si(qd_hat) * units.omega_n
    R_si = sys_si.restoring_force(q, qd)
    R_hat = sys_hat.restoring_force(q_hat, qd_hat)
    assert np.allclose(units.generalized_force_hat(R_si), R_hat, rtol=1e-12, atol=1e-15)
    F_si = sys_si.transmitted_force(q, qd)
    assert np.allclose(units.force_hat(F_si), sys_hat.transmitted_force(q_hat, qd_hat),
                       rtol=1e-12, atol=1e-15)


@settings(max_examples=40, deadline=None)
@given(st.floats(1.0, 1e6), st.floats(1e2, 1e9), st.floats(1e-2, 1e2), st.integers(1, 20),
       st.floats(-1e3, 1e3, allow_nan=False))
def test_paper_units_round_trips(mass, k_z, l_c, n, value):
    u = PaperUnits(mass, k_z, l_c, n)
    assert u.omega_n == pytest.approx(np.sqrt(n * k_z / mass), rel=1e-14)
    assert u.force_hat(u.force_n(value)) == pytest.approx(value, rel=1e-14, abs=1e-300)
    assert u.moment_hat(u.moment_nm(value)) == pytest.approx(value, rel=1e-14, abs=1e-300)
    assert u.length_hat(u.length_m(value)) == pytest.approx(value, rel=1e-14, abs=1e-300)
    assert u.Omega_from_hz(u.frequency_hz(value)) == pytest.approx(value, rel=1e-14, abs=1e-300)
    assert u.time_s(1.0) * u.omega_n == pytest.approx(1.0, rel=1e-15)
    assert u.force_scale == pytest.approx(n * k_z * l_c, rel=1e-15)
    assert u.moment_scale == pytest.approx(n * k_z * l_c**2, rel=1e-15)


def test_si_transmissibility_says_omega_in_its_messages_not_the_papers_Omega():
    # issue 11.6: an SI result names its frequencies omega [rad/s]; the paper's Omega is
    # omega / omega_n. QZS (l_hat 0.667) at Omega = 0.2 (the 1/5 superharmonic) with 4
    # samples per period: under-resolved (tests/test_transmissibility), in SI here
    from hslds.paper import standard_system_si

    sys_si, units = standard_system_si(M, M * L_C**2 * np.eye(3), K_Z, L_C, 2.4 * L_C,
                                       0.07 * L_C, l_hat=0.667)
    A = eccentric_excitation().amplitude.real
    exc = Excitation(force=units.force_n(A[:3]), moment=units.moment_nm(A[3:]))
    w = 0.2 * units.omega_n
    T = hslds.transmissibility(sys_si, exc, [w], samples_per_period=4, band_factor=0,
                               multistability="off")
    assert T.statuses == ("under-resolved",)
    coarse = [m for m in T.warnings if "under-resolved" in m]
    assert len(coarse) == 1 and f"omega {w:.4g}" in coarse[0]
    assert "Omega" not in " ".join(T.warnings) + T.message
    assert T.describe_point(0).startswith(f"omega={w:.4g}: under-resolved")
    # the paper's raft keeps its Omega
    paper = hslds.transmissibility(standard_system(0.667), eccentric_excitation(), [0.2],
                                   samples_per_period=4, band_factor=0, multistability="off")
    assert "(Omega 0.2)" in " ".join(paper.warnings)
    assert paper.describe_point(0).startswith("Omega=0.2: ")
