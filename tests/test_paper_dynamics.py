"""Paper Figs. 6-13 (hslds.paper.figures.dynamics): data, drawing, claims.

The Fig. 6 onsets are checked against closed forms: the ELS crosses T_z = 0 at exactly
sqrt(2) (linear theory, any damping), the nearly linear l_hat = 0.8 and 0.9 close to
sqrt(2 k_lz) (PHYSICS.md §3), and the QZS jump frequency against PHYSICS.md §3's
protocol-dependent values.
"""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.figure import Figure

from hslds.model import hslds_coefficients
from hslds.paper import standard_system
from hslds.paper.figures import FIGURES, FigureResult
from hslds.paper.figures import dynamics as dyn

GRID6 = np.linspace(0.05, 3.0, 60)
COARSE = np.linspace(0.1, 3.0, 16)


#: the eccentric QZS raft (Fig. 7, H_z = 1) across its two hysteresis loops, folds near
#: 0.444, 0.579, 0.621, 0.685 and Neimark-Sacker points near 0.500, 0.622 (docs/harmonic.md)
GRID7 = np.linspace(0.40, 0.72, 17)


@pytest.fixture(scope="module")
def fig6():
    return dyn.fig06(omega=GRID6)


@pytest.fixture(scope="module")
def fig7_folds():
    return dyn.fig07(omega=GRID7, H_z=(1.0,))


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
    # PHYSICS.md §3 gives approximate values (from rest about 77 %, sweep down about 78 %,
    # sweep up about 68 %); they are not what the onsets are tuned to: the independent test
    # is the tight DOP853 reference (rtol 1e-10) from the same initial states, which must
    # cross 0 dB within +-5e-4 of each refined onset (issue: right to 5e-4 in Omega)
    pct = fig6.data["onset_percent"]
    for p, expected in dyn.QZS_ONSET_EXPECTED.items():
        assert abs(float(pct.sel(protocol=p, l_hat=0.667)) - expected) <= 1.0, p
    on = fig6.data["onset"]
    for p in ("rest", "sweep-up", "sweep-down"):
        assert int(fig6.data["reference_agrees"].sel(protocol=p, l_hat=0.667)) == 1, p
        ref_T = fig6.data["reference_T"].sel(protocol=p, l_hat=0.667).values
        assert ref_T[0] >= 0 > ref_T[1], p
        lo, hi = fig6.data["onset_bracket"].sel(protocol=p, l_hat=0.667).values
        assert 0 < hi - lo <= 1e-4, p  # both ends computed by the refinement solver
    # sweeping down stays on the upper branch longer, so its onset lies below the one from
    # rest; sweeping up it survives to the fold near 0.45
    assert (float(on.sel(protocol="sweep-down", l_hat=0.667))
            < float(on.sel(protocol="rest", l_hat=0.667)) - 0.005)
    assert (float(on.sel(protocol="rest", l_hat=0.667))
            < float(on.sel(protocol="sweep-up", l_hat=0.667)) - 0.05)
    claims = {c.id: c for c in fig6.claims}
    # the paper's 30.3 / 12.7 are about one point above sqrt(2 k_lz): ours agree with the
    # closed form, not the paper -> "differs", counted once (from rest, the paper's protocol)
    for lv in (0.8, 0.9):
        c = claims[f"fig06.onset_l{lv:g}.rest"]
        assert c.verdict == "differs" and c.counted and "refined (3 rounds)" in c.ours
        assert f"fig06.onset_l{lv:g}.sweep-up" not in claims  # no per-protocol copies
    assert claims["fig06.onset_protocol_independent"].verdict == "passed"
    assert claims["fig06.els_onset"].kind == "consistency check"
    assert claims["fig06.els_onset"].verdict == "passed"
    assert claims["fig06.order.rest"].verdict == "reproduced"
    # the sweeps are shown, not counted
    for p in ("sweep-up", "sweep-down"):
        assert not claims[f"fig06.onset_l0.667.{p}"].counted
        assert claims[f"fig06.qzs_onset_reference.{p}"].verdict == "passed"
    assert claims["fig06.onset_l0.667.sweep-up"].verdict == "differs"
    assert "PHYSICS.md" in claims["fig06.onset_l0.667.rest"].explanation
    assert "sweep-down" in claims["fig06.onset_l0.667.sweep-down"].protocol
    # Fig. 6's "subharmonic" explanation, from the harmonic content: every periodic point
    # is period 1, the power beyond the fundamental is at 3 Omega, 5 Omega, ...
    sub = claims["fig06.subharmonic_proportion"]
    assert sub.verdict == "differs" and "3Ω" in sub.ours


