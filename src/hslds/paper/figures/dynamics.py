"""Paper Figs. 6-13: force transmissibility of the raft by steady-state time integration.

Each ``figNN`` computes the curves of the paper's figure with
:func:`hslds.transmissibility` (paper Eq. 11-15), draws them, and checks the paper's
statements about the figure as :class:`~hslds.paper.figures.Claim` objects.

Choices the paper leaves open (PHYSICS.md §3), all arguments:

* frequency grid: Omega in [0.05, 3] (118 uniform points) refined near the odd
  superharmonic resonances Omega = omega_lat / k, k = 3, 5, 7, of the lateral modes;
* H_z in {0, 0.5, 1} and D_r in {0.25, 0.5, 0.75};
* "QZS" is l_hat = 0.667 (k_lz = 0.0015), as in the paper's figures;
* protocol "rest" (every point from rest, like the paper's ode45 runs) unless given.

Non-periodic points are drawn as open circles with a bar spanning their spread of T
between RMS windows.
"""

from __future__ import annotations

import math
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ...analysis.transmissibility import TransmissibilityResult, transmissibility
from ...model import hslds_coefficients
from ...plotting import style_context
from ...solvers.timeint import DormandPrince, SteadyStateSettings
from ..raft import eccentric_excitation, standard_system, vertical_excitation
from ._base import Claim, FigureResult

__all__ = ["fig06", "fig07", "fig08", "fig09", "fig10", "fig11", "fig12", "fig13",
           "default_grid", "onset_frequency", "clear_cache",
           "DEFAULT_H_Z", "DEFAULT_D_R", "L_QZS", "L_VALUES", "PAPER_ONSET_PERCENT"]

#: installation heights of Figs. 7-9 (not listed in the paper; PHYSICS.md §3)
DEFAULT_H_Z = (0.0, 0.5, 1.0)
#: middle-isolator distance ratios of Figs. 12-13 (not listed; PHYSICS.md §3)
DEFAULT_D_R = (0.25, 0.5, 0.75)
#: the paper's "QZS" compression factor in Figs. 6-13 (k_lz = 0.0015)
L_QZS = 0.667
#: the four compression factors of Figs. 6, 10, 11
L_VALUES = (0.667, 0.8, 0.9, 1.0)
#: paper text after Eq. (15): (Omega_4 - Omega_i) / Omega_4 for l = 0.667, 0.8, 0.9
PAPER_ONSET_PERCENT = {0.667: 76.8, 0.8: 30.3, 0.9: 12.7}
#: PHYSICS.md §3: the QZS jump onset by protocol [%] ("about"), and its tolerance [points]
QZS_ONSET_EXPECTED = {"rest": 77.0, "sweep-down": 78.0, "sweep-up": 68.0}
QZS_ONSET_TOL = 1.0
#: tolerance [points] of an onset percentage to the paper's and to sqrt(2 k_lz)
PAPER_ONSET_TOL = 0.5
LINEAR_ONSET_TOL = 0.5
#: relative widening of the x-beta mode pair within which one merged ELS T_x peak counts
#: as PHYSICS.md §3's "the two modes merge into one peak"
MODE_PEAK_TOL = 0.05
ONSET_PROTOCOLS = ("rest", "sweep-up", "sweep-down")
_DIRS = ("x", "y", "z")
LHAT = r"$\hat{l}$"  # mathtext: the combining hat of "l̂" renders misplaced

_CAPTIONS = {
    6: "Force transmission rate T_z obtained in the z direction for an HSLDS-FRVIS as a "
       "function of the dimensionless excitation frequency Omega under various values of "
       "l_hat with a dimensionless damping ratio xi = 0.06.",
    7: "Force transmission rates T_x, T_y, and T_z obtained for an HSLDS-FRVIS in the x, y, "
       "and z directions, respectively, as functions of Omega under various values of H_z "
       "with l_hat = 0.667 and otherwise standard conditions: (a) T_x; (b) T_y; (c) T_z.",
    8: "Force transmission rates obtained for an HSLDS-FRVIS as functions of Omega under "
       "various values of H_z with l_hat = 0.8 and otherwise standard conditions: (a) T_x; "
       "(b) T_y; (c) T_z.",
    9: "Force transmission rates obtained for an HSLDS-FRVIS as functions of Omega under "
       "various values of H_z with l_hat = 0.9 and otherwise standard conditions: (a) T_x; "
       "(b) T_y; (c) T_z.",
    10: "Force transmission rates obtained for an HSLDS-FRVIS as functions of Omega under "
        "various values of l_hat with H_z = 0 and otherwise standard conditions: (a) T_x; "
        "(b) T_y.",
    11: "Force transmission rates obtained for an HSLDS-FRVIS as functions of Omega under "
        "various values of l_hat with H_z = 1 and otherwise standard conditions: (a) T_x; "
        "(b) T_y.",
    12: "Force transmission rates obtained for an HSLDS-FRVIS as functions of Omega under "
        "various values of D_r, with l_hat = 0.667 and otherwise standard conditions: "
        "(a) T_x; (b) T_y; (c) T_z.",
    13: "Force transmission rates obtained for an HSLDS-FRVIS as functions of Omega under "
        "various values of D_r, with l_hat = 0.8 and otherwise standard conditions: "
        "(a) T_x; (b) T_y; (c) T_z.",
}


# ------------------------------------------------------------------ grid and cache
def default_grid(n: int = 118, low: float = 0.05, high: float = 3.0) -> np.ndarray:
    """The figures' frequency grid: ``n`` uniform points plus superharmonic refinements.

    The odd superharmonic resonances of the lateral (x-beta, y-alpha) modes, at
    ``Omega = omega_lat / k`` with ``omega_lat`` about 1 and k = 3, 5, 7 (PHYSICS.md §3),
    are a few hundredths wide; 13, 11 and 9 extra points within +-10 % of 1/3, 1/5 and
    1/7 resolve them.
    """
    base = np.linspace(low, high, int(n))
    extra = [np.linspace(0.9 / k, 1.1 / k, m) for k, m in ((3, 13), (5, 11), (7, 9))]
    grid = np.unique(np.round(np.concatenate([base, *extra]), 12))
    return grid[(grid >= low) & (grid <= high)]


_CACHE: dict = {}
_CACHE_MAX = 96


def clear_cache():
    """Forget the transmissibility curves memoised between figure functions."""
    _CACHE.clear()


def _key(l_hat, H_z, D_r, exc, omega, protocol, solver, settings):
    return (float(l_hat), float(H_z), float(D_r), exc, omega.tobytes(), protocol,
            repr(solver), repr(settings))


def _excitation(name):
    return vertical_excitation() if name == "vertical" else eccentric_excitation()


def _compute(job):
    l_hat, H_z, D_r, exc, omega, protocol, solver, settings = job
    system = standard_system(l_hat=l_hat, H_z=H_z, D_r=D_r)
    return transmissibility(system, _excitation(exc), omega, protocol=protocol, solver=solver,
                            settings=settings)


