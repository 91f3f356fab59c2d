"""hslds.transmissibility: the paper's dynamic statements (issue 4 "Must show") as tests.

References: the exact linear steady state (`linear_transmissibility`, and the isolator
forces of the model on the complex linear response), the structure of Eq. (11) (x and y
decouple from z at H_z = 0), and PHYSICS.md §3 (superharmonic resonances, the
non-periodic window of the QZS raft under eccentric excitation).
"""

import re
from pathlib import Path

import numpy as np
import pytest

import hslds
from hslds.analysis.forced_response import (
    TransmissibilityInterrupted,
    TransmissibilityResult,
    harmonic_name,
    transmissibility,
)
from hslds.paper import eccentric_excitation, standard_system, vertical_excitation
from hslds.solvers.timeint import DormandPrince

GRID = np.linspace(0.05, 3.0, 100)
COARSE = np.linspace(0.05, 3.0, 45)
_memo = {}


def _T(l_hat, H_z=1.0, D_r=0.5, omega=COARSE, protocol="rest"):
    key = (l_hat, H_z, D_r, omega.tobytes(), protocol)
    if key not in _memo:
        _memo[key] = transmissibility(standard_system(l_hat, H_z=H_z, D_r=D_r),
                                      eccentric_excitation(), omega, protocol=protocol)
    return _memo[key]


# ----------------------------------------------------------------- linear limit
def test_els_equals_linear_transmissibility_in_all_directions():
    # Must show: ELS (l_hat = 1) time-domain T = linear_transmissibility to 1e-3 dB in all
    # three directions, eccentric excitation (Eq. 15), over the whole grid. tol_db = 1e-3
    # and rtol 1e-5 (the defaults give about 4e-3 dB).
    system = standard_system(1.0)
    res = transmissibility(system, eccentric_excitation(), GRID, solver=DormandPrince(1e-5),
                           tol_db=1e-3)
    lin = hslds.linear_transmissibility(system, eccentric_excitation(), GRID)
    assert res.ok
    assert np.max(np.abs(res.db - lin.db)) <= 1e-3
    # all power on the excitation frequency: a linear response has no other line
    for d in "xyz":
        assert np.all(res.power_fraction(1, d) > 0.9999)


def test_els_rotating_unbalance_with_sin_components():
    # frequency_power = 2 and complex amplitudes (F_z = sin): reference amplitudes grow as
    # Omega^2; the steady state again equals the linear solution
    system = standard_system(1.0, H_z=0.5)
    exc = hslds.Excitation.rotating_unbalance(0.004, axis="x", point=(0.3, 0.5, -0.05))
    w = np.linspace(0.1, 2.5, 25)
    res = transmissibility(system, exc, w, solver=DormandPrince(1e-5), tol_db=1e-3)
    lin = hslds.linear_transmissibility(system, exc, w)
    assert np.all(np.isnan(res.db[:, 0])) and np.all(np.isnan(lin.db[:, 0]))  # no F_x
    assert np.nanmax(np.abs(res.db - lin.db)) <= 1e-3


def test_isolator_rms_forces_equal_the_linear_isolator_amplitudes():
    system = standard_system(1.0)
    exc = eccentric_excitation()
    w = np.array([0.4, 1.0, 1.9])
    res = transmissibility(system, exc, w, solver=DormandPrince(1e-6), tol_db=1e-3)
    lin = hslds.linear_transmissibility(system, exc, w)
    for n, W in enumerate(w):
        Q = lin.response[n]
        Zr = system.isolator_forces(Q.real, (1j * W * Q).real, method="reference")
        Zi = system.isolator_forces(Q.imag, (1j * W * Q).imag, method="reference")
        rms = np.abs(Zr + 1j * Zi) / np.sqrt(2)
        assert np.allclose(res.isolator_rms[n], rms, rtol=2e-4, atol=1e-9)


# ----------------------------------------------------------------- paper statements
def test_Tx_Ty_do_not_depend_on_l_hat_at_Hz_0():
    # paper Fig. 10; with a_z = 0 the x, y rows of Eq. (11) involve only x, y
    # (k_lx = k_ly = 1 for every l_hat, PHYSICS.md §1): identical to tol_db
    qzs = _T(0.667, H_z=0.0)
    els = _T(1.0, H_z=0.0)
    assert np.max(np.abs(qzs.db[:, :2] - els.db[:, :2])) <= 0.01