def test_fig06_claims_follow_the_stored_dataset(fig6, tmp_path):
    # the verdicts come from the Dataset alone: read back from .nc they are the same, and
    # a perturbed onset flips its verdict (no integration involved)
    import xarray as xr

    from hslds.paper.figures import FIGURE_SPECS

    path = fig6.save(tmp_path)["nc"]
    with xr.open_dataset(path, engine="h5netcdf") as back:
        back = back.load()
    again = FIGURE_SPECS[6].claims(back)
    assert [(c.id, c.verdict) for c in again] == [(c.id, c.verdict) for c in fig6.claims]
    bad = back.copy(deep=True)
    # QZS from rest 3 points higher: neither the paper's 76.8 % nor any expectation
    bad["onset"].loc[dict(protocol="rest", l_hat=0.667)] = 0.28
    bad["onset"].loc[dict(protocol="rest", l_hat=1.0)] = 1.5  # and the ELS off sqrt(2)
    flipped = {c.id: c.verdict for c in FIGURE_SPECS[6].claims(bad)}
    assert flipped["fig06.onset_l0.667.rest"] == "not reproduced"
    assert flipped["fig06.els_onset"] == "failed"
    # the order claim breaks when the l = 0.9 onset moves above the ELS's
    bad["onset"].loc[dict(protocol="rest", l_hat=0.9)] = 1.6
    assert {c.id: c.verdict for c in FIGURE_SPECS[6].claims(bad)}[
        "fig06.order.rest"] == "not reproduced"
    # drawing from the stored Dataset works too
    assert isinstance(FIGURE_SPECS[6].draw(back), Figure)


def test_fig06_result_contract(fig6, tmp_path):
    assert isinstance(fig6, FigureResult) and fig6.number == 6
    assert isinstance(fig6.figure, Figure)
    assert fig6.caption.startswith("Force transmission rate T_z")
    d = fig6.data
    assert d["T"].attrs["units"] == "dB" and d["onset_percent"].attrs["units"] == "%"
    assert float(d["paper_onset_percent"].sel(l_hat=0.667)) == 76.8
    for key in ("parameters", "protocol", "solver", "tol_db", "solver_counters",
                "refinement_solver", "reference_solver", "assumptions"):
        assert key in d.attrs
    assert d.attrs["refinement_solver"]["relax_transient"] is False
    assert d.attrs["solver_counters"]["rhs_evaluations"] > 0
    # the paper's caption: xi = 0.06 and Eq. (14) f_z = 0.01; read from the system used
    assert d.attrs["parameters"]["xi"] == pytest.approx(0.06, rel=1e-12)
    assert d.attrs["parameters"]["excitation"].endswith("f_z = 0.01")
    for c in fig6.claims:
        assert c.tolerance and c.fails_if and c.model and c.setting, c.id
    paths = fig6.save(tmp_path)
    assert {"png", "csv", "nc", "json"} <= set(paths)
    assert paths["png"].stat().st_size > 10_000


def test_provenance_reads_the_damping_of_the_system():
    # not a copied 0.06: a system built with another xi reports that xi
    assert dyn._damping_ratio(standard_system(xi=0.03)) == pytest.approx(0.03, rel=1e-12)
    assert dyn._damping_ratio(standard_system(xi=0.06)) == pytest.approx(0.06, rel=1e-12)