def _curves(jobs) -> list[TransmissibilityResult]:
    """Results for ``jobs`` (memoised). Sweeps run two at a time (the compiled sweep
    releases the GIL); "rest" points already run in parallel inside one call."""
    keys = [_key(*j) for j in jobs]
    todo = [(k, j) for k, j in zip(keys, jobs, strict=True) if k not in _CACHE]
    rest = [(k, j) for k, j in todo if not j[5].startswith("sweep")]
    sweeps = [(k, j) for k, j in todo if j[5].startswith("sweep")]
    for k, j in rest:
        _CACHE[k] = _compute(j)
    if sweeps:
        import numba

        workers = max(1, min(len(sweeps), numba.get_num_threads()))
        with ThreadPoolExecutor(max_workers=workers) as pool:
            for (k, _), res in zip(sweeps, pool.map(_compute, [j for _, j in sweeps]),
                                   strict=True):
                _CACHE[k] = res
    while len(_CACHE) > _CACHE_MAX:
        _CACHE.pop(next(iter(_CACHE)))
    return [_CACHE[k] for k in keys]


def _settings(tol_db, settings):
    if settings is not None:
        return settings
    return SteadyStateSettings(tol_db=tol_db)


def _solver(solver):
    return DormandPrince() if solver is None else solver


def _grid(omega):
    if omega is None:
        return default_grid()
    from ...analysis.linear import check_frequencies

    return np.sort(check_frequencies(omega))


def _check_protocol(protocol):
    if protocol not in ("rest", "sweep-up", "sweep-down", "linear"):
        raise ValueError(f"parameter 'protocol' = {protocol!r}: must be 'rest', 'sweep-up', "
                         "'sweep-down' or 'linear'")


def _as_tuple(name, values):
    vals = tuple(float(v) for v in np.atleast_1d(np.asarray(values, dtype=float)))
    if not vals:
        raise ValueError(f"parameter '{name}' is empty: give at least one value")
    return vals


# ------------------------------------------------------------------ onset (Fig. 6)
def _last_down_crossing(w, y):
    """Index i of the last sign change T >= 0 -> T < 0 between w[i] and w[i+1]."""
    ok = np.isfinite(y)
    idx = None
    for i in range(len(w) - 1):
        if ok[i] and ok[i + 1] and y[i] >= 0 > y[i + 1]:
            idx = i
    return idx


def _first_up_crossing_downward(w, y):
    """For a decreasing sweep: index i (in increasing-w order) of the first sign change
    met while sweeping down, T < 0 at w[i+1] -> T >= 0 at w[i]."""
    ok = np.isfinite(y)
    for i in range(len(w) - 2, -1, -1):
        if ok[i] and ok[i + 1] and y[i] >= 0 > y[i + 1]:
            return i
    return None


def onset_frequency(system, excitation, result: TransmissibilityResult, *, direction="z",
                    solver=None, settings=None, refinements=3, points=12):
    """Onset of isolation: the frequency where ``T`` falls through 0 dB, refined.

    Parameters
    ----------
    system, excitation :
        What ``result`` was computed for.
    result : TransmissibilityResult
        A sweep over a grid with the protocol to use.
    direction : {"x", "y", "z"}
    solver, settings :
        For the refinement runs (default: DormandPrince(rtol=1e-5), tol_db = 1e-3).
    refinements, points : int
        Rounds of refinement and points per round inside the current bracket.

    Returns
    -------
    onset : float
        Linear interpolation of T [dB] to 0 inside the final bracket (NaN if no crossing).
    bracket : (float, float)
        The final bracketing frequencies.
    evaluations : int
        Extra frequency points integrated.
    status : str
        ``"refined (n rounds)"``, ``"no crossing on the grid"`` (onset NaN) or
        ``"crossing lost in refinement round k ..."``: a refined curve (a history-dependent
        jump) no longer crossed 0 dB, and the onset is interpolated in the last bracket
        that did.

    Notes
    -----
    "rest": the last crossing from T >= 0 to T < 0 along increasing Omega, refined on
    finer grids of independent points. Sweeps: the crossing met first in the sweep
    direction, refined by re-sweeping the bracket from the state the sweep had at the
    bracket's entry (so a jump keeps its history). Paper Fig. 6 and the text after
    Eq. (15); PHYSICS.md §3.
    """
    d = _DIRS.index(direction)
    solver = DormandPrince(rtol=1e-5) if solver is None else solver
    settings = SteadyStateSettings(tol_db=1e-3) if settings is None else settings
    protocol = result.protocol
    order = np.argsort(result.omega)
    w = result.omega[order]
    y = result.db[order, d]
    down = protocol == "sweep-down"
    i = _first_up_crossing_downward(w, y) if down else _last_down_crossing(w, y)
    if i is None:
        return float("nan"), (float("nan"), float("nan")), 0, "no crossing on the grid"
    lo, hi = float(w[i]), float(w[i + 1])
    ylo, yhi = float(y[i]), float(y[i + 1])
    # state on entry to the bracket (sweeps)
    entry = order[i + 1] if down else order[i]
    state = result.run.y_end[entry].copy()
    evals = 0
    status = f"refined ({int(refinements)} rounds)"
    for rnd in range(int(refinements)):
        fine = np.linspace(lo, hi, int(points) + 2)[1:-1]
        if protocol.startswith("sweep"):
            r = transmissibility(system, excitation, fine, protocol=protocol, solver=solver,
                                 settings=settings, initial=state)
        else:
            r = transmissibility(system, excitation, fine, protocol=protocol, solver=solver,
                                 settings=settings)
        evals += fine.size
        ww = np.concatenate([[lo], fine, [hi]])
        yy = np.concatenate([[ylo], r.db[:, d], [yhi]])
        j = _first_up_crossing_downward(ww, yy) if down else _last_down_crossing(ww, yy)
        if j is None:  # the refined curve lost the crossing (history-dependent jump)
            status = (f"crossing lost in refinement round {rnd + 1} of {int(refinements)}: "
                      f"interpolated in the last bracket [{lo:.5g}, {hi:.5g}] that had one")
            break
        if protocol.startswith("sweep"):
            # entry state of the new bracket: its upper end (sweep down) or lower end (up);
            # ww[k] is fine[k - 1] for 1 <= k <= fine.size
            k = j + 1 if down else j
            if 1 <= k <= fine.size:
                state = r.run.y_end[k - 1].copy()
        lo, hi, ylo, yhi = ww[j], ww[j + 1], yy[j], yy[j + 1]
    onset = lo + (hi - lo) * ylo / (ylo - yhi)
    return float(onset), (float(lo), float(hi)), evals, status


# ------------------------------------------------------------------ drawing helpers
def _l_label(lv):
    kind = "QZS " if lv == L_QZS else "ELS " if lv == 1.0 else ""
    return f"{kind}{LHAT} = {lv:g}"


def _panel(ax, results, labels, d, title, ylabel=None):
    handles = []
    for res, lab in zip(results, labels, strict=True):
        order = np.argsort(res.omega)
        w = res.omega[order]
        y = res.db[order, d]
        (line,) = ax.plot(w, y, label=lab)
        handles.append(line)
        bad = ~res.periodic[order] & np.isfinite(y)
        if np.any(bad):
            sp = np.nan_to_num(res.spread_db[order, d][bad])
            ax.errorbar(w[bad], y[bad], yerr=sp / 2, fmt="o", mfc="white", ms=3.5,
                        color=line.get_color(), elinewidth=0.8, capsize=1.5,
                        label="_nolegend_")
    ax.axhline(0.0, color="0.5", lw=0.6, ls=":")
    ax.set_xlabel("Ω")
    ax.set_ylabel(ylabel or f"T_{_DIRS[d]} [dB]")
    ax.set_title(title, loc="left")
    ax.set_xlim(0, max(float(r.omega.max()) for r in results) * 1.01)
    return handles