def test_Hz_barely_changes_Tz():
    # paper Figs. 7-9: "H_z has little effect ... in the z direction". Over the points
    # periodic for both H_z = 0 and 1: median <= 0.05 dB, 90th percentile <= 0.5 dB (the
    # largest differences sit at the QZS jump and its superharmonic peaks)
    for l_hat in (0.667, 0.9):
        a, b = _T(l_hat, H_z=0.0), _T(l_hat, H_z=1.0)
        m = a.periodic & b.periodic
        d = np.abs(a.db[m, 2] - b.db[m, 2])
        assert np.median(d) <= 0.05, l_hat
        assert np.percentile(d, 90) <= 0.5, l_hat


def test_Dr_changes_Tx_and_Tz_little():
    # paper Figs. 12-13, D_r = 0.25 against 0.5 (periodic points): 90th percentile of
    # |dT| <= 1 dB for the QZS, <= 0.2 dB for l_hat = 0.8 (measured: 0.3-0.5 and < 0.1)
    for l_hat, tol in ((0.667, 1.0), (0.8, 0.2)):
        a, b = _T(l_hat, D_r=0.25), _T(l_hat, D_r=0.5)
        m = a.periodic & b.periodic
        for d in (0, 2):
            assert np.percentile(np.abs(a.db[m, d] - b.db[m, d]), 90) <= tol, (l_hat, d)


@pytest.mark.parametrize("k, lo, hi", [(3, 0.30, 0.37), (5, 0.18, 0.22)])
def test_qzs_secondary_peaks_are_odd_superharmonic_resonances(k, lo, hi):
    # Must show (PHYSICS.md §3): for the QZS at H_z = 1 the secondary T_x, T_y peaks sit
    # near Omega = 1/3 and 1/5, and the extra transmitted-force power of the peak is at
    # k Omega: >= 80 % of the rise in mean-square force over the flanks is the k Omega line
    w = np.linspace(lo, hi, 15)
    res = transmissibility(standard_system(0.667, H_z=1.0), eccentric_excitation(), w)
    assert res.ok
    dirs = ("x", "y") if k == 3 else ("y",)
    for d in dirs:
        j = "xyz".index(d)
        i = int(np.argmax(res.db[:, j]))
        assert 0 < i < w.size - 1
        assert abs(w[i] - 1 / k) < 0.1 / k
        flank = int(np.argmin(res.db[[0, -1], j])) * (w.size - 1)
        assert res.db[i, j] - res.db[flank, j] >= 3.0
        order = list(res.harmonic_orders).index(k)
        p_line = res.harmonics[:, order, j] ** 2
        p_all = np.nansum(res.harmonics[:, 1:, j] ** 2, axis=1)  # NaN: orders not resolved
        rise = (p_line[i] - p_line[flank]) / (p_all[i] - p_all[flank])
        assert rise >= 0.8, (d, rise)
        assert res.dominant_harmonic(d)[1][i] == f"{k}Ω"


def test_qzs_non_periodic_window_is_flagged():
    # PHYSICS.md §3: from rest, the QZS eccentric response is not periodic between about
    # Omega = 0.48 and 0.63; outside it is. Flagged points carry their spread.
    w = np.linspace(0.40, 0.70, 13)
    res = transmissibility(standard_system(0.667, H_z=1.0), eccentric_excitation(), w)
    flagged = w[~res.periodic]
    assert flagged.size >= 3
    assert flagged.min() >= 0.47 and flagged.max() <= 0.64
    assert np.any((flagged > 0.52) & (flagged < 0.6))
    assert np.all(res.periodic[(w < 0.46) | (w > 0.66)])
    assert np.nanmax(res.spread_db[~res.periodic]) > 0.05
    assert not np.any(res.converged[~res.periodic])
    assert np.all(np.isfinite(res.db[~res.periodic, :]))  # finite, with the flag
    assert "not periodic" in res.message


def test_sweeps_show_the_qzs_jump_hysteresis():
    # vertical excitation (Eq. 14) of the QZS: the resonant branch survives longer on a
    # sweep up (jump down near Omega 0.45) than the sweep down (jump up near 0.31),
    # PHYSICS.md §3; at Omega = 0.4 the two protocols sit on different branches
    w = np.linspace(0.25, 0.50, 11)
    s, e = standard_system(0.667), vertical_excitation()
    up = transmissibility(s, e, w, protocol="sweep-up")
    down = transmissibility(s, e, w, protocol="sweep-down")
    i = int(np.argmin(np.abs(w - 0.4)))
    assert up.db[i, 2] > 5.0 and down.db[i, 2] < -5.0
    assert up.protocol == "sweep-up" and down.protocol == "sweep-down"