@pytest.mark.parametrize("n", range(7, 14))
def test_eccentric_figures_follow_the_contract(n):
    res = FIGURES[n](omega=COARSE, harmonic_balance=False)
    assert isinstance(res, FigureResult) and res.number == n
    assert isinstance(res.figure, Figure)
    assert len(res.figure.axes) == (2 if n in (10, 11) else 3)
    d = res.data
    assert d["T"].dims == ("protocol", "curve", "omega", "direction")
    assert list(d["protocol"].values) == ["rest", "sweep-up", "sweep-down"]
    assert d.sizes["curve"] == (4 if n in (10, 11) else 3)
    assert d.attrs["protocol"] == "rest" and d.attrs["tol_db"] == 0.01
    assert d["mode_frequency"].dims == ("curve", "mode")
    # the paper's captions: xi = 0.06 ("otherwise standard conditions")
    assert d.attrs["parameters"]["xi"] == pytest.approx(0.06, rel=1e-12)
    # settling before the earliest reportable window (transient + one window) covers
    # ln(1/delta)/rate >= 6.77/0.030 = 226 time units (PHYSICS.md §3: a few hundred)
    assert np.all(d["transient_time"] + d["window_time"] > 225)
    assert res.claims
    assert all(c.protocol.startswith("protocol rest") for c in res.claims)
    assert all(c.tolerance and c.fails_if and c.model for c in res.claims)
    assert any(c.id.endswith("protocol_envelope") for c in res.claims)


# Verdicts on the 16-point grid, each for a reason independent of the code under test:
# - Hz_little_effect_Tz: z decouples from x, y to first order (Eq. 11: the a_z coupling
#   moves only the lateral/rotational block), so T_z barely changes with H_z;
# - Hz_high_frequency: x_ELS ~ F_x (1 + a_z^2 / a_x^2) (PHYSICS.md §2, Eq. 7): the mass-line
#   level rises with a_z, i.e. with H_z;
# - secondary_peaks (whole Omega range): for l_hat = 0.8, 0.9 the alpha-dominated y-alpha
#   mode (about 1.35 and 1.68, hslds.modes) couples into T_y through a_z, so a second T_y
#   peak appears for H_z > 0 and grows with it; a 16-point grid cannot resolve the QZS
#   superharmonic peaks of Fig. 7 a few hundredths wide, and the grid's QZS T_y peaks then
#   do not grow monotonically with H_z, so Fig. 7's claim comes out "not reproduced" here;
# - Dr_little_effect: the D_r layout changes only the y-alpha/pitch block; T_x, T_z stay.
COARSE_VERDICTS = {
    7: {"fig07.Hz_little_effect_Tz": "reproduced", "fig07.Hz_high_frequency": "reproduced",
        "fig07.secondary_peaks": "not reproduced"},
    8: {"fig08.Hz_little_effect_Tz": "reproduced", "fig08.Hz_high_frequency": "reproduced",
        "fig08.secondary_peaks": "reproduced"},
    9: {"fig09.Hz_little_effect_Tz": "reproduced", "fig09.Hz_high_frequency": "reproduced",
        "fig09.secondary_peaks": "reproduced"},
    12: {"fig12.Dr_little_effect_Tx": "reproduced", "fig12.Dr_little_effect_Tz": "reproduced"},
    13: {"fig13.Dr_little_effect_Tx": "reproduced", "fig13.Dr_little_effect_Tz": "reproduced"},
}


@pytest.mark.parametrize("n", sorted(COARSE_VERDICTS))
def test_eccentric_figure_verdicts_on_a_coarse_grid(n):
    claims = {c.id: c for c in FIGURES[n](omega=COARSE, harmonic_balance=False).claims}
    for cid, verdict in COARSE_VERDICTS[n].items():
        assert claims[cid].verdict == verdict, (cid, claims[cid].ours)