def _nonperiodic_note(results, labels):
    parts = []
    labels = [lab.replace(LHAT, "l_hat") for lab in labels]
    for res, lab in zip(results, labels, strict=True):
        n = int(np.sum(~res.periodic & ~res.failed))
        if n:
            w = res.omega[~res.periodic & ~res.failed]
            parts.append(f"{lab}: {n} non-periodic point(s), Ω {w.min():.3g}-{w.max():.3g}")
    return parts


def _legend_nonperiodic(fig, any_np):
    if any_np:
        from matplotlib.lines import Line2D

        return Line2D([], [], marker="o", mfc="white", color="0.3", ls="none", ms=4,
                      label="not periodic (bar: spread)")
    return None


def _dataset(results, curve_name, curve_values, directions, attrs):
    import xarray as xr

    omega = results[0].omega
    T = np.stack([r.db for r in results])
    spread = np.stack([r.spread_db for r in results])
    ds = xr.Dataset(
        {
            "T": (("curve", "omega", "direction"), T,
                  {"units": "dB", "long_name": "force transmissibility (paper Eq. 12)"}),
            "spread": (("curve", "omega", "direction"), spread,
                       {"units": "dB", "long_name": "spread of T between RMS windows"}),
            "periodic": (("curve", "omega"), np.stack([r.periodic for r in results])
                         .astype(np.int8), {"long_name": "1 if the response is periodic"}),
            "converged": (("curve", "omega"), np.stack([r.converged for r in results])
                          .astype(np.int8)),
            "period": (("curve", "omega"), np.stack([r.period for r in results])
                       .astype(np.int64), {"long_name": "k of a period-k response"}),
            "dominant_order": (("curve", "omega", "direction"),
                               np.stack([np.stack([r.dominant_harmonic(v)[0] for v in _DIRS],
                                                  axis=-1) for r in results]),
                               {"long_name": "order of the strongest transmitted-force line",
                                "units": "multiples of Omega"}),
            "rhs_evaluations": (("curve", "omega"), np.stack([r.nfev for r in results])),
            "steps": (("curve", "omega"), np.stack([r.steps for r in results])),
            "transient_time": (("curve", "omega"),
                               np.stack([r.transient_time for r in results]),
                               {"units": "time (1/omega_n)"}),
            "window_time": (("curve", "omega"), np.stack([r.window_time for r in results]),
                            {"units": "time (1/omega_n)"}),
        },
        coords={"curve": ("curve", np.asarray(curve_values, dtype=float),
                          {"long_name": curve_name}),
                "omega": ("omega", omega, {"units": "1", "long_name": "Omega = omega/omega_n"}),
                "direction": list(_DIRS)},
        attrs=attrs,
    )
    return ds.sel(direction=list(directions))


def _provenance(results, protocol, solver, settings, params):
    tot = {"steps": 0, "rejected_steps": 0, "rhs_evaluations": 0, "sample_evaluations": 0}
    for r in results:
        c = r.counters
        for k in tot:
            tot[k] += max(c[k], 0)
    return {
        "parameters": params,
        "protocol": protocol,
        "solver": solver.describe(),
        "tol_db": settings.tol_db,
        "samples_per_period": settings.samples_per_period,
        "max_windows": settings.max_windows,
        "transient": results[0].run.decay.note + "; settling ln(1/delta)/rate before the "
                     "earliest reportable window, delta = "
                     f"10^(tol_db/20)-1 = {settings.residual_fraction:.3g}",
        "band_factor": settings.band_factor,
        "transient_time_range": [float(min(r.transient_time.min() for r in results)),
                                 float(max(r.transient_time.max() for r in results))],
        "window_time_range": [float(min(r.window_time.min() for r in results)),
                              float(max(r.window_time.max() for r in results))],
        "solver_counters": tot,
        "non_periodic_points": int(sum(int(np.sum(~r.periodic)) for r in results)),
        "failed_points": int(sum(int(np.sum(r.failed)) for r in results)),
    }


def _figure(n_panels):
    from matplotlib.figure import Figure

    width = {1: 5.2, 2: 9.0, 3: 12.0}[n_panels]
    fig = Figure(figsize=(width, 3.6), layout="constrained")
    axes = fig.subplots(1, n_panels, squeeze=False)[0]
    return fig, list(axes)


# ------------------------------------------------------------------ claim helpers
def _fmt(x, nd=3):
    return "nan" if not np.isfinite(x) else f"{x:.{nd}g}"


def _verdict(ours, paper, tol_paper, expected=None, tol_expected=None):
    """The report's verdict rule (docs/reproduce.md, "How verdicts are decided").

    "reproduced" if ``|ours - paper| <= tol_paper``; "differs" if not, but
    ``|ours - expected| <= tol_expected`` (the independent expectation the explanation
    names); "not reproduced" otherwise, and whenever ``ours`` is NaN (undetermined).
    Returns ``(verdict, note)``, the note saying which test decided.
    """
    if ours is None or not np.isfinite(ours):
        return "not reproduced", "undetermined: our value is NaN"
    if abs(ours - paper) <= tol_paper:
        return "reproduced", f"within {tol_paper:g} of the paper"
    if expected is not None and np.isfinite(expected) and abs(ours - expected) <= tol_expected:
        return "differs", (f"off the paper by more than {tol_paper:g}, within {tol_expected:g} "
                           f"of the expectation {expected:.4g}")
    exp = ("" if expected is None else
           f" and more than {tol_expected:g} from the expectation {_fmt(expected, 4)}")
    return "not reproduced", f"more than {tol_paper:g} from the paper{exp}"


def _usable(res, d):
    """Points of ``res`` usable for peak finding along d: finite, periodic, not failed."""
    return np.isfinite(res.db[:, d]) & res.periodic & ~res.failed


def _both_periodic(a, b):
    return a.periodic & b.periodic & ~a.failed & ~b.failed


def _diff_stats(a, b, d):
    """(median, 90th percentile, max, n) of |T_a - T_b| [dB] over points periodic and
    finite in both; NaN statistics (and n = 0) when there is no such point."""
    m = _both_periodic(a, b) & np.isfinite(a.db[:, d]) & np.isfinite(b.db[:, d])
    diff = np.abs(a.db[m, d] - b.db[m, d])
    if diff.size == 0:
        return float("nan"), float("nan"), float("nan"), 0
    return (float(np.median(diff)), float(np.percentile(diff, 90)), float(np.max(diff)),
            int(diff.size))


def _little_effect(stats, tol=1.0):
    """Verdict and text for "little effect": every comparison must have finite data and a
    90th percentile <= tol [dB]; a comparison without finite data is undetermined."""
    if not stats or any(s[3] == 0 for s in stats):
        return "not reproduced", "not reproduced (no finite data): no periodic point in common"
    med = float(np.max([s[0] for s in stats]))
    p90 = float(np.max([s[1] for s in stats]))
    mx = float(np.max([s[2] for s in stats]))
    n = min(s[3] for s in stats)
    text = (f"median {med:.2g} dB, 90th percentile {p90:.2g} dB, max {mx:.2g} dB "
            f"(>= {n} common periodic points)")
    return ("reproduced" if p90 <= tol else "not reproduced"), text


