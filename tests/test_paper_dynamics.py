"""Paper Figs. 6-13 (hslds.paper.figures.dynamics): data, drawing, claims.

The Fig. 6 onsets are checked against closed forms: the ELS crosses T_z = 0 at exactly
sqrt(2) (linear theory, any damping), the nearly linear l_hat = 0.8 and 0.9 close to
sqrt(2 k_lz) (PHYSICS.md §3), and the QZS jump frequency against PHYSICS.md §3's
protocol-dependent values.
"""

import math

import numpy as np
import pytest
from matplotlib.figure import Figure

from hslds.model import hslds_coefficients
from hslds.paper.figures import FIGURES, VERDICTS, FigureResult
from hslds.paper.figures import dynamics as dyn

GRID6 = np.linspace(0.05, 3.0, 60)
COARSE = np.linspace(0.1, 3.0, 16)


@pytest.fixture(scope="module")
def fig6():
    return dyn.fig06(omega=GRID6)


def test_fig06_onsets_match_the_closed_forms(fig6):
    on = fig6.data["onset"]
    for p in ("rest", "sweep-up", "sweep-down"):
        # ELS: sqrt(2) to 1e-4
        assert abs(float(on.sel(protocol=p, l_hat=1.0)) - math.sqrt(2)) <= 1e-4, p
        # nearly linear: within 0.5 % of sqrt(2 k_lz)
        for lv in (0.8, 0.9):
            k_lz, _ = hslds_coefficients(lv)
            assert float(on.sel(protocol=p, l_hat=lv)) == pytest.approx(
                math.sqrt(2 * k_lz), rel=5e-3), (p, lv)


def test_fig06_qzs_onset_depends_on_the_protocol(fig6):
    # PHYSICS.md §3: from rest about 77 %, sweep down about 78 %, sweep up about 68 %
    pct = fig6.data["onset_percent"]
    for p, expected in (("rest", 77.0), ("sweep-down", 78.0), ("sweep-up", 68.0)):
        assert abs(float(pct.sel(protocol=p, l_hat=0.667)) - expected) <= 1.5, p
    # the paper's 30.3 / 12.7 are about one point above sqrt(2 k_lz): "differs"
    claims = {c.id: c for c in fig6.claims}
    assert claims["fig06.onset_l0.8.rest"].verdict == "differs"
    assert claims["fig06.onset_l0.9.sweep-up"].verdict == "differs"
    assert claims["fig06.els_onset.rest"].verdict == "reproduced"
    assert claims["fig06.order.rest"].verdict == "reproduced"
    assert "PHYSICS.md" in claims["fig06.onset_l0.667.rest"].explanation
    assert "sweep-down" in claims["fig06.onset_l0.667.sweep-down"].protocol


def test_fig06_result_contract(fig6, tmp_path):
    assert isinstance(fig6, FigureResult) and fig6.number == 6
    assert isinstance(fig6.figure, Figure)
    assert fig6.caption.startswith("Force transmission rate T_z")
    d = fig6.data
    assert d["T_z"].attrs["units"] == "dB" and d["onset_percent"].attrs["units"] == "%"
    assert float(d["paper_onset_percent"].sel(l_hat=0.667)) == 76.8
    for key in ("parameters", "protocol", "solver", "tol_db", "solver_counters"):
        assert key in d.attrs
    assert d.attrs["solver_counters"]["rhs_evaluations"] > 0
    assert all(c.verdict in VERDICTS for c in fig6.claims)
    paths = fig6.save(tmp_path)
    assert {"png", "csv", "nc", "json"} <= set(paths)
    assert paths["png"].stat().st_size > 10_000


@pytest.mark.parametrize("n", range(7, 14))
def test_eccentric_figures_follow_the_contract(n):
    res = FIGURES[n](omega=COARSE)
    assert isinstance(res, FigureResult) and res.number == n
    assert isinstance(res.figure, Figure)
    assert len(res.figure.axes) == (2 if n in (10, 11) else 3)
    d = res.data
    assert d["T"].dims == ("curve", "omega", "direction")
    assert d.sizes["curve"] == (4 if n in (10, 11) else 3)
    assert d.attrs["protocol"] == "rest" and d.attrs["tol_db"] == 0.01
    assert d.attrs["parameters"]["xi"] == 0.06
    assert np.all(d["transient_time"] > 200)
    assert res.claims and all(c.verdict in VERDICTS for c in res.claims)
    assert all(c.protocol.startswith("protocol rest") for c in res.claims)


def test_fig07_marks_non_periodic_points():
    w = np.array([0.3, 0.45, 0.55, 0.58, 0.9, 2.0])
    res = dyn.fig07(omega=w)
    assert int(res.data["periodic"].sel(curve=1.0).sum()) < w.size
    ax = res.figure.axes[0]
    hollow = [ln for ln in ax.get_lines() if ln.get_marker() == "o"
              and ln.get_markerfacecolor() in ("white", (1.0, 1.0, 1.0, 1.0))]
    assert hollow
    assert "non-periodic" in res.metadata["non_periodic"]


def test_fig10_and_fig11_claims():
    # Fig. 10: no effect of l_hat at H_z = 0 (exact: x, y decouple); Fig. 11: the QZS
    # secondary peaks are superharmonic (3 Omega, 5 Omega, ...), not subharmonic; ELS
    # T_x has one merged peak, T_y two (PHYSICS.md §3)
    c10 = {c.id: c for c in dyn.fig10(omega=COARSE).claims}
    assert c10["fig10.no_effect_of_l"].verdict == "reproduced"
    c11 = {c.id: c for c in dyn.fig11().claims}
    assert c11["fig11.qzs_secondary_peaks"].verdict == "reproduced"
    assert c11["fig11.qzs_subharmonic"].verdict == "not reproduced"
    assert "3Ω" in c11["fig11.qzs_subharmonic"].ours
    assert c11["fig11.els_two_peaks_Tx"].verdict == "not reproduced"
    assert c11["fig11.els_two_peaks_Ty"].verdict == "reproduced"


def test_default_grid_resolves_the_superharmonics():
    g = dyn.default_grid()
    assert g.min() == 0.05 and g.max() == 3.0 and np.all(np.diff(g) > 0)
    # the k-th superharmonic of a mode with damping ratio 0.03 has a half-power width of
    # 0.06 / k in Omega: the grid must sample it at least twice per half-width
    for k in (3, 5, 7):
        near = g[np.abs(g - 1 / k) < 0.1 / k]
        assert near.size >= 8 and np.max(np.diff(near)) <= 0.03 / k


@pytest.mark.parametrize("call, name", [
    (lambda: dyn.fig07(H_z=[]), "H_z"),
    (lambda: dyn.fig06(l_hat=(0.8, 0.9)), "l_hat"),
    (lambda: dyn.fig12(protocol="up"), "protocol"),
    (lambda: dyn.fig09(omega=[0.5, -1.0]), "omega"),
])
def test_bad_figure_arguments(call, name):
    with pytest.raises(ValueError, match=f"'{name}'"):
        call()