def test_study_claims_follow_the_stored_dataset(tmp_path):
    # Fig. 13 from a stored .nc: same verdicts; a sweep-up value lifted 5 dB above the
    # from-rest curve makes the envelope check fail and say where; a T_y curve shifted by
    # 3 dB makes "D_r has little effect on T_y" fail; no integration involved
    import xarray as xr

    from hslds.paper.figures import FIGURE_SPECS

    res = dyn.fig13(omega=COARSE, harmonic_balance=False)
    with xr.open_dataset(res.save(tmp_path)["nc"], engine="h5netcdf") as back:
        back = back.load()
    claims = FIGURE_SPECS[13].claims(back)
    assert [(c.id, c.verdict) for c in claims] == [(c.id, c.verdict) for c in res.claims]
    by = {c.id: c for c in claims}
    assert by["fig13.protocol_envelope"].verdict == "passed"
    assert by["fig13.Dr_little_effect_Tx"].verdict == "reproduced"
    bad = back.copy(deep=True)
    i = int(np.argmin(np.abs(COARSE - 1.0)))
    bad["T"][1, 0, i, 2] += 5.0  # sweep-up, D_r = 0.25, Omega ~ 1, T_z
    bad["T"].loc[dict(protocol="rest", curve=0.75, direction="x")] += 3.0
    by = {c.id: c for c in FIGURE_SPECS[13].claims(bad)}
    env = by["fig13.protocol_envelope"]
    assert env.verdict == "failed" and "sweep up +5.0 dB" in env.ours
    assert f"{COARSE[i]:.3g}" in env.ours
    assert by["fig13.Dr_little_effect_Tx"].verdict == "not reproduced"


def test_envelope_names_the_qzs_sweep_up_excess(fig7_folds):
    # issue: the eccentric QZS sweep up peaks well above the from-rest curve
    c = {c.id: c for c in fig7_folds.claims}["fig07.protocol_envelope"]
    assert c.verdict == "failed" and "sweep up" in c.ours
    assert float(c.difference.split()[1]) > 5.0  # "max +14.8 dB"


def test_non_paper_parameters_are_labelled_extrapolated():
    res = dyn.fig07(omega=COARSE, l_hat=0.7, harmonic_balance=False)
    ids = {c.id for c in res.claims}
    assert "fig07.secondary_peaks" not in ids
    c = next(c for c in res.claims if c.id == "fig07.secondary_peaks.extrapolated")
    assert c.statement.startswith("[extrapolated (not the paper's parameters)")


# ---------------------------------------------------------------- verdict helpers (stubs)
def _stub(omega, db_x, periodic=None, failed=None, period=None):
    omega = np.asarray(omega, dtype=float)
    db = np.zeros((omega.size, 3))
    db[:, 0] = db_x
    periodic = np.ones(omega.size, bool) if periodic is None else np.asarray(periodic)
    failed = np.zeros(omega.size, bool) if failed is None else np.asarray(failed)
    period = np.where(periodic, 1, 0) if period is None else np.asarray(period)
    return SimpleNamespace(omega=omega, db=db, periodic=periodic, failed=failed,
                           period=period, protocol="rest")


def test_verdict_rule():
    # reproduced: within the paper's tolerance; differs: off the paper, on the expectation
    assert dyn._verdict(30.4, 30.3, 0.5, 29.3, 0.5)[0] == "reproduced"
    assert dyn._verdict(29.3, 30.3, 0.5, 29.29, 0.5)[0] == "differs"
    # a bug giving 20 % is neither
    assert dyn._verdict(20.0, 30.3, 0.5, 29.29, 0.5)[0] == "not reproduced"
    # NaN is undetermined, never "differs"
    v, note = dyn._verdict(float("nan"), 30.3, 0.5, 29.29, 0.5)
    assert v == "not reproduced" and "undetermined" in note
    assert dyn._verdict(1.5, math.sqrt(2), 1e-3)[0] == "not reproduced"