def _peaks(res, d, lo, hi, prominence=1.0):
    """Local maxima of T_d inside [lo, hi] with at least ``prominence`` dB prominence.

    Only finite, periodic, non-failed points enter (a failed or non-periodic point has no
    well-defined T). Returns ``(omega, T, prominence, index, excluded)``, ``excluded`` the
    number of points inside [lo, hi] left out.
    """
    from scipy.signal import find_peaks

    ok = _usable(res, d)
    band = (res.omega >= lo) & (res.omega <= hi)
    excluded = int(np.sum(band & ~ok))
    order = np.argsort(res.omega)
    order = order[ok[order]]
    w = res.omega[order]
    y = res.db[order, d]
    if w.size < 3:
        e = np.zeros(0)
        return e, e, e, np.zeros(0, dtype=int), excluded
    idx, props = find_peaks(y, prominence=prominence)
    keep = (w[idx] >= lo) & (w[idx] <= hi)
    return w[idx][keep], y[idx][keep], props["prominences"][keep], order[idx][keep], excluded


def _secondary_prominence(res, d, lo=0.15, hi=0.45):
    """Largest prominence [dB] of a T_d peak in the superharmonic band [lo, hi] (0 if none),
    and the number of points of the band excluded as non-periodic or failed."""
    _, _, prom, _, excluded = _peaks(res, d, lo, hi, prominence=0.0)
    return (float(np.max(prom)) if prom.size else 0.0), excluded


def _lateral_modes(system, dofs):
    """Natural frequencies of the modes whose kinetic energy is mostly in ``dofs``
    (e.g. ``(0, 4)`` for x-beta), from :func:`hslds.modes` at rest."""
    from ...analysis.linear import modes

    m = modes(system)
    share = m.energy[list(dofs)].sum(axis=0)
    return np.sort(m.frequencies[share > 0.5])


def _harmonic_verdict(found, lateral_modes=None, tol=0.1):
    """Verdict of "the secondary peaks are subharmonic" from the peaks ``found``
    (direction, Omega, prominence, name, dominant order, period), see docs/reproduce.md.

    "differs" needs, at every peak, a period-1 response (the period-1 stroboscopic map
    closes) whose dominant line k Omega is an odd superharmonic (k = 3, 5, ...) and, if
    ``lateral_modes`` is given, lies within ``tol`` (relative) of a lateral natural
    frequency: the odd superharmonic resonance PHYSICS.md §3 expects.
    """
    if not found:
        return "not reproduced", "undetermined: no secondary peak"
    orders = np.array([f[4] for f in found])
    periods = np.array([f[5] for f in found])
    if np.all(np.isfinite(orders)) and np.all((orders > 0) & (orders < 1)):
        return "reproduced", "subharmonic at every peak"
    if np.any(periods != 1):
        return "not reproduced", ("undetermined: the period-1 stroboscopic map does not close "
                                  "at every peak")
    odd = np.isfinite(orders) & (orders >= 3) & np.isclose(orders % 2, 1.0)
    if not np.all(odd):
        return "not reproduced", "neither subharmonic nor odd superharmonic at every peak"
    if lateral_modes is None or len(lateral_modes) == 0:
        return "differs", "period-1 odd superharmonic at every peak (PHYSICS.md §3)"
    modes_ = np.asarray(lateral_modes, dtype=float)
    line = orders * np.array([f[1] for f in found])
    off = np.array([np.min(np.abs(v - modes_) / modes_) for v in line])
    near = ", ".join(f"{v:.3f}" for v in line)
    if np.all(off <= tol):
        return "differs", (f"period-1 odd superharmonic at every peak, k Omega = {near} "
                           f"within {100 * tol:g} % of a lateral mode "
                           f"({', '.join(f'{v:.3f}' for v in modes_)}; PHYSICS.md §3)")
    return "not reproduced", (f"odd superharmonic, but k Omega = {near} is more than "
                              f"{100 * tol:g} % from every lateral mode")


def _eccentric_text():
    f = eccentric_excitation().force_magnitude
    return f"eccentric, Eq. (15), (f_x, f_y, f_z) = ({f[0]:g}, {f[1]:g}, {f[2]:g})"


def _damping_ratio(system):
    """xi of a paper-unit system: the summed z damping of its isolators (each xi/8)."""
    return float(np.sum(system.arrays[4][:, 2]))


def _high_frequency_level(res, d, lo=2.5):
    m = res.omega >= lo
    return float(np.nanmean(res.db[m, d])) if np.any(m) else float("nan")


def _proto_text(protocol, solver, settings, omega):
    return (f"protocol {protocol}; {solver.name} rtol={getattr(solver, 'rtol', '-')}; "
            f"tol_db={settings.tol_db}; {omega.size} points Ω {omega.min():.3g}-"
            f"{omega.max():.3g}")