def test_vertical_excitation_leaves_Tx_Ty_undefined_and_says_so():
    res = transmissibility(standard_system(0.8), vertical_excitation(), [0.5, 2.0])
    assert np.all(np.isnan(res.db[:, :2])) and np.all(np.isfinite(res.db[:, 2]))
    assert "no force component" in res.message


def test_linear_protocol_starts_from_the_linear_steady_state():
    # for the ELS the linear initial state is the steady state: T as from rest
    res = transmissibility(standard_system(1.0), eccentric_excitation(), [0.7, 1.3],
                           protocol="linear")
    lin = hslds.linear_transmissibility(standard_system(1.0), eccentric_excitation(),
                                        [0.7, 1.3])
    assert np.max(np.abs(res.db - lin.db)) < 0.01


# ----------------------------------------------------------------- bad input
@pytest.mark.parametrize("kwargs, name", [
    ({"omega": [1.0, -0.5]}, "omega"),
    ({"omega": []}, "omega"),
    ({"omega": [1.0, float("nan")]}, "omega"),
    ({"omega": [[1.0, 2.0]]}, "omega"),
    ({"excitation": np.array([0, 0, 0.01, 0, 0, 0])}, "excitation"),
    ({"system": "raft"}, "system"),
    ({"protocol": "up"}, "protocol"),
    ({"solver": "RK45"}, "solver"),
    ({"tolerance": 0.1}, "tolerance"),
    ({"tol_db": 0.0}, "tol_db"),
    ({"initial": np.zeros(12)}, "initial"),
    ({"progress": 3}, "progress"),
])
def test_bad_input_is_a_value_error_before_any_work(monkeypatch, kwargs, name):
    from hslds.solvers.timeint import _core

    def forbidden(*a, **k):
        raise AssertionError("integration started before validation")

    monkeypatch.setattr(_core, "run_sequences", forbidden)
    args = {"system": standard_system(), "excitation": eccentric_excitation(),
            "omega": [0.5, 1.0]}
    extra = {k: v for k, v in kwargs.items() if k not in args}
    args.update({k: v for k, v in kwargs.items() if k in args})
    with pytest.raises(ValueError, match=f"'{name}'"):
        transmissibility(args["system"], args["excitation"], args["omega"], **extra)


def test_interrupt_returns_the_computed_points():
    w = np.linspace(0.5, 2.0, 8)
    calls = []

    def progress(done, total):
        calls.append(done)
        if done >= 4:
            raise KeyboardInterrupt

    with pytest.raises(TransmissibilityInterrupted) as info:
        transmissibility(standard_system(0.9), eccentric_excitation(), w, chunk_size=4,
                         progress=progress)
    part = info.value.partial
    assert isinstance(part, TransmissibilityResult)
    assert np.all(np.isfinite(part.db[:4])) and np.all(np.isnan(part.db[4:]))
    assert part.statuses[4:] == ("not run",) * 4 and part.status == "interrupted"
    assert "not run" in part.message


# ----------------------------------------------------------------- result object
def test_result_exports():
    res = _T(0.667, omega=np.array([0.2, 0.334, 0.55, 1.0, 2.0]))
    ds = res.to_xarray()
    assert ds["T"].dims == ("omega", "direction") and ds["T"].attrs["units"] == "dB"
    assert ds["harmonics"].dims == ("omega", "order", "direction")
    assert ds.attrs["protocol"] == "rest" and "decay rate" in ds.attrs["transient_basis"]
    assert ds["transient_time"].values.min() > 200  # a few hundred time units (PHYSICS §3)
    html = res._repr_html_()
    assert html.startswith("<table>") and "converged" in html
    ax = res.plot()
    labels = [ln.get_label() for ln in ax.get_lines() if not ln.get_label().startswith("_")]
    assert labels == ["$T_x$", "$T_y$", "$T_z$"]
    # the non-periodic point at 0.55 is drawn as an open circle
    assert any(ln.get_marker() == "o" for ln in ax.get_lines())
    c = res.counters
    assert c["steps"] > 0 and c["rhs_evaluations"] >= 6 * c["steps"]
    assert re.search(r"\d+ of 5 points converged", res.message)
    assert "TransmissibilityResult(5 points" in repr(res)


@pytest.mark.parametrize("order, name", [(0, "DC"), (1, "Ω"), (3, "3Ω"), (0.5, "Ω/2"),
                                         (1.5, "3Ω/2"), (1 / 3, "Ω/3")])
def test_harmonic_names(order, name):
    assert harmonic_name(order) == name