def test_peak_search_skips_failed_and_non_periodic_points():
    w = np.linspace(0.1, 0.6, 11)
    y = -10.0 + 0 * w
    y[3] = np.nan                         # failed point: not a 1000 dB peak
    failed = np.zeros(w.size, bool)
    failed[3] = True
    periodic = ~failed
    y[7] = 5.0                            # a "peak" at a non-periodic point: excluded
    periodic[7] = False
    res = _stub(w, y, periodic=periodic, failed=failed)
    pw, _, _, _, excluded = dyn._peaks(res, 0, 0.1, 0.6, prominence=1.0)
    assert pw.size == 0 and excluded == 2
    prom, excl = dyn._secondary_prominence(res, 0, 0.1, 0.6)
    assert prom == 0.0 and excl == 2
    # the same curve with the point periodic: one real peak of 15 dB prominence
    periodic[7] = True
    pw, _, pp, _, excluded = dyn._peaks(_stub(w, y, periodic=periodic, failed=failed), 0,
                                        0.1, 0.6, prominence=1.0)
    assert pw.tolist() == [w[7]] and pp[0] == pytest.approx(15.0) and excluded == 1


def test_little_effect_without_common_data_is_undetermined():
    w = np.linspace(0.1, 1.0, 5)
    a = _stub(w, np.zeros(5), periodic=np.zeros(5, bool))
    b = _stub(w, np.zeros(5))
    stats = [dyn._diff_stats(a, b, 0)]
    assert stats[0][3] == 0 and all(math.isnan(v) for v in stats[0][:3])
    v, text = dyn._little_effect(stats)
    assert v == "not reproduced" and "no finite data" in text
    # a finite comparison next to a NaN one must not hide it (no Python max over NaN)
    c = _stub(w, np.full(5, 3.0))
    v, _ = dyn._little_effect([dyn._diff_stats(b, b, 0), stats[0]])
    assert v == "not reproduced"
    assert dyn._little_effect([dyn._diff_stats(c, b, 0)])[0] == "not reproduced"
    assert dyn._little_effect([dyn._diff_stats(b, b, 0)])[0] == "reproduced"


def test_harmonic_verdict_needs_a_closed_period_one_map():
    # (direction, Omega, prominence, name, dominant order, period)
    sup = [(0, 1 / 3, 7.0, "3Ω", 3.0, 1), (1, 0.2, 6.0, "5Ω", 5.0, 1)]
    assert dyn._harmonic_verdict(sup, [1.0])[0] == "differs"
    # one peak whose stroboscopic map closes only with period 2: undetermined
    v, why = dyn._harmonic_verdict([sup[0], (1, 0.2, 6.0, "5Ω", 5.0, 2)], [1.0])
    assert v == "not reproduced" and "undetermined" in why
    # odd superharmonic but k Omega far from every lateral mode
    assert dyn._harmonic_verdict(sup, [1.6])[0] == "not reproduced"
    assert dyn._harmonic_verdict([(0, 0.8, 3.0, "Ω/2", 0.5, 2)])[0] == "reproduced"
    assert dyn._harmonic_verdict([])[0] == "not reproduced"


def test_onset_without_crossing_says_so():
    # above sqrt(2) the ELS isolates everywhere: no crossing, status "failed", NaN onset
    from hslds.analysis.onset import onset_frequency
    from hslds.paper import vertical_excitation

    sys_, exc = standard_system(l_hat=1.0), vertical_excitation()
    w = np.linspace(1.6, 3.0, 4)
    import hslds

    res = hslds.transmissibility(sys_, exc, w)
    o = onset_frequency(sys_, exc, res)
    assert math.isnan(o.onset) and o.status == "failed" and not o.success
    on, br, ev, status = dyn.onset_frequency(sys_, exc, res)  # the old 4-tuple alias
    assert math.isnan(on) and ev == w.size and status == "no crossing on the grid"
    with pytest.raises(ValueError, match="direction"):
        onset_frequency(sys_, exc, res, direction="w")