# ------------------------------------------------------------------ Fig. 6
def fig06(l_hat=L_VALUES, *, protocol="rest", onset_protocols=ONSET_PROTOCOLS, omega=None,
          solver=None, tol_db=0.01, settings=None) -> FigureResult:
    """Paper Fig. 6: T_z under vertical excitation (Eq. 14) for several l_hat.

    Parameters
    ----------
    l_hat : sequence of float
        Compression factors; the last must be 1 (the ELS, reference of the onsets).
    protocol : str
        Protocol of the drawn curves ("rest" as the paper).
    onset_protocols : sequence of str
        Protocols for which the onsets (T_z = 0 dB) are computed and compared with the
        paper's (Omega_4 - Omega_i) / Omega_4 = 76.8 / 30.3 / 12.7 %.
    omega : array_like, optional
        Frequency grid (default :func:`default_grid`).
    solver, tol_db, settings :
        Passed to :func:`hslds.transmissibility`.

    Returns
    -------
    FigureResult
        Data: T_z per (protocol, curve, omega), the onsets and percentages; claims on
        the onsets (PHYSICS.md §3: 0.8 and 0.9 are near sqrt(2 k_lz); the QZS onset is a
        jump frequency that depends on the protocol).
    """
    t0 = time.perf_counter()
    _check_protocol(protocol)
    ls = _as_tuple("l_hat", l_hat)
    if ls[-1] != 1.0:
        raise ValueError(f"parameter 'l_hat' = {ls}: the last value must be 1.0 (the ELS, "
                         "whose onset Omega_4 is the reference of the percentages)")
    protos = tuple(dict.fromkeys([protocol, *onset_protocols]))
    for p in protos:
        _check_protocol(p)
    w = _grid(omega)
    solver = _solver(solver)
    settings = _settings(tol_db, settings)
    jobs = [(lv, 1.0, 0.5, "vertical", w, p, solver, settings) for p in protos for lv in ls]
    res = _curves(jobs)
    by = {(p, lv): r for (lv, _, _, _, _, p, _, _), r in zip(jobs, res, strict=True)}

    exc = vertical_excitation()
    onsets = np.full((len(protos), len(ls)), np.nan)
    brackets = np.full((len(protos), len(ls), 2), np.nan)
    status = np.full((len(protos), len(ls)), "", dtype=object)
    extra_evals = 0
    for a, p in enumerate(protos):
        for b, lv in enumerate(ls):
            on, br, ev, st = onset_frequency(standard_system(l_hat=lv), exc, by[(p, lv)])
            onsets[a, b] = on
            brackets[a, b] = br
            status[a, b] = st
            extra_evals += ev
    percent = 100.0 * (onsets[:, -1:] - onsets) / onsets[:, -1:]

    # --- figure
    with style_context():
        from matplotlib.figure import Figure
        from matplotlib.lines import Line2D

        fig = Figure(figsize=(7.6, 3.9), layout="constrained")
        ax, side = fig.subplots(1, 2, gridspec_kw={"width_ratios": [3.0, 1.15]})
        side.axis("off")
        curves = [by[(protocol, lv)] for lv in ls]
        labels = [_l_label(lv) for lv in ls]
        handles = _panel(ax, curves, labels, 2, "", "T_z [dB]")
        a0 = protos.index(protocol)
        for b, h in enumerate(handles):
            if np.isfinite(onsets[a0, b]):
                ax.plot([onsets[a0, b]], [0.0], "v", color=h.get_color(), ms=5,
                        label="_nolegend_")
        # the QZS under the other protocols: the onset is a history-dependent jump
        if L_QZS in ls:
            styles = {"sweep-up": "--", "sweep-down": ":", "rest": "-."}
            for p in protos:
                if p == protocol:
                    continue
                r = by[(p, L_QZS)]
                o = np.argsort(r.omega)
                handles += ax.plot(r.omega[o], r.db[o, 2], styles.get(p, "--"),
                                   color=handles[ls.index(L_QZS)].get_color(), lw=0.8,
                                   label=f"{LHAT} = {L_QZS:g}, {p}")
        txt = ["onset Ω_i, (Ω_4-Ω_i)/Ω_4", f"protocol {protocol} [paper]:"]
        for b, lv in enumerate(ls[:-1]):
            pp = PAPER_ONSET_PERCENT.get(lv)
            txt.append(f"{LHAT}={lv:g}: Ω={onsets[a0, b]:.3f}, {percent[a0, b]:.1f}%"
                       + (f" [{pp}%]" if pp is not None else ""))
        txt.append(f"ELS: Ω_4={onsets[a0, -1]:.4f}")
        if L_QZS in ls and len(protos) > 1:
            b = ls.index(L_QZS)
            txt.append("QZS (jump) by protocol:")
            txt += [f"{p}: {percent[a, b]:.1f}%" for a, p in enumerate(protos)]
        onset_marker = Line2D([], [], marker="v", ls="none", color="0.3", ms=5,
                              label="onset (T_z = 0 dB)")
        side.legend(handles=handles + [onset_marker], loc="upper left", fontsize=7,
                    frameon=False)
        side.text(0.0, 0.0, "\n".join(txt), transform=side.transAxes, ha="left",
                  va="bottom", fontsize=7, bbox={"fc": "white", "ec": "0.8", "lw": 0.5})
        ax.set_title(f"Fig. 6: T_z, vertical excitation (Eq. 14), protocol {protocol}", loc="left")

    # --- data
    import xarray as xr

    T = np.stack([np.stack([by[(p, lv)].db[:, 2] for lv in ls]) for p in protos])
    periodic = np.stack([np.stack([by[(p, lv)].periodic for lv in ls]) for p in protos])
    params = {"l_hat": list(ls), "H_z": 1.0, "D_r": 0.5,
              "xi": _damping_ratio(standard_system(l_hat=ls[-1], H_z=1.0, D_r=0.5)),
              "excitation": f"vertical, Eq. (14), f_z = {exc.force_magnitude[2]:g}"}
    attrs = _provenance(res, protocol, solver, settings, params)
    attrs["onset_protocols"] = list(protos)
    attrs["onset_refinement_evaluations"] = extra_evals
    attrs["onset_method"] = ("T_z = 0 crossing bracketed on the grid, refined 3 times on 12 "
                             "points (DormandPrince rtol 1e-5, tol_db 1e-3), then linear "
                             "interpolation in dB")
    data = xr.Dataset(
        {"T_z": (("protocol", "l_hat", "omega"), T, {"units": "dB"}),
         "periodic": (("protocol", "l_hat", "omega"), periodic.astype(np.int8)),
         "onset": (("protocol", "l_hat"), onsets, {"long_name": "Omega at T_z = 0 dB"}),
         "onset_bracket": (("protocol", "l_hat", "bound"), brackets),
         "onset_status": (("protocol", "l_hat"), status.astype(str)),
         "onset_percent": (("protocol", "l_hat"), percent,
                           {"units": "%", "long_name": "(Omega_4 - Omega_i) / Omega_4"}),
         "paper_onset_percent": ("l_hat", np.array([PAPER_ONSET_PERCENT.get(lv, np.nan)
                                                    for lv in ls]), {"units": "%"})},
        coords={"protocol": list(protos), "l_hat": list(ls), "omega": w,
                "bound": ["low", "high"]},
        attrs=attrs)

    # --- claims (verdict rule: _verdict, docs/reproduce.md)
    claims = []
    for a, p in enumerate(protos):
        on = onsets[a]
        mono = bool(np.all(np.isfinite(on)) and np.all(np.diff(on) > 0))
        claims.append(Claim(
            id=f"fig06.order.{p}",
            statement="The vibration isolation effect of the system in the z direction "
                      "increases with decreasing l_hat (Omega_1 < Omega_2 < Omega_3 < Omega_4).",
            paper="Omega_1 < Omega_2 < Omega_3 < Omega_4",
            ours=" < ".join(f"{x:.4g}" for x in on) if mono else ", ".join(
                _fmt(x, 4) for x in on),
            verdict="reproduced" if mono else "not reproduced",
            explanation="onsets finite and strictly increasing with l_hat",
            protocol=_proto_text(p, solver, settings, w)))
        for b, lv in enumerate(ls[:-1]):
            pp = PAPER_ONSET_PERCENT.get(lv)
            if pp is None:
                continue
            ours = float(percent[a, b])
            k_lz, _ = hslds_coefficients(lv)
            if lv == L_QZS:
                expected = QZS_ONSET_EXPECTED.get(p)
                tol_exp = QZS_ONSET_TOL
                why = (f"QZS: the onset is a jump frequency that depends on the initial "
                       f"conditions and sweep direction; expectation for protocol {p} from "
                       "PHYSICS.md §3 (from rest about 77 %, sweep down about 78 %, sweep up "
                       f"about 68 %): {_fmt(expected, 3)} %")
            else:
                expected = (100 * (math.sqrt(2) - math.sqrt(2 * k_lz)) / math.sqrt(2)
                            if k_lz > 0 else None)
                tol_exp = LINEAR_ONSET_TOL
                why = (f"nearly linear: expectation sqrt(2 k_lz) = {math.sqrt(2 * k_lz):.4f}, "
                       f"i.e. {_fmt(expected, 3)} % below the ELS (PHYSICS.md §3; the paper's "
                       "value is about one point higher, most likely read off its plot)")
            verdict, note = _verdict(ours, pp, PAPER_ONSET_TOL, expected, tol_exp)
            claims.append(Claim(
                id=f"fig06.onset_l{lv:g}.{p}",
                statement=f"(Omega_4 - Omega_i)/Omega_4 = {pp} % for l_hat = {lv:g}",
                paper=f"{pp} %",
                ours=(f"{_fmt(ours, 3)} % (Omega = {_fmt(onsets[a, b], 5)}, Omega_4 = "
                      f"{_fmt(onsets[a, -1], 5)}); onset {status[a, b]}"),
                verdict=verdict,
                explanation=(f"{why}; {note}; tolerances {PAPER_ONSET_TOL:g} points to the "
                             f"paper, {tol_exp:g} points to the expectation"),
                protocol=_proto_text(p, solver, settings, w),
                difference="" if not np.isfinite(ours) else f"{ours - pp:+.1f} points"))
        els = float(onsets[a, -1])
        verdict, note = _verdict(els, math.sqrt(2), 1e-3)
        claims.append(Claim(
            id=f"fig06.els_onset.{p}",
            statement="The ELS (l_hat = 1) starts to isolate at Omega_4 (linear theory: "
                      "sqrt(2) for any damping).",
            paper="Omega_4 = sqrt(2) = 1.41421 (linear theory; the paper plots it)",
            ours=f"{_fmt(els, 6)}; onset {status[a, -1]}",
            verdict=verdict,
            explanation=f"tolerance 1e-3; {note}",
            protocol=_proto_text(p, solver, settings, w),
            difference="" if not np.isfinite(els) else f"{els - math.sqrt(2):+.1e}"))
    return FigureResult(6, "T_z for various l_hat (vertical excitation)", _CAPTIONS[6], fig,
                        data, claims, metadata=attrs, elapsed_s=time.perf_counter() - t0)