def test_docs_example_runs():
    # docs/dynamics.md: every python block runs as written
    text = (Path(__file__).parent.parent / "docs" / "dynamics.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks
    ns = {}
    for b in blocks:
        exec(compile(b, "docs/dynamics.md", "exec"), ns)


def test_aliasing_check_flags_too_few_samples_and_not_the_default():
    # QZS at H_z = 1 near the 1/5 superharmonic resonance: the transmitted force has a
    # strong 5 Omega line (PHYSICS.md §3). 4 samples per period alias it; the default
    # sampling (>= 16 per period and 4x the highest natural frequency) resolves it.
    system, exc, w = standard_system(0.667, H_z=1.0), eccentric_excitation(), np.array([0.2])
    coarse = transmissibility(system, exc, w, samples_per_period=4, band_factor=0.0)
    assert coarse.run.samples_per_period[0] == 4
    assert coarse.aliasing_db[0] > 0.01
    assert "even and odd samples" in coarse.message
    # a periodic point its samples do not resolve is not reported as converged
    assert coarse.periodic[0] and coarse.statuses == ("under-resolved",)
    assert not coarse.converged[0] and coarse.status == "completed"
    assert any("under-resolved" in w for w in coarse.warnings)
    fine = transmissibility(system, exc, w)
    # resolved; its status is "beyond validity" (|u_z| 0.37 l_c there, beyond the
    # 0.23 l_c where the cubic law is within 5 % of the three-spring law), not a sampling flag
    assert fine.aliasing_db[0] < 1e-3 and fine.converged[0]
    assert fine.statuses == ("beyond validity",)
    assert "even and odd" not in fine.message
    assert abs(coarse.db[0, 1] - fine.db[0, 1]) > 0.01  # the aliased T is wrong


def test_si_system_labels_and_units_follow_the_system():
    # an SI system (the default units of hslds.System): rad/s on the plot and in the
    # Dataset, and the linear and nonlinear results overlay with the shared keywords
    from hslds.model import Isolator, PolynomialLaw, RigidBody, System

    body = RigidBody(1000.0, np.diag([200.0, 300.0, 400.0]))
    pos = [(0.5, 0.4, -0.1), (-0.5, 0.4, -0.1), (-0.5, -0.4, -0.1), (0.5, -0.4, -0.1)]
    law = PolynomialLaw((2.5e5, 0.0, 1e8))
    system = System(body, [Isolator(p, laws=(law,) * 3, damping=(800.0,) * 3) for p in pos])
    assert system.units.is_si
    exc = hslds.Excitation(force=(0.0, 0.0, 500.0))
    w = np.array([20.0, 40.0])
    T = transmissibility(system, exc, w, multistability="off")
    assert "rad/s" in T.plot().get_xlabel()
    assert T.to_xarray()["omega"].attrs["units"] == "rad/s"
    lin = hslds.linear_transmissibility(system, exc, w)
    ax = lin.plot()
    assert T.plot(ax=ax, directions=["z"]) is ax
    colours = {ln.get_color() for ln in ax.get_lines() if "T_z" in ln.get_label()}
    assert colours == {"C2"}  # one colour per direction, linear and nonlinear alike


def test_a_sweep_just_past_a_fold_settles_on_the_branch_that_exists():
    # paper raft, l_hat 0.667, vertical (Eq. 14), sweep up: the upper branch ends at the
    # HB fold 0.44703. At 0.4471 the carried state lingers near the vanished orbit for
    # hundreds of periods: after the default 16 windows it read +17.8 dB "not periodic".
    # The engine reruns such a point with more windows; the reference is SciPy's DOP853
    # (rtol 1e-10) from the same state (the sweep's state after its previous point) with
    # 256 windows allowed
    from hslds.solvers.timeint import ScipyReference

    raft = standard_system(l_hat=0.667)
    exc = vertical_excitation()
    g = np.linspace(0.05, 3.0, 118)
    g = np.r_[g[g < 0.44], 0.4471]
    res = hslds.transmissibility(raft, exc, g, protocol="sweep-up", multistability="off")
    assert res.statuses[-1] == "converged", res.message
    assert res.stats["rerun_with_more_windows"] >= 1 and "rerun with up to" in res.message
    ref = hslds.transmissibility(raft, exc, g[-1:], protocol="sweep-up",
                                 multistability="off", initial=res.run.y_end[-2],
                                 solver=ScipyReference(method="DOP853", rtol=1e-10),
                                 max_windows=256)
    assert ref.statuses[0] == "converged"
    assert abs(res.db[-1, 2] - ref.db[0, 2]) <= 0.01
    assert res.db[-1, 2] < -15  # the isolating branch