def test_fig06_sweep_onsets_sit_at_the_harmonic_balance_folds(fig6):
    # PHYSICS.md §3: the jumps of a slow sweep sit at the folds. A second method: the folds
    # of the HB branch. Just past a fold the sweep's state lingers near the vanished orbit;
    # with too few windows such points read T >= 0 and the onset landed 5.7e-4 past the
    # upper fold (0.447605 against 0.44703)
    import hslds
    from hslds.paper import vertical_excitation

    hb = hslds.harmonic_balance(standard_system(l_hat=0.667), vertical_excitation(),
                                (0.3, 0.5))
    folds = sorted(b.omega for b in hb.bifurcations if b.kind == "fold")
    assert len(folds) == 2, hb.describe_bifurcations()
    on = fig6.data["onset"]
    assert abs(float(on.sel(protocol="sweep-up", l_hat=0.667)) - folds[1]) <= 1e-4
    assert abs(float(on.sel(protocol="sweep-down", l_hat=0.667)) - folds[0]) <= 1e-4


def test_onset_recomputes_both_bracket_ends_with_the_refinement_solver():
    # a grid result made by a deliberately crude solver (RK4, 8 steps per period): the
    # onset of the ELS must still come out at sqrt(2), because every T it rests on is
    # recomputed with the refinement solver
    import hslds
    from hslds.analysis.onset import onset_frequency
    from hslds.paper import vertical_excitation
    from hslds.solvers.timeint import RK4

    sys_, exc = standard_system(l_hat=1.0), vertical_excitation()
    w = np.linspace(1.2, 1.6, 5)
    crude = hslds.transmissibility(sys_, exc, w, solver=RK4(steps_per_period=8), tol_db=0.1)
    o = onset_frequency(sys_, exc, crude)
    assert o.status == "converged" and o.rounds == 3
    assert abs(o.onset - math.sqrt(2)) <= 1e-4
    assert o.bracket[0] <= math.sqrt(2) <= o.bracket[1] + 1e-5
    assert o.omega_evaluated.size == o.evaluations == w.size + 3 * 12
    ds = o.to_xarray()
    assert ds.attrs["status"] == "converged" and ds["T"].attrs["units"] == "dB"


def test_fig07_marks_non_periodic_points():
    w = np.array([0.3, 0.45, 0.55, 0.58, 0.9, 2.0])
    res = dyn.fig07(omega=w, harmonic_balance=False)
    assert int(res.data["periodic"].sel(protocol="rest", curve=1.0).sum()) < w.size
    ax = res.figure.axes[0]
    hollow = [ln for ln in ax.get_lines() if ln.get_marker() == "o"
              and ln.get_markerfacecolor() in ("white", (1.0, 1.0, 1.0, 1.0))]
    assert hollow
    assert "non-periodic" in res.metadata["non_periodic"]


def test_fig10_and_fig11_claims():
    # Fig. 10: no effect of l_hat at H_z = 0 (exact: x, y decouple); Fig. 11: the QZS
    # secondary peaks are superharmonic (3 Omega, 5 Omega, ...), not subharmonic; ELS
    # T_x has one merged peak, T_y two (PHYSICS.md §3)
    c10 = {c.id: c for c in dyn.fig10(omega=COARSE, harmonic_balance=False).claims}
    assert c10["fig10.no_effect_of_l"].verdict == "passed"  # an identity: a check
    assert c10["fig10.no_effect_of_l"].kind == "consistency check"
    c11 = {c.id: c for c in dyn.fig11(harmonic_balance=False).claims}
    assert c11["fig11.qzs_secondary_peaks"].verdict == "reproduced"
    # superharmonic with a closed period-1 map at every peak, k Omega at the x/y modes:
    # the paper's "subharmonic" differs for PHYSICS.md §3's reason
    assert c11["fig11.qzs_subharmonic"].verdict == "differs"
    assert "3Ω" in c11["fig11.qzs_subharmonic"].ours
    assert "period 1" in c11["fig11.qzs_subharmonic"].ours
    # one merged T_x peak between the x-beta modes (hslds.modes: 0.966, 1.036)
    assert c11["fig11.els_two_peaks_Tx"].verdict == "differs"
    assert "0.966, 1.036" in c11["fig11.els_two_peaks_Tx"].explanation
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