# ------------------------------------------------------------------ Figs. 7-9
def _eccentric_study(number, cases, labels, dirs, title, params, coord, values, protocol,
                     omega, solver, tol_db, settings):
    """Compute and draw one parameter study of Figs. 7-13 (eccentric excitation, Eq. 15).

    ``cases`` are the (l_hat, H_z, D_r) of the curves; returns the curves, the figure, its
    provenance attributes, its dataset and the protocol text for the claims.
    """
    w = _grid(omega)
    solver = _solver(solver)
    settings = _settings(tol_db, settings)
    res = _curves([(lv, h, dr, "eccentric", w, protocol, solver, settings)
                   for lv, h, dr in cases])
    with style_context():
        fig, axes = _figure(len(dirs))
        for d, ax in enumerate(axes):
            _panel(ax, res, labels, d, f"({'abc'[d]}) T_{_DIRS[d]}")
        h = _legend_nonperiodic(fig, any(np.any(~r.periodic) for r in res))
        hs, ls_ = axes[0].get_legend_handles_labels()
        axes[0].legend(hs + ([h] if h else []), ls_ + ([h.get_label()] if h else []),
                       fontsize=7)
        fig.suptitle(f"Fig. {number}: {title}, eccentric excitation (Eq. 15), protocol "
                     f"{protocol}", fontsize=9)
    lv, h, dr = cases[0]
    params = {**params, "xi": _damping_ratio(standard_system(l_hat=lv, H_z=h, D_r=dr)),
              "excitation": _eccentric_text()}
    attrs = _provenance(res, protocol, solver, settings, params)
    data = _dataset(res, coord, values, dirs, attrs)
    return res, fig, attrs, data, _proto_text(protocol, solver, settings, w)


def _fig_hz(number, l_hat, H_z, D_r, protocol, omega, solver, tol_db, settings):
    t0 = time.perf_counter()
    _check_protocol(protocol)
    hz = _as_tuple("H_z", H_z)
    labels = [f"H_z = {h:g}" for h in hz]
    res, fig, attrs, data, ptxt = _eccentric_study(
        number, [(l_hat, h, D_r) for h in hz], labels, _DIRS,
        f"{LHAT} = {l_hat:g}, D_r = {D_r:g}", {"l_hat": l_hat, "H_z": list(hz), "D_r": D_r},
        "H_z", hz, protocol, omega, solver, tol_db, settings)
    claims = []
    # H_z barely changes T_z
    if 1.0 in hz and len(hz) > 1:
        base = res[hz.index(1.0)]
        stats = [_diff_stats(r, base, 2) for r, h in zip(res, hz, strict=True) if h != 1.0]
        verdict, text = _little_effect(stats)
        claims.append(Claim(
            id=f"fig{number:02d}.Hz_little_effect_Tz",
            statement="H_z has little effect on the vibration isolation performance of the "
                      "raft in the z direction.",
            paper="little effect on T_z",
            ours=f"|T_z(H_z) - T_z(1)|: {text}",
            verdict=verdict,
            explanation="over the periodic points of both curves; reproduced if the 90th "
                        "percentile is <= 1 dB (the max sits at jumps or superharmonic peaks)",
            protocol=ptxt))
    # secondary peaks in T_x, T_y grow with H_z (nonlinear systems)
    pe = {(h, d): _secondary_prominence(r, d) for r, h in zip(res, hz, strict=True)
          for d in (0, 1)}
    prom = {k: v[0] for k, v in pe.items()}
    excluded = sum(v[1] for v in pe.values())
    grows = all(np.all(np.diff([prom[(h, d)] for h in sorted(hz)]) >= -0.05) for d in (0, 1))
    none_at_0 = all(prom[(min(hz), d)] < 0.5 for d in (0, 1)) if min(hz) == 0 else True
    top = max(hz)
    exist = any(prom[(top, d)] >= 1.0 for d in (0, 1))
    ours = "; ".join(f"H_z={h:g}: T_x {prom[(h, 0)]:.2f} dB, T_y {prom[(h, 1)]:.2f} dB"
                     for h in hz)
    ours += (f" ({excluded} non-periodic or failed point(s) of 0.15 <= Omega <= 0.45 "
             "excluded from the peak search)")
    strong = l_hat < 0.75
    paper_l = {7: L_QZS, 8: 0.8, 9: 0.9}[number]
    extrapolated = not math.isclose(l_hat, paper_l, abs_tol=1e-9)
    if strong:
        verdict = "reproduced" if (grows and none_at_0 and exist) else "not reproduced"
        expl = ("largest peak prominence of T_x, T_y in 0.15 <= Omega <= 0.45; reproduced "
                "if < 0.5 dB at H_z = 0, >= 1 dB at the largest H_z and non-decreasing in "
                "H_z")
        statement = ("For H_z = 0.5 and 1 secondary peaks appear in T_x and T_y, and their "
                     "magnitudes increase with increasing H_z.")
        paper = "secondary peaks for H_z > 0, growing with H_z"
    else:
        verdict = ("reproduced" if prom[(top, 0)] < 1.0 and prom[(top, 1)] < 1.0
                   else "not reproduced")
        expl = ("weak nonlinearity: reproduced if no T_x, T_y peak in 0.15 <= Omega <= 0.45 "
                "is more prominent than 1 dB")
        statement = ("Secondary peaks do not appear (or are weak) for weakly nonlinear "
                     "systems (l_hat = 0.8, 0.9).")
        paper = "no (or weak) secondary peaks"
    cid = f"fig{number:02d}.secondary_peaks"
    if extrapolated:
        cid += ".extrapolated"
        statement = (f"[extrapolated (not the paper's parameters): l_hat = {l_hat:g}, the "
                     f"paper's Fig. {number} has {paper_l:g}] " + statement)
        expl += ("; extrapolated (not the paper's parameters): the paper's statement is "
                 f"applied to l_hat = {l_hat:g} by the rule l_hat < 0.75 = strongly nonlinear")
    claims.append(Claim(id=cid, statement=statement,
                        paper=paper, ours=ours, verdict=verdict, explanation=expl,
                        protocol=ptxt))
    # high-frequency isolation in x, y improves with decreasing H_z
    lev = {(h, d): _high_frequency_level(r, d) for r, h in zip(res, hz, strict=True)
           for d in (0, 1)}
    mono = all(np.all(np.diff([lev[(h, d)] for h in sorted(hz)]) > 0) for d in (0, 1))
    claims.append(Claim(
        id=f"fig{number:02d}.Hz_high_frequency",
        statement="The high-frequency vibration isolation effect of the raft in the x and y "
                  "directions increases with decreasing H_z.",
        paper="T_x, T_y at high Omega lower for smaller H_z",
        ours="; ".join(f"H_z={h:g}: T_x {lev[(h, 0)]:.1f}, T_y {lev[(h, 1)]:.1f} dB"
                       for h in sorted(hz)),
        verdict="reproduced" if mono else "not reproduced",
        explanation="mean T over 2.5 <= Omega <= 3; reproduced if increasing with H_z in "
                    "both directions",
        protocol=ptxt))
    notes = _nonperiodic_note(res, labels)
    if notes:
        attrs["non_periodic"] = "; ".join(notes)
    return FigureResult(number, f"T_x, T_y, T_z for various H_z, l_hat = {l_hat:g}",
                        _CAPTIONS[number], fig, data, claims, metadata=attrs,
                        elapsed_s=time.perf_counter() - t0)