# ---------------------------------------------------------------- harmonic balance overlays
def _hb_claims(res):
    return {c.id: c for c in res.claims if ".hb_" in c.id}


def test_fig06_sweep_jumps_sit_at_the_hb_folds(fig6):
    # two independent methods: the sweeps of time integration (each point from the
    # previous one's state) jump between the grid points that bracket the folds the
    # continuation locates (the vertical QZS raft: 0.447 and 0.312, docs/harmonic.md)
    d = fig6.data
    assert d["hb_status"].sel(l_hat=0.667).item() in ("converged", "completed")
    kinds = list(d["hb_bifurcation_kind"].sel(l_hat=0.667).values)
    folds = d["hb_bifurcation_omega"].sel(l_hat=0.667).values[
        np.array(kinds) == "fold"]
    c = _hb_claims(fig6)
    for p, fold in (("sweep-up", 0.447), ("sweep-down", 0.312)):
        claim = c[f"fig06.hb_jumps_at_folds.{p}"]
        assert claim.kind == "consistency check" and claim.verdict == "passed", claim.ours
        assert "inside the step" in claim.ours and claim.tolerance and claim.fails_if
        assert np.min(np.abs(folds - fold)) < 2e-3
    # the ELS and the nearly linear rafts: stable everywhere, no fold
    for lv in (0.8, 0.9, 1.0):
        assert np.all(d["hb_stable"].sel(l_hat=lv).values != 0)
        assert "fold" not in list(d["hb_bifurcation_kind"].sel(l_hat=lv).values)
    assert c["fig06.hb_nonperiodic_windows"].verdict == "passed"


def test_hb_checks_on_the_eccentric_qzs_raft(fig7_folds):
    d = fig7_folds.data
    assert d["hb_T"].dims == ("curve", "hb_point", "direction")
    assert d["hb_T"].attrs["units"] == "dB"
    c = _hb_claims(fig7_folds)
    for p in ("sweep-up", "sweep-down"):
        claim = c[f"fig07.hb_jumps_at_folds.{p}"]
        # both loops: two jumps per sweep, each bracketing its fold
        assert claim.verdict == "passed" and claim.ours.count("inside the step") == 2, \
            claim.ours
    npc = c["fig07.hb_nonperiodic_windows"]
    assert npc.verdict == "passed", npc.ours
    # between the Neimark-Sacker points the branch has no stable orbit there, and where a
    # stable orbit coexists with a non-periodic point, time integration started on it
    # stays on it (checked in the compute step: np_verify_*)
    assert "no stable HB orbit" in npc.ours and "stays on it" in npc.ours
    rows = d["np_n_stable"].values > 0
    assert np.any(rows) and np.any(d["np_n_stable"].values == 0)
    assert np.all(d["np_verify_periodic"].values[rows] >= 0)
    # the overlay: TI points as dots, the branch stable solid and unstable dashed
    ax = fig7_folds.figure.axes[2]
    styles = {ln.get_linestyle() for ln in ax.get_lines() if len(ln.get_xdata()) > 1}
    assert {"-", "--"} <= styles
    assert any(ln.get_marker() == "s" for ln in ax.get_lines())  # folds marked


def test_hb_claims_follow_the_stored_dataset(fig7_folds, tmp_path):
    # from a stored .nc: the same verdicts; a fold moved away from the jumps, a stable
    # orbit that time integration leaves, HB not computed: each flips its check
    import xarray as xr

    from hslds.paper.figures import FIGURE_SPECS

    with xr.open_dataset(fig7_folds.save(tmp_path)["nc"], engine="h5netcdf") as back:
        back = back.load()
    again = _hb_claims(FIGURE_SPECS[7].from_dataset(back))
    assert {k: v.verdict for k, v in again.items()} == {
        k: v.verdict for k, v in _hb_claims(fig7_folds).items()}
    bad = back.copy(deep=True)
    kinds = bad["hb_bifurcation_kind"].values[0]
    w = bad["hb_bifurcation_omega"].values
    w[0, kinds == "fold"] = 0.405  # every fold far below the sweep-up jumps (0.56-0.70)
    bad["hb_bifurcation_omega"].values[:] = w
    c = _hb_claims(FIGURE_SPECS[7].from_dataset(bad))
    assert c["fig07.hb_jumps_at_folds.sweep-up"].verdict == "failed"
    assert "spacings" in c["fig07.hb_jumps_at_folds.sweep-up"].ours
    bad = back.copy(deep=True)
    r = int(np.flatnonzero((bad["np_n_stable"].values > 0)
                           & (bad["np_hb_mu"].values < 0.9))[0])
    bad["np_verify_T"].values[r] += 3.0  # time integration drifts off the stable orbit
    c = _hb_claims(FIGURE_SPECS[7].from_dataset(bad))
    assert c["fig07.hb_nonperiodic_windows"].verdict == "failed"
    assert "NOT CONSISTENT" in c["fig07.hb_nonperiodic_windows"].ours
    bad = back.copy(deep=True)
    bad["hb_status"] = ("curve", np.array(["not computed"]))
    bad["hb_message"] = ("curve", np.array(["RuntimeError: no convergence"]))
    c = _hb_claims(FIGURE_SPECS[7].from_dataset(bad))
    assert all(v.verdict == "not computed" for v in c.values())
    assert "no convergence" in c["fig07.hb_jumps_at_folds.sweep-up"].ours
    assert isinstance(FIGURE_SPECS[7].draw(bad), Figure)


def test_hb_failure_is_reported_not_dropped(monkeypatch):
    # a continuation that raises: the figure is still made, its HB variables say "not
    # computed" with the reason, and the checks say so (verdict "not computed")
    import hslds.analysis.frf as frf

    def broken(*args, **kwargs):
        raise RuntimeError("corrector did not converge at the first point")

    monkeypatch.setattr(frf, "harmonic_balance", broken)
    dyn.clear_cache()
    res = dyn.fig07(omega=np.array([0.5, 0.56, 0.6]), H_z=(1.0,))
    dyn.clear_cache()
    assert res.data["hb_status"].values.tolist() == ["not computed"]
    assert "corrector did not converge" in str(res.data["hb_message"].values[0])
    c = _hb_claims(res)
    assert c["fig07.hb_nonperiodic_windows"].verdict == "not computed"
    assert "HB not computed" in c["fig07.hb_nonperiodic_windows"].ours
    assert c["fig07.hb_jumps_at_folds.sweep-up"].verdict == "not computed"



def test_hb_branches_are_shared_between_processes(tmp_path, monkeypatch):
    # the reproduce workers compute each case's branch once: another process with the
    # same SHARED_DIR reads the first one's pickle instead of continuing again
    import subprocess
    import sys

    from hslds.paper.figures import _hb

    monkeypatch.setattr(_hb, "SHARED_DIR", str(tmp_path))
    calls = []
    key = (0.667, 1.0, 0.5, "eccentric", 3.0, 0.05, (0.5,))
    first = _hb._shared(key, lambda: calls.append(1) or {"branch": [1.0, 2.0]})
    code = ("import sys; from hslds.paper.figures import _hb; _hb.SHARED_DIR = sys.argv[1]\n"
            "def never():\n    raise AssertionError('recomputed')\n"
            f"print(_hb._shared({key!r}, never))")
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == repr(first) and calls == [1]
    monkeypatch.setattr(_hb, "SHARED_DIR", None)
    assert _hb._shared(key, lambda: "recomputed") == "recomputed"  # no directory: no sharing