def fig07(H_z=DEFAULT_H_Z, *, l_hat=L_QZS, D_r=0.5, protocol="rest", omega=None, solver=None,
          tol_db=0.01, settings=None) -> FigureResult:
    """Paper Fig. 7: T_x, T_y, T_z for several H_z, QZS (l_hat = 0.667), eccentric Eq. 15."""
    return _fig_hz(7, l_hat, H_z, D_r, protocol, omega, solver, tol_db, settings)


def fig08(H_z=DEFAULT_H_Z, *, l_hat=0.8, D_r=0.5, protocol="rest", omega=None, solver=None,
          tol_db=0.01, settings=None) -> FigureResult:
    """Paper Fig. 8: as Fig. 7 with l_hat = 0.8."""
    return _fig_hz(8, l_hat, H_z, D_r, protocol, omega, solver, tol_db, settings)


def fig09(H_z=DEFAULT_H_Z, *, l_hat=0.9, D_r=0.5, protocol="rest", omega=None, solver=None,
          tol_db=0.01, settings=None) -> FigureResult:
    """Paper Fig. 9: as Fig. 7 with l_hat = 0.9."""
    return _fig_hz(9, l_hat, H_z, D_r, protocol, omega, solver, tol_db, settings)


# ------------------------------------------------------------------ Figs. 10-11
def _fig_l(number, l_hat, H_z, D_r, protocol, omega, solver, tol_db, settings):
    t0 = time.perf_counter()
    _check_protocol(protocol)
    ls = _as_tuple("l_hat", l_hat)
    labels = [_l_label(lv) for lv in ls]
    res, fig, attrs, data, ptxt = _eccentric_study(
        number, [(lv, H_z, D_r) for lv in ls], labels, ("x", "y"),
        f"H_z = {H_z:g}, D_r = {D_r:g}", {"l_hat": list(ls), "H_z": H_z, "D_r": D_r},
        "l_hat", ls, protocol, omega, solver, tol_db, settings)
    claims = []
    if H_z == 0 and 1.0 in ls:
        base = res[ls.index(1.0)]
        diffs, skipped = [], 0
        for r in res:
            for d in (0, 1):
                m = ~r.failed & ~base.failed & np.isfinite(r.db[:, d]) & np.isfinite(
                    base.db[:, d])
                skipped += int(np.sum(~m))
                diffs.append(np.abs(r.db[m, d] - base.db[m, d]))
        diffs = np.concatenate(diffs)
        if diffs.size:
            mx = float(np.max(diffs))
            ours = (f"max |T(l_hat) - T(ELS)| = {mx:.2g} dB over x, y and {diffs.size} "
                    f"point pairs ({skipped} failed or non-finite left out)")
            verdict = "reproduced" if mx <= 0.05 else "not reproduced"
        else:
            ours, verdict = "not reproduced (no finite data)", "not reproduced"
        claims.append(Claim(
            id=f"fig{number:02d}.no_effect_of_l",
            statement="With H_z = 0 the degree of nonlinearity has no effect on the response "
                      "of the raft in the x and y directions.",
            paper="T_x, T_y identical for all l_hat",
            ours=ours, verdict=verdict,
            explanation="with a_z = 0 the x and y equations of Eq. (11) do not involve z, "
                        "alpha, beta (PHYSICS.md §1: k_lx = k_ly = 1 for every l_hat); "
                        "tolerance 0.05 dB (5 x tol_db)",
            protocol=ptxt))
    if H_z > 0 and 1.0 in ls:
        els = res[ls.index(1.0)]
        els_sys = standard_system(l_hat=1.0, H_z=H_z, D_r=D_r)
        xb = _lateral_modes(els_sys, (0, 4))  # x-beta
        ya = _lateral_modes(els_sys, (1, 3))  # y-alpha
        px, _, _, _, ex_x = _peaks(els, 0, 0.5, 2.5, prominence=1.0)
        py, _, _, _, ex_y = _peaks(els, 1, 0.5, 2.5, prominence=1.0)
        nx, ny = len(px), len(py)
        # "differs": one merged peak, inside the x-beta pair widened by the tolerance
        merged = (nx == 1 and xb.size == 2
                  and xb[0] * (1 - MODE_PEAK_TOL) <= px[0] <= xb[1] * (1 + MODE_PEAK_TOL))
        verdict = "reproduced" if nx == 2 else "differs" if merged else "not reproduced"
        claims.append(Claim(
            id=f"fig{number:02d}.els_two_peaks_Tx",
            statement="The ELS (l_hat = 1.0) yields two strong peaks in the T_x spectrum.",
            paper="two peaks in T_x",
            ours=(f"{nx} peak(s) in T_x (Ω = {', '.join(f'{v:.3f}' for v in px)}); x-beta "
                  f"modes (hslds.modes) at {', '.join(f'{v:.3f}' for v in xb)}; {ex_x} "
                  "non-periodic or failed point(s) excluded"),
            verdict=verdict,
            explanation="peaks with prominence >= 1 dB in 0.5 <= Omega <= 2.5 on periodic "
                        "points; PHYSICS.md §3: with unit inertia the two x-beta modes (here "
                        f"{', '.join(f'{v:.3f}' for v in xb)}) merge into one peak; differs if "
                        "exactly one peak lies between them (widened by "
                        f"{100 * MODE_PEAK_TOL:g} %)",
            protocol=ptxt))
        claims.append(Claim(
            id=f"fig{number:02d}.els_two_peaks_Ty",
            statement="The ELS (l_hat = 1.0) yields two strong peaks in the T_y spectrum.",
            paper="two peaks in T_y",
            ours=(f"{ny} peak(s) in T_y (Ω = {', '.join(f'{v:.3f}' for v in py)}); {ex_y} "
                  "non-periodic or failed point(s) excluded"),
            verdict="reproduced" if ny == 2 else "not reproduced",
            explanation="peaks with prominence >= 1 dB in 0.5 <= Omega <= 2.5 on periodic "
                        "points: the y-alpha pair (hslds.modes: "
                        f"{', '.join(f'{v:.3f}' for v in ya)})",
            protocol=ptxt))
    if H_z > 0 and L_QZS in ls:
        q = res[ls.index(L_QZS)]
        found, excl = [], 0
        for d in (0, 1):
            pw, _, pp, pi, ex = _peaks(q, d, 0.1, 0.6, prominence=1.0)
            excl += ex
            order, names = q.dominant_harmonic(_DIRS[d])
            for w_, p_, i_ in zip(pw, pp, pi, strict=True):
                found.append((d, float(w_), float(p_), names[int(i_)], float(order[int(i_)]),
                              int(q.period[int(i_)])))
        desc = "; ".join(f"T_{_DIRS[d]} at Ω={w_:.3f} (+{p_:.1f} dB): {n}, period {k}"
                         for d, w_, p_, n, _, k in found) or "none"
        desc += f" ({excl} non-periodic or failed point(s) of 0.1 <= Omega <= 0.6 excluded)"
        claims.append(Claim(
            id=f"fig{number:02d}.qzs_secondary_peaks",
            statement="The strongly nonlinear QZS system (l_hat = 0.667) generates secondary "
                      "peaks at frequencies below the primary peak.",
            paper="secondary peaks below the primary peak", ours=desc,
            verdict="reproduced" if found else "not reproduced",
            explanation="T_x, T_y peaks with prominence >= 1 dB in 0.1 <= Omega <= 0.6, on "
                        "periodic points only",
            protocol=ptxt))
        lat = _lateral_modes(standard_system(l_hat=L_QZS, H_z=H_z, D_r=D_r), (0, 1, 3, 4))
        verdict, why = _harmonic_verdict(found, lat)
        claims.append(Claim(
            id=f"fig{number:02d}.qzs_subharmonic",
            statement="These secondary peaks arise from subharmonic solutions with large "
                      "magnitudes in the x and y directions.",
            paper="subharmonic",
            ours=("dominant transmitted-force line at the peaks: "
                  + ", ".join(f"{n} (Ω={w_:.3f}, period {k})" for _, w_, _, n, _, k in found)
                  + f"; {why}") if found else "no secondary peak: not reproduced (undetermined)",
            verdict=verdict,
            explanation="reproduced if every peak's dominant line is subharmonic (order < 1); "
                        "differs if every peak is a period-1 response (the period-1 "
                        "stroboscopic map closes) whose dominant line is an odd superharmonic "
                        "(3 Omega, 5 Omega, ...), the expectation of PHYSICS.md §3 (odd "
                        "superharmonic resonances of the x/y modes driven through the a_z "
                        "coupling); not reproduced otherwise, and undetermined if a peak's "
                        "period-1 map does not close",
            protocol=ptxt))
        weak = [lv for lv in ls if 0.75 <= lv < 1.0]
        if weak:
            pe = {lv: [_secondary_prominence(res[ls.index(lv)], d) for d in (0, 1)]
                  for lv in weak}
            proms = {lv: max(v[0] for v in vals) for lv, vals in pe.items()}
            excl = sum(v[1] for vals in pe.values() for v in vals)
            claims.append(Claim(
                id=f"fig{number:02d}.weak_no_secondary",
                statement="These secondary peaks do not appear for weakly nonlinear systems "
                          "(l_hat = 0.8 and 0.9).",
                paper="no secondary peaks for l_hat = 0.8, 0.9",
                ours="; ".join(f"l_hat={lv:g}: largest peak prominence {p:.2f} dB"
                               for lv, p in proms.items())
                     + f" ({excl} non-periodic or failed point(s) excluded)",
                verdict="reproduced" if all(p < 1.0 for p in proms.values())
                else "not reproduced",
                explanation="peak prominence in 0.15 <= Omega <= 0.45 on periodic points; "
                            "reproduced if < 1 dB",
                protocol=ptxt))
    notes = _nonperiodic_note(res, labels)
    if notes:
        attrs["non_periodic"] = "; ".join(notes)
    return FigureResult(number, f"T_x, T_y for various l_hat, H_z = {H_z:g}",
                        _CAPTIONS[number], fig, data, claims, metadata=attrs,
                        elapsed_s=time.perf_counter() - t0)


def fig10(l_hat=L_VALUES, *, H_z=0.0, D_r=0.5, protocol="rest", omega=None, solver=None,
          tol_db=0.01, settings=None) -> FigureResult:
    """Paper Fig. 10: T_x, T_y for several l_hat at H_z = 0 (eccentric, Eq. 15)."""
    return _fig_l(10, l_hat, H_z, D_r, protocol, omega, solver, tol_db, settings)


def fig11(l_hat=L_VALUES, *, H_z=1.0, D_r=0.5, protocol="rest", omega=None, solver=None,
          tol_db=0.01, settings=None) -> FigureResult:
    """Paper Fig. 11: T_x, T_y for several l_hat at H_z = 1 (eccentric, Eq. 15)."""
    return _fig_l(11, l_hat, H_z, D_r, protocol, omega, solver, tol_db, settings)


# ------------------------------------------------------------------ Figs. 12-13
def _fig_dr(number, l_hat, D_r, H_z, protocol, omega, solver, tol_db, settings):
    t0 = time.perf_counter()
    _check_protocol(protocol)
    drs = _as_tuple("D_r", D_r)
    labels = [f"D_r = {dr:g}" for dr in drs]
    res, fig, attrs, data, ptxt = _eccentric_study(
        number, [(l_hat, H_z, dr) for dr in drs], labels, _DIRS,
        f"{LHAT} = {l_hat:g}, H_z = {H_z:g}", {"l_hat": l_hat, "H_z": H_z, "D_r": list(drs)},
        "D_r", drs, protocol, omega, solver, tol_db, settings)
    claims = []
    if 0.5 in drs and len(drs) > 1:
        base = res[drs.index(0.5)]
        for d in range(3):
            stats = [_diff_stats(r, base, d) for r, dr in zip(res, drs, strict=True)
                     if dr != 0.5]
            verdict, text = _little_effect(stats)
            claims.append(Claim(
                id=f"fig{number:02d}.Dr_little_effect_T{_DIRS[d]}",
                statement=f"D_r has little effect on the vibration isolation performance in "
                          f"the {_DIRS[d]} direction.",
                paper=f"little effect on T_{_DIRS[d]}",
                ours=f"|T_{_DIRS[d]}(D_r) - T_{_DIRS[d]}(0.5)|: {text}",
                verdict=verdict,
                explanation="over the periodic points of both curves; reproduced if the 90th "
                            "percentile is <= 1 dB",
                protocol=ptxt))
    notes = _nonperiodic_note(res, labels)
    if notes:
        attrs["non_periodic"] = "; ".join(notes)
    return FigureResult(number, f"T_x, T_y, T_z for various D_r, l_hat = {l_hat:g}",
                        _CAPTIONS[number], fig, data, claims, metadata=attrs,
                        elapsed_s=time.perf_counter() - t0)


def fig12(D_r=DEFAULT_D_R, *, l_hat=L_QZS, H_z=1.0, protocol="rest", omega=None, solver=None,
          tol_db=0.01, settings=None) -> FigureResult:
    """Paper Fig. 12: T_x, T_y, T_z for several D_r, QZS (l_hat = 0.667), H_z = 1."""
    return _fig_dr(12, l_hat, D_r, H_z, protocol, omega, solver, tol_db, settings)


def fig13(D_r=DEFAULT_D_R, *, l_hat=0.8, H_z=1.0, protocol="rest", omega=None, solver=None,
          tol_db=0.01, settings=None) -> FigureResult:
    """Paper Fig. 13: as Fig. 12 with l_hat = 0.8."""
    return _fig_dr(13, l_hat, D_r, H_z, protocol, omega, solver, tol_db, settings)
