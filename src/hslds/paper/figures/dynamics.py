"""Paper Figs. 6-13: force transmissibility of the raft by steady-state time integration.

Each figure is ``compute -> Dataset``, ``draw(ds)``, ``claims(ds)`` (see
:mod:`hslds.paper.figures._base`): ``compute_figNN`` integrates paper Eq. (11)-(15) with
:func:`hslds.transmissibility` under every protocol (from rest, sweep up, sweep down) and
stores the curves, their evidence (periodic, failed, period, spread, dominant harmonic,
power by harmonic order), the onsets (Fig. 6) and the natural frequencies of the systems
(:func:`hslds.modes`) in one :class:`xarray.Dataset`; ``draw_figNN`` and
``claims_figNN`` read only that Dataset. ``figNN(**parameters)`` runs the three.

Choices the paper leaves open (PHYSICS.md §3), all arguments and labelled as assumptions
in the report (:data:`ASSUMPTIONS`):

* frequency grid: Omega in [0.05, 3] (118 uniform points) refined near the odd
  superharmonic resonances Omega = omega_lat / k, k = 3, 5, 7, of the lateral modes;
* H_z in {0, 0.5, 1} and D_r in {0.25, 0.5, 0.75};
* "QZS" is l_hat = 0.667 (k_lz = 0.0015), as in the paper's figures;
* the drawn curves are from rest (like the paper's ode45 runs); beside them, the envelope
  over the three protocols where they differ.

Non-periodic points are drawn as open circles with a bar spanning their spread of T
between RMS windows.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from types import SimpleNamespace

import numpy as np

from ...analysis.forced_response import TransmissibilityResult, transmissibility
from ...analysis.onset import REFINEMENT_SOLVER, REFINEMENT_TOL_DB
from ...analysis.onset import onset_frequency as _onset_frequency
from ...model import hslds_coefficients
from ...plotting import style_context
from ...results import PROTOCOLS as _PROTOCOLS
from ...solvers.timeint import ScipyReference, SteadyStateSettings
from ..raft import eccentric_excitation, standard_system, vertical_excitation
from . import _hb
from ._base import Claim, FigureResult, PaperFigure, decoded_attrs

__all__ = ["fig06", "fig07", "fig08", "fig09", "fig10", "fig11", "fig12", "fig13",
           "compute_fig06", "draw_fig06", "claims_fig06", "compute_study", "draw_study",
           "claims_study", "FIGURE_SPECS", "default_grid", "onset_frequency", "clear_cache",
           "ASSUMPTIONS", "DEFAULT_H_Z", "DEFAULT_D_R", "L_QZS", "L_VALUES",
           "PAPER_ONSET_PERCENT", "PROTOCOLS"]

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
#: PHYSICS.md §3: the QZS jump onset by protocol [%] ("about"), and its tolerance [points];
#: the expectation of a "differs" under the sweeps (not the paper's protocol)
QZS_ONSET_EXPECTED = {"rest": 77.0, "sweep-down": 78.0, "sweep-up": 68.0}
QZS_ONSET_TOL = 1.0
#: tolerance [points] of an onset percentage to the paper's and to sqrt(2 k_lz)
PAPER_ONSET_TOL = 0.5
LINEAR_ONSET_TOL = 0.5
#: tolerance [Omega] of the ELS onset to sqrt(2), and of onsets without a jump between
#: protocols
ELS_ONSET_TOL = 1e-4
#: the reference check of the QZS onsets: DOP853 rtol 1e-10 at onset -+ this [Omega]
ONSET_VERIFY_OFFSET = 5e-4
REFERENCE_SOLVER = ScipyReference(method="DOP853", rtol=1e-10)
#: relative widening of the x-beta mode pair within which one merged ELS T_x peak counts
#: as PHYSICS.md §3's "the two modes merge into one peak"
MODE_PEAK_TOL = 0.05
#: an envelope over protocols above the from-rest curve by more than this [dB] is reported
ENVELOPE_TOL_DB = 1.0
#: the protocols every curve is computed under (the drawn one first): the library's list
#: without the "linear" start, which is a solver aid rather than a physical history
PROTOCOLS = tuple(p for p in _PROTOCOLS if p != "linear")
ONSET_PROTOCOLS = PROTOCOLS
_DIRS = ("x", "y", "z")
_DOFS = ("x", "y", "z", "alpha", "beta", "gamma")
LHAT = r"$\hat{l}$"  # mathtext: the combining hat of "l̂" renders misplaced
_PROTO_WORDS = {"rest": "from rest", "sweep-up": "sweep up", "sweep-down": "sweep down",
                "linear": "from the linear steady state"}

#: what the paper does not state and the figures assume (shown as assumptions in the report)
ASSUMPTIONS = {
    "frequency grid": "Omega 0.05-3, 118 uniform points plus 33 points near Omega = 1/3, "
                      "1/5, 1/7 (not stated in the paper)",
    "protocol": "every point from rest, as the paper's ode45 runs (the paper does not say "
                "from which state, nor the transient and RMS window): transient from the "
                "slowest decay rate, RMS over whole periods, tol_db 0.01",
    "H_z": "Figs. 7-9: H_z = 0, 0.5, 1 (the paper does not list its values; PHYSICS.md §3)",
    "D_r": "Figs. 12-13: D_r = 0.25, 0.5, 0.75 (not listed; PHYSICS.md §3)",
    "QZS": "l_hat = 0.667 (k_lz = 0.0015), as the paper prints it, not exactly 2/3",
}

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
_CACHE_MAX = 160


def clear_cache():
    """Forget the transmissibility curves and HB branches memoised between figures."""
    _CACHE.clear()
    _hb.clear_hb_cache()


def _key(l_hat, H_z, D_r, exc, omega, protocol, solver, settings):
    return (float(l_hat), float(H_z), float(D_r), exc, omega.tobytes(), protocol,
            repr(solver), repr(settings))


#: the paper's excitation by name ("vertical": Eq. 14, else eccentric: Eq. 15), one helper
#: for the curves and the HB branches
_excitation = _hb.excitation_named


def _compute(job):
    l_hat, H_z, D_r, exc, omega, protocol, solver, settings = job
    system = standard_system(l_hat=l_hat, H_z=H_z, D_r=D_r)
    return transmissibility(system, _excitation(exc), omega, protocol=protocol, solver=solver,
                            settings=settings, multistability="off")


def _curves(jobs) -> list[TransmissibilityResult]:
    """Results for ``jobs`` (memoised). Sweeps run two at a time (the compiled sweep
    releases the GIL); "rest" points already run in parallel inside one call."""
    keys = [_key(*j) for j in jobs]
    todo = list({k: j for k, j in zip(keys, jobs, strict=True) if k not in _CACHE}.items())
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
    out = [_CACHE[k] for k in keys]
    while len(_CACHE) > _CACHE_MAX:
        _CACHE.pop(next(iter(_CACHE)))
    return out


def _settings(tol_db, settings):
    if settings is not None:
        return settings
    return SteadyStateSettings(tol_db=tol_db)


def _solver(solver):
    """The figures integrate with the library's default solver (``solver=None``: the one
    :func:`hslds.transmissibility` picks, attractor-safe by issue 10), so they follow it."""
    return solver


def _grid(omega):
    if omega is None:
        return default_grid()
    from ...analysis.linear import check_frequencies

    return np.sort(check_frequencies(omega))


def _check_protocol(protocol, name="protocol"):
    if protocol not in ("rest", "sweep-up", "sweep-down", "linear"):
        raise ValueError(f"parameter '{name}' = {protocol!r}: must be 'rest', 'sweep-up', "
                         "'sweep-down' or 'linear'")


def _protocols(protocol, protocols):
    _check_protocol(protocol)
    protos = tuple(dict.fromkeys([protocol, *protocols]))
    for p in protos:
        _check_protocol(p, "protocols")
    return protos


def _as_tuple(name, values):
    vals = tuple(float(v) for v in np.atleast_1d(np.asarray(values, dtype=float)))
    if not vals:
        raise ValueError(f"parameter '{name}' is empty: give at least one value")
    return vals


def onset_frequency(system, excitation, result, **kwargs):
    """Alias of :func:`hslds.analysis.onset.onset_frequency` (its former home)."""
    return _onset_frequency(system, excitation, result, **kwargs)


# ------------------------------------------------------------------ Dataset helpers
def _power_by_order(res: TransmissibilityResult):
    """Fractions of the oscillating power of the transmitted force in subharmonic
    (order < 1), fundamental (order 1) and superharmonic (order > 1) lines, (F, 3) each;
    NaN where the force is zero or the point is not periodic."""
    orders = res.harmonic_orders
    p = res.harmonics ** 2
    ac = orders > 0
    total = np.nansum(p[:, ac, :], axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        def frac(mask):
            return np.where(total > 0, np.nansum(p[:, mask, :], axis=1) / total, np.nan)

        sub = frac(ac & (orders < 1 - 1e-9))
        fund = frac(np.isclose(orders, 1.0))
        sup = frac(orders > 1 + 1e-9)
    hi = orders > 1 + 1e-9
    strongest = np.full(sub.shape, np.nan)
    if np.any(hi):
        q = np.where(np.isnan(p[:, hi, :]), -1.0, p[:, hi, :])
        strongest = np.where(np.max(q, axis=1) > 0, orders[hi][np.argmax(q, axis=1)], np.nan)
    bad = ~res.periodic | res.failed
    for a in (sub, fund, sup, strongest):
        a[bad] = np.nan
    return sub, fund, sup, strongest


def _curve_vars(results, lead):
    """Data variables of a stack of curves: dims ``lead + ("omega", "direction")``."""
    dims3 = (*lead, "omega", "direction")
    dims2 = (*lead, "omega")

    def st(get):
        return np.stack([get(r) for r in results])

    dom = st(lambda r: np.stack([r.dominant_harmonic(v)[0] for v in _DIRS], axis=-1))
    powers = [_power_by_order(r) for r in results]
    return {
        "T": (dims3, st(lambda r: r.db),
              {"units": "dB", "long_name": "force transmissibility (paper Eq. 12)"}),
        "spread": (dims3, st(lambda r: r.spread_db),
                   {"units": "dB", "long_name": "spread of T between RMS windows"}),
        "periodic": (dims2, st(lambda r: r.periodic).astype(np.int8),
                     {"units": "1", "long_name": "1 if the response is periodic"}),
        "failed": (dims2, st(lambda r: r.failed).astype(np.int8),
                   {"units": "1", "long_name": "1 if the integration failed (T is NaN)"}),
        "converged": (dims2, st(lambda r: r.converged).astype(np.int8),
                      {"units": "1", "long_name": "1 if converged to a periodic steady state"}),
        "period": (dims2, st(lambda r: r.period).astype(np.int64),
                   {"units": "1", "long_name": "k of a period-k response (0: none found)"}),
        "dominant_order": (dims3, dom,
                           {"units": "multiples of Omega",
                            "long_name": "order of the strongest transmitted-force line"}),
        "subharmonic_fraction": (dims3, np.stack([p[0] for p in powers]),
                                 {"units": "1", "long_name": "fraction of the oscillating "
                                  "power of F_t at orders < 1 (periodic points)"}),
        "fundamental_fraction": (dims3, np.stack([p[1] for p in powers]),
                                 {"units": "1", "long_name": "fraction at order 1"}),
        "superharmonic_fraction": (dims3, np.stack([p[2] for p in powers]),
                                   {"units": "1", "long_name": "fraction at orders > 1"}),
        "superharmonic_order": (dims3, np.stack([p[3] for p in powers]),
                                {"units": "multiples of Omega",
                                 "long_name": "order of the strongest line above Omega"}),
        "rhs_evaluations": (dims2, st(lambda r: r.nfev),
                            {"units": "1", "long_name": "right-hand-side evaluations"}),
        "steps": (dims2, st(lambda r: r.steps), {"units": "1", "long_name": "accepted steps"}),
        "transient_time": (dims2, st(lambda r: r.transient_time),
                           {"units": "time (1/omega_n)", "long_name": "transient integrated"}),
        "window_time": (dims2, st(lambda r: r.window_time),
                        {"units": "time (1/omega_n)", "long_name": "final RMS window"}),
    }


def _provenance(results, protocol, solver, settings, params):
    tot = {"steps": 0, "rejected_steps": 0, "rhs_evaluations": 0, "sample_evaluations": 0}
    for r in results:
        c = r.counters
        for k in tot:
            tot[k] += max(c[k], 0)
    return {
        "parameters": params,
        "protocol": protocol,
        "solver": (solver if solver is not None else results[0].solver).describe(),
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
        "assumptions": ASSUMPTIONS,
    }


def _modes_of(systems):
    """Natural frequencies (curve, mode) and kinetic-energy fractions (curve, dof, mode) of
    each system at rest (:func:`hslds.modes`)."""
    from ...analysis.linear import modes

    ms = [modes(s) for s in systems]
    return (np.stack([m.frequencies for m in ms]), np.stack([m.energy for m in ms]))


def _curve_view(ds, protocol, k, coord="curve"):
    """One curve of a Dataset as the attributes the claim helpers read."""
    sel = ds.sel(protocol=protocol).isel({coord: k})
    return SimpleNamespace(
        omega=ds["omega"].values, db=sel["T"].values, periodic=sel["periodic"].values > 0,
        failed=sel["failed"].values > 0, period=sel["period"].values,
        spread=sel["spread"].values, dominant=sel["dominant_order"].values,
        sub=sel["subharmonic_fraction"].values, sup=sel["superharmonic_fraction"].values,
        sup_order=sel["superharmonic_order"].values,
        protocol=protocol)


# ------------------------------------------------------------------ drawing helpers
def _l_label(lv):
    kind = "QZS " if lv == L_QZS else "ELS " if lv == 1.0 else ""
    return f"{kind}{LHAT} = {lv:g}"


def _panel(ax, curves, labels, d, title, ylabel=None, ds=None, curve_dim="curve"):
    """Curves of time integration along direction d; with the Dataset's HB branches
    (``ds``) the time-integration points are dots and each curve's branch is overlaid
    (stable solid, unstable dashed, bifurcations marked)."""
    handles = []
    for k, (res, lab) in enumerate(zip(curves, labels, strict=True)):
        order = np.argsort(res.omega)
        w = res.omega[order]
        y = res.db[order, d]
        hb = (ds is not None and "hb_status" in ds
              and str(ds["hb_status"].values[k]) != "not computed")
        (line,) = ax.plot(w, y, ".", ms=3.0, label=lab) if hb else ax.plot(w, y, label=lab)
        handles.append(line)
        if hb:
            _hb.draw_branch(ax, ds, curve_dim, k, d, line.get_color())
        bad = ~res.periodic[order] & np.isfinite(y)
        if np.any(bad):
            sp = np.nan_to_num(res.spread[order, d][bad])
            ax.errorbar(w[bad], y[bad], yerr=sp / 2, fmt="o", mfc="white", ms=3.5,
                        color=line.get_color(), elinewidth=0.8, capsize=1.5,
                        label="_nolegend_")
    ax.axhline(0.0, color="0.5", lw=0.6, ls=":")
    ax.set_xlabel("Ω")
    ax.set_ylabel(ylabel or f"T_{_DIRS[d]} [dB]")
    ax.set_title(title, loc="left")
    ax.set_xlim(0, max(float(r.omega.max()) for r in curves) * 1.01)
    return handles


def _nonperiodic_note(curves, labels):
    parts = []
    labels = [lab.replace(LHAT, "l_hat") for lab in labels]
    for res, lab in zip(curves, labels, strict=True):
        m = ~res.periodic & ~res.failed
        if np.any(m):
            w = res.omega[m]
            parts.append(f"{lab}: {int(m.sum())} non-periodic point(s), Ω {w.min():.3g}-"
                         f"{w.max():.3g}")
    return parts


def _figure(n_panels):
    from matplotlib.figure import Figure

    width = {1: 5.2, 2: 9.0, 3: 12.0}[n_panels]
    fig = Figure(figsize=(width, 3.9), layout="constrained")
    axes = fig.subplots(1, n_panels, squeeze=False)[0]
    return fig, list(axes)


# ------------------------------------------------------------------ claim helpers
def _fmt(x, nd=3):
    return "nan" if x is None or not np.isfinite(x) else f"{x:.{nd}g}"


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


def _check(ok: bool) -> str:
    return "passed" if ok else "failed"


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
    """Largest prominence [dB] of a T_d peak in [lo, hi] (0 if none), and the number of
    points of the band excluded as non-periodic or failed."""
    _, _, prom, _, excluded = _peaks(res, d, lo, hi, prominence=0.0)
    return (float(np.max(prom)) if prom.size else 0.0), excluded


def _secondary_peaks(res, d, prominence=1.0):
    """Peaks of T_d over the whole grid other than the primary (highest) one:
    ``(omega, T, prominence, primary_omega, excluded)``."""
    w, y, p, _, excl = _peaks(res, d, -np.inf, np.inf, prominence=prominence)
    if w.size == 0:
        return w, y, p, float("nan"), excl
    top = int(np.argmax(y))
    keep = np.arange(w.size) != top
    return w[keep], y[keep], p[keep], float(w[top]), excl


def _modes_with(freq, energy, dofs, share=0.5):
    """Natural frequencies whose kinetic energy is mostly (> share) in ``dofs``."""
    idx = [_DOFS.index(v) for v in dofs]
    e = energy[idx].sum(axis=0)
    return np.sort(freq[e > share])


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


def _harmonic_name(order):
    from ...analysis.forced_response import harmonic_name

    return harmonic_name(order) if np.isfinite(order) else "?"


def _eccentric_text():
    f = eccentric_excitation().force_magnitude
    return f"eccentric, Eq. (15), (f_x, f_y, f_z) = ({f[0]:g}, {f[1]:g}, {f[2]:g})"


def _damping_ratio(system):
    """xi of a paper-unit system: the summed z damping of its isolators (each xi/8)."""
    return float(np.sum(system.arrays[4][:, 2]))


def _high_frequency_level(res, d, lo=2.5):
    m = res.omega >= lo
    return float(np.nanmean(res.db[m, d])) if np.any(m) else float("nan")


def _proto_text(protocol, attrs, omega):
    sv = attrs["solver"]
    return (f"protocol {protocol}; {sv.get('solver', '?')} rtol={sv.get('rtol', '-')}; "
            f"tol_db={attrs['tol_db']}; {omega.size} points Ω {omega.min():.3g}-"
            f"{omega.max():.3g}")


def _model_text(attrs, excitation):
    sv = attrs["solver"]
    return (f"8-isolator raft (Eq. 11), cubic HSLDS law, {excitation}; steady-state time "
            f"integration, {sv.get('solver', '?')} rtol={sv.get('rtol', '-')}")


def _add_hb(ds, cases, excitation, curve_dim, solver, settings, on=True):
    """The Dataset with each case's HB branch (``hb_*``) and the rows of the
    non-periodic check (``np_*``) added (:mod:`._hb`); unchanged if ``on`` is False."""
    import xarray as xr

    if not on:
        return ds
    at = _hb.nonperiodic_omegas(ds, curve_dim)
    branches = _hb.hb_branches(cases, excitation, ds["omega"].values, at=at)
    new = _hb.hb_vars(branches, curve_dim)
    new.update(_hb.verify_rows(ds, branches, cases, excitation, curve_dim, solver,
                               settings))
    ds = ds.assign({k: xr.Variable(dims, arr, attrs) for k, (dims, arr, attrs)
                    in new.items()})
    ds.attrs["harmonic_balance"] = {
        "method": "hslds.harmonic_balance: " + _hb.HB_RANGE_NOTE + "; harmonics per point "
                  f"for T to {_hb.HB_TOL_DB:g} dB (at most {_hb.HB_MAX_HARMONICS}); "
                  "Floquet multipliers from the monodromy matrix; folds, branch points, "
                  "period doubling, Neimark-Sacker located; landing exactly on every "
                  "non-periodic grid frequency",
        "omega_range": [float(ds["omega"].values.max()), float(ds["omega"].values.min())],
        "elapsed_s": float(np.nansum(ds["hb_elapsed"].values)),
        "not_computed": int(np.sum(ds["hb_status"].values == "not computed")),
    }
    return ds


# ------------------------------------------------------------------ Fig. 6
def compute_fig06(l_hat=L_VALUES, *, protocol="rest", onset_protocols=ONSET_PROTOCOLS,
                  omega=None, solver=None, tol_db=0.01, settings=None,
                  refinement_solver=None, verify=(L_QZS,), reference_solver=None,
                  verify_offset=ONSET_VERIFY_OFFSET, harmonic_balance=True):
    """Paper Fig. 6 data: T_z under vertical excitation (Eq. 14) and the onsets.

    Parameters
    ----------
    l_hat : sequence of float
        Compression factors; the last must be 1 (the ELS, reference of the onsets).
    protocol : str
        Protocol of the drawn curves ("rest" as the paper).
    onset_protocols : sequence of str
        Further protocols for which the curves and onsets (T_z = 0 dB) are computed.
    omega : array_like, optional
        Frequency grid (default :func:`default_grid`).
    solver, tol_db, settings :
        Passed to :func:`hslds.transmissibility` for the curves.
    refinement_solver :
        The onset refinement's solver (default
        :data:`hslds.analysis.onset.REFINEMENT_SOLVER`); both ends of every bracket are
        computed with it.
    verify : sequence of float
        Compression factors whose onsets are checked against ``reference_solver``
        (default DOP853 rtol 1e-10) at onset -+ ``verify_offset`` from the same initial
        states.
    harmonic_balance : bool
        Also continue each case's branch by harmonic balance (``hb_*`` variables, drawn
        over the time-integration points; :mod:`hslds.paper.figures._hb`).

    Returns
    -------
    xarray.Dataset
        ``T`` (protocol, l_hat, omega, direction) and its evidence, ``onset``,
        ``onset_bracket``, ``onset_status``, ``reference_T`` and ``reference_agrees``
        (protocol, l_hat), provenance in the attributes.
    """
    import xarray as xr

    protos = _protocols(protocol, onset_protocols)
    ls = _as_tuple("l_hat", l_hat)
    if ls[-1] != 1.0:
        raise ValueError(f"parameter 'l_hat' = {ls}: the last value must be 1.0 (the ELS, "
                         "whose onset Omega_4 is the reference of the percentages)")
    w = _grid(omega)
    solver = _solver(solver)
    settings = _settings(tol_db, settings)
    ref_solver = REFINEMENT_SOLVER if refinement_solver is None else refinement_solver
    check_solver = REFERENCE_SOLVER if reference_solver is None else reference_solver
    verify = tuple(float(v) for v in verify)
    jobs = [(lv, 1.0, 0.5, "vertical", w, p, solver, settings) for p in protos for lv in ls]
    res = _curves(jobs)
    by = {(j[5], j[0]): r for j, r in zip(jobs, res, strict=True)}
    exc = vertical_excitation()
    P, L = len(protos), len(ls)
    onset = np.full((P, L), np.nan)
    bracket = np.full((P, L, 2), np.nan)
    evals = np.zeros((P, L), dtype=np.int64)
    rounds = np.zeros((P, L), dtype=np.int64)
    status = np.full((P, L), "", dtype=object)
    status_text = np.full((P, L), "", dtype=object)
    ref_T = np.full((P, L, 2), np.nan)
    ref_w = np.full((P, L, 2), np.nan)
    ref_ok = np.full((P, L), -1, dtype=np.int8)
    for a, p in enumerate(protos):
        for b, lv in enumerate(ls):
            chk = check_solver if any(math.isclose(lv, v) for v in verify) else None
            o = _onset_frequency(standard_system(l_hat=lv), exc, by[(p, lv)],
                                 solver=ref_solver, verify_with=chk,
                                 verify_offset=verify_offset)
            onset[a, b], bracket[a, b] = o.onset, o.bracket
            evals[a, b], rounds[a, b] = o.evaluations, o.rounds
            status[a, b], status_text[a, b] = o.status, o.status_text
            if "db_low" in o.reference:
                ref_T[a, b] = (o.reference["db_low"], o.reference["db_high"])
                ref_w[a, b] = (o.reference["omega_low"], o.reference["omega_high"])
                ref_ok[a, b] = int(o.reference["agrees"])
            elif chk is not None:
                ref_ok[a, b] = 0
    data = _curve_vars([by[(p, lv)] for p in protos for lv in ls], ("curve",))
    shaped = {}
    for name, (dims, arr, attrs) in data.items():
        shaped[name] = (("protocol", "l_hat", *dims[1:]),
                        arr.reshape(P, L, *arr.shape[1:]), attrs)
    k_lz = np.array([hslds_coefficients(lv)[0] for lv in ls])
    params = {"l_hat": list(ls), "H_z": 1.0, "D_r": 0.5,
              "xi": _damping_ratio(standard_system(l_hat=ls[-1], H_z=1.0, D_r=0.5)),
              "excitation": f"vertical, Eq. (14), f_z = {exc.force_magnitude[2]:g}"}
    attrs = _provenance(res, protocol, solver, settings, params)
    attrs.update({
        "figure": 6, "protocols": list(protos), "drawn_protocol": protocol,
        "onset_method": ("T_z = 0 dB crossing located on the grid recomputed with the "
                         "refinement solver, refined 3 times on 12 points (both bracket ends "
                         "from the refinement solver, sweeps re-swept from the refinement "
                         "sweep's state at the bracket entry), then linear interpolation in "
                         "dB (hslds.analysis.onset.onset_frequency)"),
        "refinement_solver": ref_solver.describe(),
        "refinement_tol_db": REFINEMENT_TOL_DB,
        "reference_solver": check_solver.describe(),
        "verify_offset": float(verify_offset),
        "onset_refinement_evaluations": int(evals.sum()),
    })
    ds = xr.Dataset(
        {**shaped,
         "onset": (("protocol", "l_hat"), onset,
                   {"units": "1", "long_name": "Omega at T_z = 0 dB (refined)"}),
         "onset_bracket": (("protocol", "l_hat", "bound"), bracket,
                           {"units": "1", "long_name": "final bracket of the onset"}),
         "onset_evaluations": (("protocol", "l_hat"), evals,
                               {"units": "1", "long_name": "points integrated by the "
                                "refinement solver"}),
         "onset_rounds": (("protocol", "l_hat"), rounds,
                          {"units": "1", "long_name": "refinement rounds completed"}),
         "onset_status": (("protocol", "l_hat"), status.astype(str),
                          {"units": "1", "long_name": "result status of the onset"}),
         "onset_status_text": (("protocol", "l_hat"), status_text.astype(str),
                               {"units": "1", "long_name": "the refinement in words"}),
         "reference_omega": (("protocol", "l_hat", "bound"), ref_w,
                             {"units": "1", "long_name": "onset -+ verify_offset"}),
         "reference_T": (("protocol", "l_hat", "bound"), ref_T,
                         {"units": "dB", "long_name": "T_z by the reference solver at "
                          "reference_omega, same initial states"}),
         "reference_agrees": (("protocol", "l_hat"), ref_ok,
                              {"units": "1", "long_name": "1 if the reference crosses 0 dB "
                               "inside onset -+ verify_offset, 0 if not, -1 not checked"}),
         "k_lz": ("l_hat", k_lz, {"units": "1", "long_name": "linear stiffness k_lz"}),
         "paper_onset_percent": ("l_hat", np.array([PAPER_ONSET_PERCENT.get(lv, np.nan)
                                                    for lv in ls]),
                                 {"units": "%", "long_name": "paper: (Omega_4 - Omega_i) / "
                                  "Omega_4"})},
        coords={"protocol": list(protos), "l_hat": list(ls),
                "omega": ("omega", w, {"units": "1", "long_name": "Omega = omega/omega_n"}),
                "direction": list(_DIRS), "bound": ["low", "high"]},
        attrs=attrs)
    ds["onset_percent"] = (("protocol", "l_hat"), _onset_percent(ds),
                           {"units": "%", "long_name": "(Omega_4 - Omega_i) / Omega_4"})
    return _add_hb(ds, [(lv, 1.0, 0.5) for lv in ls], "vertical", "l_hat", solver, settings,
                   harmonic_balance)


def _onset_percent(ds):
    on = ds["onset"].values
    return 100.0 * (on[:, -1:] - on) / on[:, -1:]


def _fig06_curves(ds, protocol):
    return [_curve_view(ds, protocol, k, coord="l_hat") for k in range(ds.sizes["l_hat"])]


def draw_fig06(ds):
    """Paper Fig. 6 from its Dataset: T_z per l_hat (drawn protocol), the QZS under the
    other protocols, the onsets marked."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    attrs = decoded_attrs(ds)
    protocol = attrs.get("drawn_protocol", str(ds["protocol"].values[0]))
    protos = [str(p) for p in ds["protocol"].values]
    ls = [float(v) for v in ds["l_hat"].values]
    onsets = ds["onset"].values
    percent = _onset_percent(ds)
    a0 = protos.index(protocol)
    with style_context():
        fig = Figure(figsize=(7.6, 3.9), layout="constrained")
        ax, side = fig.subplots(1, 2, gridspec_kw={"width_ratios": [3.0, 1.15]})
        side.axis("off")
        curves = _fig06_curves(ds, protocol)
        handles = _panel(ax, curves, [_l_label(lv) for lv in ls], 2, "", "T_z [dB]",
                         ds=ds, curve_dim="l_hat")
        for b, h in enumerate(handles):
            if np.isfinite(onsets[a0, b]):
                ax.plot([onsets[a0, b]], [0.0], "X", color=h.get_color(), ms=5,
                        label="_nolegend_")
        if L_QZS in ls:
            # the sweeps as open triangles pointing the sweep's way: they sit on the HB
            # branch's stable parts up to its folds
            styles = {"sweep-up": ">", "sweep-down": "<", "rest": "s"}
            b = ls.index(L_QZS)
            for p in protos:
                if p == protocol:
                    continue
                c = _curve_view(ds, p, b, coord="l_hat")
                o = np.argsort(c.omega)
                handles += ax.plot(c.omega[o], c.db[o, 2], styles.get(p, "s"), mfc="none",
                                   ms=3.5, mew=0.7, color=handles[b].get_color(),
                                   label=f"{LHAT} = {L_QZS:g}, {_PROTO_WORDS[p]}")
        txt = ["onset Ω_i, (Ω_4-Ω_i)/Ω_4", f"{_PROTO_WORDS[protocol]} [paper]:"]
        for b, lv in enumerate(ls[:-1]):
            pp = PAPER_ONSET_PERCENT.get(lv)
            txt.append(f"{LHAT}={lv:g}: Ω={onsets[a0, b]:.4f}, {percent[a0, b]:.1f}%"
                       + (f" [{pp}%]" if pp is not None else ""))
        txt.append(f"ELS: Ω_4={onsets[a0, -1]:.4f}")
        if L_QZS in ls and len(protos) > 1:
            b = ls.index(L_QZS)
            txt.append("QZS (jump) by protocol:")
            txt += [f"{_PROTO_WORDS[p]}: Ω={onsets[a, b]:.4f}, {percent[a, b]:.1f}%"
                    for a, p in enumerate(protos)]
        onset_marker = Line2D([], [], marker="X", ls="none", color="0.3", ms=5,
                              label="onset (T_z = 0 dB)")
        side.legend(handles=handles + [onset_marker], loc="upper left", fontsize=7,
                    frameon=False)
        hb_h, hb_l = _hb.hb_legend_handles(ds)
        if hb_h:
            ax.legend(hb_h, hb_l, loc="lower left", fontsize=7, frameon=False)
        side.text(0.0, 0.0, "\n".join(txt), transform=side.transAxes, ha="left",
                  va="bottom", fontsize=7, bbox={"fc": "white", "ec": "0.8", "lw": 0.5})
        ax.set_title(f"Fig. 6: T_z, vertical excitation (Eq. 14), {_PROTO_WORDS[protocol]}",
                     loc="left")
    return fig


def claims_fig06(ds):
    """The paper's statements about Fig. 6 and our checks, from the Dataset alone."""
    attrs = decoded_attrs(ds)
    protos = [str(p) for p in ds["protocol"].values]
    ls = [float(v) for v in ds["l_hat"].values]
    w = ds["omega"].values
    onsets = ds["onset"].values
    brackets = ds["onset_bracket"].values
    st_text = ds["onset_status_text"].values
    percent = _onset_percent(ds)
    model = _model_text(attrs, "vertical excitation Eq. (14)")
    ref_model = ("onset refined with " + str(attrs.get("refinement_solver", {}).get("solver"))
                 + f" rtol={attrs.get('refinement_solver', {}).get('rtol')}, no transient "
                 "relaxation")
    claims = []
    for a, p in enumerate(protos):
        on = onsets[a]
        paper_cond = p == "rest"
        setting = _PROTO_WORDS[p]
        ptxt = _proto_text(p, attrs, w)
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
            tolerance="strict order of the refined onsets (brackets <= 1e-4 wide)",
            fails_if="an onset is missing (NaN) or the order breaks",
            model=f"{model}; {ref_model}", setting=setting, paper_conditions=paper_cond,
            protocol=ptxt))
        for b, lv in enumerate(ls[:-1]):
            pp = PAPER_ONSET_PERCENT.get(lv)
            if pp is None:
                continue
            # the weakly nonlinear onsets have no jump: one protocol is the paper's claim,
            # the others are copies (checked for equality below, not counted)
            if lv != L_QZS and p != "rest":
                continue
            ours = float(percent[a, b])
            k_lz = float(ds["k_lz"].values[b])
            if lv == L_QZS:
                expected = QZS_ONSET_EXPECTED.get(p) if p != "rest" else None
                tol_exp = QZS_ONSET_TOL
                why = ("QZS: the onset is a jump frequency that depends on the initial "
                       "conditions and sweep direction (PHYSICS.md §3)"
                       + (f"; expectation for {setting} from PHYSICS.md §3 (from rest about "
                          "77 %, sweep down about 78 %, sweep up about 68 %): "
                          f"{_fmt(expected, 3)} %" if expected is not None else
                          "; from rest is the paper's protocol, so no other expectation "
                          "can make it 'differs'"))
            else:
                expected = (100 * (math.sqrt(2) - math.sqrt(2 * k_lz)) / math.sqrt(2)
                            if k_lz > 0 else None)
                tol_exp = LINEAR_ONSET_TOL
                why = (f"nearly linear: expectation sqrt(2 k_lz) = {math.sqrt(2 * k_lz):.4f}, "
                       f"i.e. {_fmt(expected, 3)} % below the ELS (PHYSICS.md §3; the paper's "
                       "value is about one point higher, most likely read off its plot)")
            verdict, note = _verdict(ours, pp, PAPER_ONSET_TOL, expected, tol_exp)
            lo, hi = brackets[a, b]
            claims.append(Claim(
                id=f"fig06.onset_l{lv:g}.{p}",
                statement=f"(Omega_4 - Omega_i)/Omega_4 = {pp} % for l_hat = {lv:g}",
                paper=f"{pp} %",
                ours=(f"{_fmt(ours, 3)} % (Omega = {_fmt(onsets[a, b], 5)} in [{lo:.6f}, "
                      f"{hi:.6f}], Omega_4 = {_fmt(onsets[a, -1], 5)}); onset {st_text[a, b]}"),
                verdict=verdict,
                explanation=f"{why}; {note}",
                tolerance=(f"{PAPER_ONSET_TOL:g} points to the paper"
                           + (f", {tol_exp:g} points to the expectation"
                              if expected is not None else "")),
                fails_if=(f"ours more than {PAPER_ONSET_TOL:g} points from {pp} %"
                          + (f" and more than {tol_exp:g} from {_fmt(expected, 3)} %"
                             if expected is not None else "") + ", or no onset found"),
                model=f"{model}; {ref_model}", setting=setting, paper_conditions=paper_cond,
                protocol=ptxt,
                difference="" if not np.isfinite(ours) else f"{ours - pp:+.1f} points"))
    # --- consistency checks (not counted)
    j4 = len(ls) - 1
    dev = np.abs(onsets[:, j4] - math.sqrt(2))
    claims.append(Claim(
        id="fig06.els_onset",
        kind="consistency check",
        statement="The ELS (l_hat = 1) starts to isolate at Omega_4 = sqrt(2) under every "
                  "protocol (linear theory, any damping).",
        paper="Omega_4 = sqrt(2) = 1.414214",
        ours="; ".join(f"{_PROTO_WORDS[p]} {_fmt(onsets[a, j4], 7)}"
                       for a, p in enumerate(protos)),
        verdict=_check(bool(np.all(np.isfinite(dev)) and np.all(dev <= ELS_ONSET_TOL))),
        explanation="closed form: the z motion of the ELS under Eq. (14) is a linear single "
                    "DOF; |1 + i xi Omega| = |1 - Omega^2 + i xi Omega| at Omega^2 = 2 for any "
                    "damping xi",
        tolerance=f"|Omega_4 - sqrt(2)| <= {ELS_ONSET_TOL:g}",
        fails_if=f"any protocol's ELS onset off sqrt(2) by more than {ELS_ONSET_TOL:g}",
        model=f"{model}; {ref_model}", setting="every protocol",
        difference=f"max {float(np.nanmax(dev)) if np.any(np.isfinite(dev)) else float('nan'):.1e}",
        protocol=", ".join(protos)))
    weak = [b for b, lv in enumerate(ls) if lv != L_QZS]
    if len(protos) > 1 and weak:
        spread = np.nanmax(onsets[:, weak], axis=0) - np.nanmin(onsets[:, weak], axis=0)
        ok = bool(np.all(np.isfinite(onsets[:, weak])) and np.all(spread <= ELS_ONSET_TOL))
        claims.append(Claim(
            id="fig06.onset_protocol_independent",
            kind="consistency check",
            statement="Without a jump (l_hat = " + ", ".join(f"{ls[b]:g}" for b in weak)
                      + ") the onset is the same under every protocol.",
            paper="(not stated in the paper: an expectation for a response without "
                  "coexisting states)",
            ours="; ".join(f"l_hat={ls[b]:g}: spread {spread[k]:.1e}"
                           for k, b in enumerate(weak)),
            verdict=_check(ok),
            explanation="a response curve without folds has one steady state per Omega, so "
                        "rest and both sweeps must reach it",
            tolerance=f"max - min over protocols <= {ELS_ONSET_TOL:g} in Omega",
            fails_if="the onsets of the protocols differ by more than the tolerance",
            model=f"{model}; {ref_model}", setting="every protocol",
            protocol=", ".join(protos)))
    if L_QZS in ls:
        b = ls.index(L_QZS)
        rs = attrs.get("reference_solver", {})
        for a, p in enumerate(protos):
            agrees = int(ds["reference_agrees"].values[a, b])
            if agrees < 0:
                continue
            rw = ds["reference_omega"].values[a, b]
            rT = ds["reference_T"].values[a, b]
            off = float(attrs.get("verify_offset", ONSET_VERIFY_OFFSET))
            claims.append(Claim(
                id=f"fig06.qzs_onset_reference.{p}",
                kind="consistency check",
                statement=f"The QZS onset ({_PROTO_WORDS[p]}) is confirmed by a tight "
                          "reference integration from the same initial states.",
                paper=f"T_z >= 0 dB at onset - {off:g}, < 0 dB at onset + {off:g}",
                ours=(f"onset {_fmt(onsets[a, b], 6)}; {rs.get('solver')} "
                      f"{rs.get('method', '')} rtol={rs.get('rtol')}: T_z = {rT[0]:+.2f} dB "
                      f"at {rw[0]:.5f}, {rT[1]:+.2f} dB at {rw[1]:.5f}"
                      if np.all(np.isfinite(rT)) else "reference not available"),
                verdict=_check(agrees == 1),
                explanation="the reference integrates the same equations with DOP853 at "
                            "rtol 1e-10 (scipy), from rest or, for a sweep, from the "
                            "refinement sweep's state at its last point before the check",
                tolerance=f"+-{off:g} in Omega",
                fails_if="the reference does not cross 0 dB between onset -+ the tolerance",
                model=f"{model}; reference {rs.get('solver')} {rs.get('method', '')}",
                setting=_PROTO_WORDS[p], protocol=_proto_text(p, attrs, w)))
    # --- the paper's explanation of Fig. 6: "the proportion of the subharmonic solution
    # increases with decreasing l_hat" (text after Eq. 15), from the harmonic content
    a = protos.index("rest") if "rest" in protos else 0
    sub, sup, top = [], [], []
    for b in range(len(ls)):
        c = _curve_view(ds, protos[a], b, coord="l_hat")
        s, u = c.sub[:, 2], c.sup[:, 2]
        sub.append(float(np.nanmax(s)) if np.any(np.isfinite(s)) else float("nan"))
        sup.append(float(np.nanmax(u)) if np.any(np.isfinite(u)) else float("nan"))
        k = int(np.nanargmax(u)) if np.any(np.isfinite(u)) else -1
        top.append((float(c.omega[k]), _harmonic_name(c.sup_order[k, 2]),
                    int(c.period[k])) if k >= 0 else (float("nan"), "?", 0))
    order = np.argsort(ls)  # increasing l_hat
    sub_o, sup_o = np.array(sub)[order], np.array(sup)[order]
    finite = bool(np.all(np.isfinite(sub_o)) and np.all(np.isfinite(sup_o)))
    sub_grows = finite and bool(np.all(np.diff(sub_o) <= 1e-3)) and sub_o[0] >= 0.01
    sup_grows = finite and bool(np.all(np.diff(sup_o) <= 1e-3)) and sup_o[0] >= 0.01
    if sub_grows:
        verdict, note = "reproduced", "subharmonic power >= 1 % and growing as l_hat decreases"
    elif finite and np.all(sub_o < 0.01) and sup_grows:
        verdict, note = "differs", ("no subharmonic power (< 1 % at every periodic point): "
                                    "the power beyond the fundamental is superharmonic and "
                                    "grows as l_hat decreases (PHYSICS.md §3: odd "
                                    "superharmonics)")
    else:
        verdict, note = "not reproduced", "neither subharmonic nor superharmonic growth"
    claims.append(Claim(
        id="fig06.subharmonic_proportion",
        statement="The proportion of the subharmonic solution increases with decreasing "
                  "l_hat (the paper's explanation of Fig. 6).",
        paper="subharmonic content grows as l_hat decreases",
        ours="; ".join(
            f"l_hat={ls[b]:g}: subharmonic {100 * sub[b]:.2g} %, superharmonic up to "
            f"{100 * sup[b]:.2g} % (largest at Ω={top[b][0]:.3g}, strongest line {top[b][1]}, "
            f"period {top[b][2]})" for b in range(len(ls))),
        verdict=verdict,
        explanation=("largest fraction over the periodic points of the oscillating power of "
                     "F_tz at orders < 1 (subharmonic) and > 1 (superharmonic), "
                     f"{_PROTO_WORDS[protos[a]]}; {note}"),
        tolerance="1 % of the oscillating power; monotone within 0.1 %",
        fails_if="neither the subharmonic nor the superharmonic fraction reaches 1 % and "
                 "grows monotonically as l_hat decreases",
        model=model, setting=_PROTO_WORDS[protos[a]], paper_conditions=protos[a] == "rest",
        protocol=_proto_text(protos[a], attrs, w)))
    # --- harmonic balance against time integration (consistency checks)
    labels = [_l_label(lv).replace(LHAT, "l_hat") for lv in ls]
    ptxt = _proto_text("rest", attrs, w)
    claims += _hb.jump_claims(ds, 6, "l_hat", labels, model, ptxt)
    claims += _hb.nonperiodic_claim(ds, 6, "l_hat", labels, model, ptxt)
    return claims


def _title06(ds):
    return "T_z for various l_hat (vertical excitation)"


FIG06 = PaperFigure(6, _CAPTIONS[6], compute_fig06, draw_fig06, claims_fig06, _title06)


def fig06(l_hat=L_VALUES, *, protocol="rest", onset_protocols=ONSET_PROTOCOLS, omega=None,
          solver=None, tol_db=0.01, settings=None, **kwargs) -> FigureResult:
    """Paper Fig. 6: T_z under vertical excitation (Eq. 14) for several l_hat.

    :func:`compute_fig06` (its parameters), :func:`draw_fig06`, :func:`claims_fig06`.

    Returns
    -------
    FigureResult
        Data: T_z per (protocol, l_hat, omega), the onsets and percentages; claims on
        the onsets (PHYSICS.md §3: 0.8 and 0.9 are near sqrt(2 k_lz); the QZS onset is a
        jump frequency that depends on the protocol).
    """
    return FIG06(l_hat=l_hat, protocol=protocol, onset_protocols=onset_protocols,
                 omega=omega, solver=solver, tol_db=tol_db, settings=settings, **kwargs)


# ------------------------------------------------------------------ Figs. 7-13
_STUDY = {7: ("H_z", L_QZS), 8: ("H_z", 0.8), 9: ("H_z", 0.9), 10: ("l_hat", None),
          11: ("l_hat", None), 12: ("D_r", L_QZS), 13: ("D_r", 0.8)}


def compute_study(number, cases, *, protocol="rest", protocols=PROTOCOLS, omega=None,
                  solver=None, tol_db=0.01, settings=None, harmonic_balance=True):
    """Data of one parameter study of Figs. 7-13 (eccentric excitation, Eq. 15).

    Parameters
    ----------
    number : int
        The figure (7-13).
    cases : sequence of (l_hat, H_z, D_r)
        The curves.
    protocol : str
        The drawn protocol ("rest", as the paper).
    protocols : sequence of str
        Further protocols computed for the envelope (rest, sweep up, sweep down).
    omega, solver, tol_db, settings :
        As for :func:`hslds.transmissibility`.
    harmonic_balance : bool
        Also continue each case's branch by harmonic balance (``hb_*``, ``np_*``).

    Returns
    -------
    xarray.Dataset
        ``T`` (protocol, curve, omega, direction) with its evidence, ``mode_frequency``
        (curve, mode) and ``mode_energy`` (curve, dof, mode) of each system at rest; the
        HB branch of each case (``hb_omega``, ``hb_T``, ``hb_stable``, bifurcations) and
        the non-periodic check's rows (``np_*``).
    """
    import xarray as xr

    coord, paper_l = _STUDY[number]
    protos = _protocols(protocol, protocols)
    w = _grid(omega)
    solver = _solver(solver)
    settings = _settings(tol_db, settings)
    cases = [tuple(float(v) for v in c) for c in cases]
    jobs = [(lv, h, dr, "eccentric", w, p, solver, settings) for p in protos
            for lv, h, dr in cases]
    res = _curves(jobs)
    P, C = len(protos), len(cases)
    data = _curve_vars(res, ("curve",))
    shaped = {name: (("protocol", "curve", *dims[1:]), arr.reshape(P, C, *arr.shape[1:]),
                     attrs) for name, (dims, arr, attrs) in data.items()}
    systems = [standard_system(l_hat=lv, H_z=h, D_r=dr) for lv, h, dr in cases]
    freq, energy = _modes_of(systems)
    values = [c[("l_hat", "H_z", "D_r").index(coord)] for c in cases]
    params = {"l_hat": [c[0] for c in cases], "H_z": [c[1] for c in cases],
              "D_r": [c[2] for c in cases], "xi": _damping_ratio(systems[0]),
              "excitation": _eccentric_text()}
    drawn = [r for j, r in zip(jobs, res, strict=True) if j[5] == protocol]
    attrs = _provenance(drawn, protocol, solver, settings, params)
    attrs.update({"figure": int(number), "protocols": list(protos),
                  "drawn_protocol": protocol, "study": coord,
                  "paper_l_hat": paper_l if paper_l is not None else "",
                  "directions": list(_DIRS if number not in (10, 11) else ("x", "y"))})
    labels = [_l_label(v) if coord == "l_hat" else f"{coord} = {v:g}" for v in values]
    notes = _nonperiodic_note(drawn, labels)
    if notes:
        attrs["non_periodic"] = "; ".join(notes)
    ds = xr.Dataset(
        {**shaped,
         "mode_frequency": (("curve", "mode"), freq,
                            {"units": "1", "long_name": "undamped natural frequency at rest "
                             "(hslds.modes), Omega"}),
         "mode_energy": (("curve", "dof", "mode"), energy,
                         {"units": "1", "long_name": "kinetic-energy fraction of each mode"}),
         "l_hat": ("curve", np.array([c[0] for c in cases]), {"units": "1"}),
         "H_z": ("curve", np.array([c[1] for c in cases]), {"units": "1"}),
         "D_r": ("curve", np.array([c[2] for c in cases]), {"units": "1"})},
        coords={"protocol": list(protos),
                "curve": ("curve", np.asarray(values, dtype=float), {"long_name": coord}),
                "omega": ("omega", w, {"units": "1", "long_name": "Omega = omega/omega_n"}),
                "direction": list(_DIRS), "mode": np.arange(1, 7), "dof": list(_DOFS)},
        attrs=attrs)
    return _add_hb(ds, cases, "eccentric", "curve", solver, settings, harmonic_balance)


def _labels(ds):
    attrs = decoded_attrs(ds)
    coord = attrs["study"]
    vals = [float(v) for v in ds["curve"].values]
    if coord == "l_hat":
        return [_l_label(v) for v in vals]
    return [f"{coord} = {v:g}" for v in vals]


def _study_title(ds):
    attrs = decoded_attrs(ds)
    coord = attrs["study"]
    l0, h0, d0 = (float(ds[v].values[0]) for v in ("l_hat", "H_z", "D_r"))
    dirs = attrs["directions"]
    what = ", ".join(f"T_{v}" for v in dirs)
    fixed = {"H_z": f"l_hat = {l0:g}", "l_hat": f"H_z = {h0:g}", "D_r": f"l_hat = {l0:g}"}
    return f"{what} for various {coord}, {fixed[coord]}" + (f", D_r = {d0:g}"
                                                           if coord == "H_z" else "")


def _envelope(ds, k, d):
    """(lower, upper) over the protocols of curve k, direction d, and the protocol giving
    the upper one, per omega (NaN where no protocol has a finite T)."""
    T = ds["T"].values[:, k, :, d]
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            lo, hi = np.nanmin(T, axis=0), np.nanmax(T, axis=0)
    arg = np.where(np.all(np.isnan(T), axis=0), -1,
                   np.argmax(np.where(np.isnan(T), -np.inf, T), axis=0))
    return lo, hi, arg


def draw_study(ds):
    """One figure of Figs. 7-13 from its Dataset: the drawn protocol's curves per
    direction, the envelope over protocols where it differs, non-periodic points."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    attrs = decoded_attrs(ds)
    protocol = attrs["drawn_protocol"]
    dirs = attrs["directions"]
    labels = _labels(ds)
    C = ds.sizes["curve"]
    curves = [_curve_view(ds, protocol, k) for k in range(C)]
    with style_context():
        fig, axes = _figure(len(dirs))
        any_env = False
        for i, ax in enumerate(axes):
            d = _DIRS.index(dirs[i])
            handles = _panel(ax, curves, labels, d, f"({'abc'[i]}) T_{dirs[i]}", ds=ds)
            if ds.sizes["protocol"] > 1:
                for k, h in enumerate(handles):
                    lo, hi, _ = _envelope(ds, k, d)
                    differs = np.isfinite(lo) & np.isfinite(hi) & (hi - lo > 0.1)
                    if np.any(differs):
                        any_env = True
                        w = ds["omega"].values
                        ax.fill_between(w, lo, hi, where=differs, color=h.get_color(),
                                        alpha=0.25, lw=0, interpolate=False)
        hs, ls_ = axes[0].get_legend_handles_labels()
        if any(np.any(~c.periodic & ~c.failed) for c in curves):
            hs.append(Line2D([], [], marker="o", mfc="white", color="0.3", ls="none", ms=4))
            ls_.append("not periodic (bar: spread)")
        if any_env:
            hs.append(Patch(color="0.5", alpha=0.35, lw=0))
            ls_.append("range over " + ", ".join(_PROTO_WORDS[str(p)]
                                                 for p in ds["protocol"].values))
        hb_h, hb_l = _hb.hb_legend_handles(ds)
        # upper right: above the isolation range, clear of the resonances and loops
        axes[0].legend(hs + hb_h, ls_ + hb_l, fontsize=7, loc="upper right")
        fig.suptitle(f"Fig. {attrs['figure']}: {_study_title(ds)}, eccentric excitation "
                     f"(Eq. 15), curves {_PROTO_WORDS[protocol]}", fontsize=9)
    return fig


def _extrapolation(number, ds, claim_id, statement, explanation):
    """Label a claim evaluated away from the paper's parameters."""
    _, paper_l = _STUDY[number]
    l0 = float(ds["l_hat"].values[0])
    if paper_l is None or math.isclose(l0, paper_l, abs_tol=1e-9):
        return claim_id, statement, explanation, True
    return (claim_id + ".extrapolated",
            f"[extrapolated (not the paper's parameters): l_hat = {l0:g}, the paper's Fig. "
            f"{number} has {paper_l:g}] " + statement,
            explanation + f"; extrapolated: the paper's statement applied to l_hat = {l0:g}",
            False)


def _nearest_mode(freq, energy, omega):
    """Text: the natural frequency nearest ``omega`` and the DOFs carrying its energy."""
    j = int(np.argmin(np.abs(freq - omega)))
    e = energy[:, j]
    top = [(_DOFS[i], e[i]) for i in np.argsort(e)[::-1][:2] if e[i] > 0.1]
    return float(freq[j]), "+".join(n for n, _ in top)


def _envelope_claim(ds, number, model, ptxt):
    """Consistency check: is the drawn (from-rest) curve the worst case over protocols?"""
    attrs = decoded_attrs(ds)
    protocol = attrs["drawn_protocol"]
    protos = [str(p) for p in ds["protocol"].values]
    a0 = protos.index(protocol)
    w = ds["omega"].values
    labels = [lab.replace(LHAT, "l_hat") for lab in _labels(ds)]
    found, worst = [], (0.0, "")
    for k in range(ds.sizes["curve"]):
        for v in attrs["directions"]:
            d = _DIRS.index(v)
            T = ds["T"].values[:, k, :, d]
            sp = np.nan_to_num(ds["spread"].values[:, k, :, d])
            base = T[a0]
            excess = np.full(w.size, -np.inf)
            which = np.full(w.size, -1)
            for a in range(len(protos)):
                if a == a0:
                    continue
                e = T[a] - base - 0.5 * (sp[a] + sp[a0])
                e = np.where(np.isfinite(e), e, -np.inf)
                better = e > excess
                excess = np.where(better, e, excess)
                which = np.where(better, a, which)
            over = np.flatnonzero(excess > ENVELOPE_TOL_DB)
            if over.size == 0:
                continue
            i = over[int(np.argmax(excess[over]))]
            groups = np.split(over, np.flatnonzero(np.diff(over) > 1) + 1)
            ranges = ", ".join(f"{w[g[0]]:.3g}-{w[g[-1]]:.3g}" if g.size > 1 else f"{w[g[0]]:.3g}"
                               for g in groups)
            text = (f"{labels[k]} T_{v}: {_PROTO_WORDS[protos[which[i]]]} {excess[i]:+.1f} dB "
                    f"above at Ω = {w[i]:.3g} (T {T[which[i], i]:.1f} vs {base[i]:.1f} dB; "
                    f"more than {ENVELOPE_TOL_DB:g} dB at Ω {ranges})")
            found.append((float(excess[i]), text))
            if excess[i] > worst[0]:
                worst = (float(excess[i]), text)
    found.sort(key=lambda t: -t[0])
    return Claim(
        id=f"fig{number:02d}.protocol_envelope",
        kind="consistency check",
        statement=f"The {_PROTO_WORDS[protocol]} curves (the paper's protocol) are the worst "
                  "case over the protocols " + ", ".join(_PROTO_WORDS[p] for p in protos)
                  + " (where the raft has coexisting steady states, a sweep can sit on "
                    "another one).",
        paper="(the paper shows one curve per case and does not say from which state)",
        ours=("; ".join(t for _, t in found[:6]) + (f"; and {len(found) - 6} more"
                                                     if len(found) > 6 else ""))
        if found else (f"every protocol within {ENVELOPE_TOL_DB:g} dB of (or below) the "
                       f"{_PROTO_WORDS[protocol]} curve"),
        verdict=_check(not found),
        explanation="excess of the upper envelope over the drawn curve, less half the "
                    "window-to-window spreads of both (non-periodic points); the shaded band "
                    "in the figure is the range over the protocols",
        tolerance=f"{ENVELOPE_TOL_DB:g} dB",
        fails_if=f"another protocol's T exceeds the drawn curve by more than "
                 f"{ENVELOPE_TOL_DB:g} dB anywhere",
        model=model, setting="every protocol", protocol=ptxt,
        difference=f"max {worst[0]:+.1f} dB" if found else "")


def _claims_hz(ds, number, model, ptxt, claims):
    hz = [float(v) for v in ds["curve"].values]
    protocol = decoded_attrs(ds)["drawn_protocol"]
    res = [_curve_view(ds, protocol, k) for k in range(len(hz))]
    freq, energy = ds["mode_frequency"].values, ds["mode_energy"].values
    setting = _PROTO_WORDS[protocol]
    paper_cond = protocol == "rest"
    # H_z barely changes T_z
    if 1.0 in hz and len(hz) > 1:
        base = res[hz.index(1.0)]
        stats = [_diff_stats(r, base, 2) for r, h in zip(res, hz, strict=True) if h != 1.0]
        verdict, text = _little_effect(stats)
        cid, st, ex, pc = _extrapolation(
            number, ds, f"fig{number:02d}.Hz_little_effect_Tz",
            "H_z has little effect on the vibration isolation performance of the raft in the "
            "z direction.",
            "over the periodic points of both curves (the max sits at jumps or "
            "superharmonic peaks)")
        claims.append(Claim(
            id=cid, statement=st, paper="little effect on T_z",
            ours=f"|T_z(H_z) - T_z(1)|: {text}", verdict=verdict, explanation=ex,
            tolerance="90th percentile of |T_z(H_z) - T_z(1)| <= 1 dB",
            fails_if="the 90th percentile exceeds 1 dB, or no periodic point in common",
            model=model, setting=setting, paper_conditions=paper_cond and pc, protocol=ptxt))
    # secondary peaks in T_x, T_y, over the whole Omega range, growing with H_z
    order = np.argsort(hz)
    prom = {}
    excl = 0
    detail = []
    for k in order:
        for d in (0, 1):
            pw, py, pp, prim, ex = _secondary_peaks(res[k], d)
            excl += ex
            prom[(hz[k], d)] = float(np.max(pp)) if pp.size else 0.0
            if k == order[-1]:
                for w_, p_ in zip(pw, pp, strict=True):
                    i = int(np.argmin(np.abs(res[k].omega - w_)))
                    dom = res[k].dominant[i, d]
                    line = w_ * dom if np.isfinite(dom) and dom > 1 else w_
                    f_, dof = _nearest_mode(freq[k], energy[k], line)
                    detail.append(f"T_{_DIRS[d]} at Ω={w_:.3f} (+{p_:.1f} dB, "
                                  f"{_harmonic_name(dom)}; nearest mode {f_:.3f}, {dof})")
    top = hz[order[-1]]
    grows = all(np.all(np.diff([prom[(hz[k], d)] for k in order]) >= -0.05) for d in (0, 1))
    none_at_0 = all(prom[(min(hz), d)] < 1.0 for d in (0, 1)) if min(hz) == 0 else True
    exist = any(prom[(top, d)] >= 1.0 for d in (0, 1))
    ours = "; ".join(f"H_z={hz[k]:g}: T_x {prom[(hz[k], 0)]:.2f} dB, T_y "
                     f"{prom[(hz[k], 1)]:.2f} dB" for k in order)
    ours += (f". At H_z={top:g}: " + ("; ".join(detail) if detail else "none")
             + f" ({excl} non-periodic or failed point(s) excluded from the peak search)")
    cid, st, ex, pc = _extrapolation(
        number, ds, f"fig{number:02d}.secondary_peaks",
        "For H_z = 0.5 and 1 secondary peaks appear in T_x and T_y, and their magnitudes "
        "increase with increasing H_z.",
        "largest prominence of a T_x, T_y peak other than the curve's highest one, over the "
        "whole Omega range, periodic points only; the nearest natural frequency (of k Omega "
        "for a superharmonic) names the mode behind each peak")
    claims.append(Claim(
        id=cid, statement=st, paper="secondary peaks for H_z > 0, growing with H_z",
        ours=ours, verdict="reproduced" if (grows and none_at_0 and exist) else "not reproduced",
        explanation=ex,
        tolerance="a secondary peak has >= 1 dB prominence; none >= 1 dB at H_z = 0; "
                  "non-decreasing in H_z within 0.05 dB",
        fails_if="no secondary peak at the largest H_z, one at H_z = 0, or a smaller one at "
                 "a larger H_z",
        model=model, setting=setting, paper_conditions=paper_cond and pc, protocol=ptxt))
    # high-frequency isolation in x, y improves with decreasing H_z
    lev = {(h, d): _high_frequency_level(r, d) for r, h in zip(res, hz, strict=True)
           for d in (0, 1)}
    mono = all(np.all(np.diff([lev[(hz[k], d)] for k in order]) > 0) for d in (0, 1))
    cid, st, ex, pc = _extrapolation(
        number, ds, f"fig{number:02d}.Hz_high_frequency",
        "The high-frequency vibration isolation effect of the raft in the x and y directions "
        "increases with decreasing H_z.", "mean T over 2.5 <= Omega <= 3")
    claims.append(Claim(
        id=cid, statement=st, paper="T_x, T_y at high Omega lower for smaller H_z",
        ours="; ".join(f"H_z={hz[k]:g}: T_x {lev[(hz[k], 0)]:.1f}, T_y {lev[(hz[k], 1)]:.1f} dB"
                       for k in order),
        verdict="reproduced" if mono else "not reproduced", explanation=ex,
        tolerance="strictly increasing with H_z in both directions (no margin)",
        fails_if="the mean T_x or T_y over 2.5-3 does not increase with H_z",
        model=model, setting=setting, paper_conditions=paper_cond and pc, protocol=ptxt))


def _claims_l(ds, number, model, ptxt, claims):
    ls = [float(v) for v in ds["curve"].values]
    attrs = decoded_attrs(ds)
    protocol = attrs["drawn_protocol"]
    res = [_curve_view(ds, protocol, k) for k in range(len(ls))]
    freq, energy = ds["mode_frequency"].values, ds["mode_energy"].values
    H_z = float(ds["H_z"].values[0])
    setting = _PROTO_WORDS[protocol]
    paper_cond = protocol == "rest"
    if H_z == 0 and 1.0 in ls:
        base = res[ls.index(1.0)]
        diffs, skipped = [], 0
        for r in res:
            for d in (0, 1):
                m = (~r.failed & ~base.failed & np.isfinite(r.db[:, d])
                     & np.isfinite(base.db[:, d]))
                skipped += int(np.sum(~m))
                diffs.append(np.abs(r.db[m, d] - base.db[m, d]))
        diffs = np.concatenate(diffs)
        mx = float(np.max(diffs)) if diffs.size else float("nan")
        claims.append(Claim(
            id=f"fig{number:02d}.no_effect_of_l",
            kind="consistency check",
            statement="With H_z = 0 the degree of nonlinearity has no effect on the response "
                      "of the raft in the x and y directions (the paper's statement; an "
                      "identity of Eq. 11).",
            paper="T_x, T_y identical for all l_hat",
            ours=(f"max |T(l_hat) - T(ELS)| = {mx:.2g} dB over x, y and {diffs.size} point "
                  f"pairs ({skipped} failed or non-finite left out)" if diffs.size
                  else "no finite data"),
            verdict=_check(bool(diffs.size) and mx <= 0.05),
            explanation="with a_z = 0 the x and y equations of Eq. (11) do not involve z, "
                        "alpha, beta (PHYSICS.md §1: k_lx = k_ly = 1 for every l_hat): true "
                        "for any parameters, so it checks the integration, not the paper",
            tolerance="0.05 dB (5 x tol_db)",
            fails_if="any pair of curves differs by more than 0.05 dB in T_x or T_y",
            model=model, setting=setting, protocol=ptxt))
    if H_z > 0 and 1.0 in ls:
        k = ls.index(1.0)
        els = res[k]
        xb = _modes_with(freq[k], energy[k], ("x", "beta"))
        ya = _modes_with(freq[k], energy[k], ("y", "alpha"))
        px, _, _, _, ex_x = _peaks(els, 0, 0.5, 2.5, prominence=1.0)
        py, _, _, _, ex_y = _peaks(els, 1, 0.5, 2.5, prominence=1.0)
        nx, ny = len(px), len(py)
        merged = (nx == 1 and xb.size == 2
                  and xb[0] * (1 - MODE_PEAK_TOL) <= px[0] <= xb[1] * (1 + MODE_PEAK_TOL))
        xbt = ", ".join(f"{v:.3f}" for v in xb)
        claims.append(Claim(
            id=f"fig{number:02d}.els_two_peaks_Tx",
            statement="The ELS (l_hat = 1.0) yields two strong peaks in the T_x spectrum.",
            paper="two peaks in T_x",
            ours=(f"{nx} peak(s) in T_x (Ω = {', '.join(f'{v:.3f}' for v in px)}); x-beta "
                  f"modes (hslds.modes) at {xbt}; {ex_x} non-periodic or failed point(s) "
                  "excluded"),
            verdict="reproduced" if nx == 2 else "differs" if merged else "not reproduced",
            explanation="PHYSICS.md §3: with unit inertia the two x-beta modes (here "
                        f"{xbt}) merge into one peak; differs if exactly one peak lies "
                        f"between them (widened by {100 * MODE_PEAK_TOL:g} %)",
            tolerance="peaks with prominence >= 1 dB in 0.5 <= Omega <= 2.5, periodic points",
            fails_if="neither two peaks nor one merged peak between the x-beta modes",
            model=model, setting=setting, paper_conditions=paper_cond, protocol=ptxt))
        claims.append(Claim(
            id=f"fig{number:02d}.els_two_peaks_Ty",
            statement="The ELS (l_hat = 1.0) yields two strong peaks in the T_y spectrum.",
            paper="two peaks in T_y",
            ours=(f"{ny} peak(s) in T_y (Ω = {', '.join(f'{v:.3f}' for v in py)}); y-alpha "
                  f"modes (hslds.modes) at {', '.join(f'{v:.3f}' for v in ya)}; {ex_y} "
                  "non-periodic or failed point(s) excluded"),
            verdict="reproduced" if ny == 2 else "not reproduced",
            explanation="the y-alpha pair of Eq. (16)'s y analogue",
            tolerance="peaks with prominence >= 1 dB in 0.5 <= Omega <= 2.5, periodic points",
            fails_if="not exactly two such peaks",
            model=model, setting=setting, paper_conditions=paper_cond, protocol=ptxt))
    if H_z > 0 and L_QZS in ls:
        k = ls.index(L_QZS)
        q = res[k]
        found, excl = [], 0
        for d in (0, 1):
            pw, _, pp, pi, ex = _peaks(q, d, 0.1, 0.6, prominence=1.0)
            excl += ex
            for w_, p_, i_ in zip(pw, pp, pi, strict=True):
                o = float(q.dominant[int(i_), d])
                found.append((d, float(w_), float(p_), _harmonic_name(o), o,
                              int(q.period[int(i_)])))
        desc = "; ".join(f"T_{_DIRS[d]} at Ω={w_:.3f} (+{p_:.1f} dB): {n}, period {kk}"
                         for d, w_, p_, n, _, kk in found) or "none"
        desc += f" ({excl} non-periodic or failed point(s) of 0.1 <= Omega <= 0.6 excluded)"
        claims.append(Claim(
            id=f"fig{number:02d}.qzs_secondary_peaks",
            statement="The strongly nonlinear QZS system (l_hat = 0.667) generates secondary "
                      "peaks at frequencies below the primary peak.",
            paper="secondary peaks below the primary peak", ours=desc,
            verdict="reproduced" if found else "not reproduced",
            explanation="T_x, T_y peaks in 0.1 <= Omega <= 0.6, on periodic points only",
            tolerance="prominence >= 1 dB",
            fails_if="no such peak",
            model=model, setting=setting, paper_conditions=paper_cond, protocol=ptxt))
        lat = _modes_with(freq[k], energy[k], ("x", "y", "alpha", "beta"))
        verdict, why = _harmonic_verdict(found, lat)
        claims.append(Claim(
            id=f"fig{number:02d}.qzs_subharmonic",
            statement="These secondary peaks arise from subharmonic solutions with large "
                      "magnitudes in the x and y directions.",
            paper="subharmonic",
            ours=("dominant transmitted-force line at the peaks: "
                  + ", ".join(f"{n} (Ω={w_:.3f}, period {kk})" for _, w_, _, n, _, kk in found)
                  + f"; {why}") if found else "no secondary peak: not reproduced (undetermined)",
            verdict=verdict,
            explanation="reproduced if every peak's dominant line is subharmonic (order < 1); "
                        "differs if every peak is a period-1 response (the period-1 "
                        "stroboscopic map closes) whose dominant line is an odd superharmonic "
                        "(3 Omega, 5 Omega, ...) within 10 % of a lateral natural frequency "
                        "(hslds.modes), the expectation of PHYSICS.md §3 (odd superharmonic "
                        "resonances of the x/y modes driven through the a_z coupling); not "
                        "reproduced otherwise, undetermined if a peak's period-1 map does not "
                        "close",
            tolerance="k Omega within 10 % of a lateral mode",
            fails_if="a peak neither subharmonic nor a period-1 odd superharmonic at a mode",
            model=model, setting=setting, paper_conditions=paper_cond, protocol=ptxt))
        weak = [lv for lv in ls if 0.75 <= lv < 1.0]
        if weak:
            texts, ok_all, excl = [], True, 0
            for lv in weak:
                r = res[ls.index(lv)]
                best, other = 0.0, []
                for d in (0, 1):
                    pw, py, pp, pi, ex = _peaks(r, d, -np.inf, np.inf, prominence=0.0)
                    excl += ex
                    if pw.size == 0:
                        continue
                    prim = float(pw[int(np.argmax(py))])
                    for w_, p_, i_ in zip(pw, pp, pi, strict=True):
                        if w_ >= prim * (1 - 1e-9):
                            continue
                        o = float(r.dominant[int(i_), d])
                        if np.isfinite(o) and o > 1:  # "these": superharmonic peaks
                            best = max(best, float(p_))
                        elif p_ >= 1.0:
                            other.append(f"T_{_DIRS[d]} at Ω={w_:.3f} (+{p_:.1f} dB, "
                                         f"{_harmonic_name(o)})")
                ok_all &= best < 1.0
                texts.append(f"l_hat={lv:g}: largest superharmonic peak below the primary "
                             f"peak {best:.2f} dB" + (f" (peaks at the fundamental: "
                                                      f"{', '.join(other)})" if other else ""))
            claims.append(Claim(
                id=f"fig{number:02d}.weak_no_secondary",
                statement="These secondary peaks do not appear for weakly nonlinear systems "
                          "(l_hat = 0.8 and 0.9).",
                paper="no secondary peaks for l_hat = 0.8, 0.9",
                ours="; ".join(texts) + f" ({excl} non-periodic or failed point(s) excluded)",
                verdict="reproduced" if ok_all else "not reproduced",
                explanation="'these' are the QZS secondary peaks: T_x, T_y peaks below the "
                            "curve's highest (primary) peak whose dominant transmitted-force "
                            "line is a superharmonic, over the whole range, periodic points; "
                            "peaks at the fundamental (linear modes) are listed, not counted",
                tolerance="prominence < 1 dB",
                fails_if="a superharmonic peak below the primary one with >= 1 dB prominence",
                model=model, setting=setting, paper_conditions=paper_cond, protocol=ptxt))


def _claims_dr(ds, number, model, ptxt, claims):
    drs = [float(v) for v in ds["curve"].values]
    protocol = decoded_attrs(ds)["drawn_protocol"]
    res = [_curve_view(ds, protocol, k) for k in range(len(drs))]
    freq, energy = ds["mode_frequency"].values, ds["mode_energy"].values
    setting = _PROTO_WORDS[protocol]
    paper_cond = protocol == "rest"
    # the pitch-rocking (alpha) mode of each layout: its stiffness grows with
    # a_y1^2 + a_y2^2 = b_c^2 (1 + D_r^2), so it moves with D_r
    alpha = []
    for k in range(len(drs)):
        e = energy[k][_DOFS.index("alpha")]
        alpha.append(float(freq[k][int(np.argmax(e))]))
    atext = ", ".join(f"D_r={dr:g}: {a:.3f}" for dr, a in zip(drs, alpha, strict=True))
    if 0.5 in drs and len(drs) > 1:
        base = res[drs.index(0.5)]
        for d in range(3):
            stats = [_diff_stats(r, base, d) for r, dr in zip(res, drs, strict=True)
                     if dr != 0.5]
            verdict, text = _little_effect(stats)
            extra = (f"; the alpha (pitch-rocking) mode moves with D_r ({atext}; "
                     "hslds.modes), and T_y near it with it" if d == 1 else "")
            cid, st, ex, pc = _extrapolation(
                number, ds, f"fig{number:02d}.Dr_little_effect_T{_DIRS[d]}",
                f"D_r has little effect on the vibration isolation performance in the "
                f"{_DIRS[d]} direction.",
                "over the periodic points of both curves" + extra)
            claims.append(Claim(
                id=cid, statement=st, paper=f"little effect on T_{_DIRS[d]}",
                ours=f"|T_{_DIRS[d]}(D_r) - T_{_DIRS[d]}(0.5)|: {text}", verdict=verdict,
                explanation=ex,
                tolerance=f"90th percentile of |T_{_DIRS[d]}(D_r) - T_{_DIRS[d]}(0.5)| <= 1 dB",
                fails_if="the 90th percentile exceeds 1 dB, or no periodic point in common",
                model=model, setting=setting, paper_conditions=paper_cond and pc,
                protocol=ptxt))
    # consistency check: the T_y peak that moves with D_r sits at the alpha mode; only
    # where the modes at rest describe the response (weak nonlinearity: k_lz >= 0.1; the
    # QZS modes at rest are those of an isolator with almost no linear stiffness)
    if hslds_coefficients(float(ds["l_hat"].values[0]))[0] < 0.1:
        return
    rows, ok = [], True
    for k, dr in enumerate(drs):
        pw, _, _, _, _ = _peaks(res[k], 1, 0.05, 3.0, prominence=1.0)
        if pw.size == 0:
            ok = False
            rows.append(f"D_r={dr:g}: no T_y peak (alpha mode {alpha[k]:.3f})")
            continue
        j = int(np.argmin(np.abs(pw - alpha[k])))
        off = abs(pw[j] - alpha[k]) / alpha[k]
        ok &= off <= 0.05
        rows.append(f"D_r={dr:g}: T_y peak at Ω={pw[j]:.3f}, alpha mode {alpha[k]:.3f} "
                    f"({100 * off:.1f} % apart)")
    claims.append(Claim(
        id=f"fig{number:02d}.Ty_follows_alpha_mode",
        kind="consistency check",
        statement="The T_y peak that moves with D_r is the pitch-rocking (alpha) mode, whose "
                  "frequency the computed modes give as a function of D_r.",
        paper="(our explanation of the D_r dependence of T_y; not in the paper)",
        ours="; ".join(rows), verdict=_check(ok),
        explanation="alpha-dominated natural frequency at rest from hslds.modes (kinetic "
                    "energy mostly in alpha); its stiffness 0.5 k_lz (a_y1^2 + a_y2^2) + "
                    "a_z^2 k_ly grows with D_r^2; nearest T_y peak with >= 1 dB prominence",
        tolerance="peak within 5 % of the alpha mode",
        fails_if="a layout has no T_y peak within 5 % of its alpha mode",
        model=model, setting=setting, protocol=ptxt))


def claims_study(ds):
    """The paper's statements about one of Figs. 7-13 and our checks, from the Dataset."""
    attrs = decoded_attrs(ds)
    number = int(attrs["figure"])
    protocol = attrs["drawn_protocol"]
    model = _model_text(attrs, "eccentric excitation Eq. (15)")
    ptxt = _proto_text(protocol, attrs, ds["omega"].values)
    claims = []
    kind = _STUDY[number][0]
    {"H_z": _claims_hz, "l_hat": _claims_l, "D_r": _claims_dr}[kind](ds, number, model,
                                                                      ptxt, claims)
    if ds.sizes["protocol"] > 1:
        claims.append(_envelope_claim(ds, number, model, ptxt))
    labels = [lab.replace(LHAT, "l_hat") for lab in _labels(ds)]
    claims += _hb.jump_claims(ds, number, "curve", labels, model, ptxt)
    claims += _hb.nonperiodic_claim(ds, number, "curve", labels, model, ptxt)
    return claims


_SPECS = {n: PaperFigure(n, _CAPTIONS[n], compute_study, draw_study, claims_study,
                         _study_title) for n in range(7, 14)}
#: every figure of this module as compute / draw / claims
FIGURE_SPECS = {6: FIG06, **_SPECS}


def _run_study(number, cases, protocol, protocols, omega, solver, tol_db, settings,
               harmonic_balance=True):
    return _SPECS[number](number=number, cases=cases, protocol=protocol, protocols=protocols,
                          omega=omega, solver=solver, tol_db=tol_db, settings=settings,
                          harmonic_balance=harmonic_balance)


def fig07(H_z=DEFAULT_H_Z, *, l_hat=L_QZS, D_r=0.5, protocol="rest", protocols=PROTOCOLS,
          omega=None, solver=None, tol_db=0.01, settings=None,
          harmonic_balance=True) -> FigureResult:
    """Paper Fig. 7: T_x, T_y, T_z for several H_z, QZS (l_hat = 0.667), eccentric Eq. 15.

    Curves ``protocol`` (from rest, as the paper); ``protocols`` are also computed for the
    envelope. See :func:`compute_study`, :func:`draw_study`, :func:`claims_study`.
    """
    hz = _as_tuple("H_z", H_z)
    return _run_study(7, [(l_hat, h, D_r) for h in hz], protocol, protocols, omega, solver,
                      tol_db, settings, harmonic_balance)


def fig08(H_z=DEFAULT_H_Z, *, l_hat=0.8, D_r=0.5, protocol="rest", protocols=PROTOCOLS,
          omega=None, solver=None, tol_db=0.01, settings=None,
          harmonic_balance=True) -> FigureResult:
    """Paper Fig. 8: as Fig. 7 with l_hat = 0.8."""
    hz = _as_tuple("H_z", H_z)
    return _run_study(8, [(l_hat, h, D_r) for h in hz], protocol, protocols, omega, solver,
                      tol_db, settings, harmonic_balance)


def fig09(H_z=DEFAULT_H_Z, *, l_hat=0.9, D_r=0.5, protocol="rest", protocols=PROTOCOLS,
          omega=None, solver=None, tol_db=0.01, settings=None,
          harmonic_balance=True) -> FigureResult:
    """Paper Fig. 9: as Fig. 7 with l_hat = 0.9."""
    hz = _as_tuple("H_z", H_z)
    return _run_study(9, [(l_hat, h, D_r) for h in hz], protocol, protocols, omega, solver,
                      tol_db, settings, harmonic_balance)


def fig10(l_hat=L_VALUES, *, H_z=0.0, D_r=0.5, protocol="rest", protocols=PROTOCOLS,
          omega=None, solver=None, tol_db=0.01, settings=None,
          harmonic_balance=True) -> FigureResult:
    """Paper Fig. 10: T_x, T_y for several l_hat at H_z = 0 (eccentric, Eq. 15)."""
    ls = _as_tuple("l_hat", l_hat)
    return _run_study(10, [(lv, H_z, D_r) for lv in ls], protocol, protocols, omega, solver,
                      tol_db, settings, harmonic_balance)


def fig11(l_hat=L_VALUES, *, H_z=1.0, D_r=0.5, protocol="rest", protocols=PROTOCOLS,
          omega=None, solver=None, tol_db=0.01, settings=None,
          harmonic_balance=True) -> FigureResult:
    """Paper Fig. 11: T_x, T_y for several l_hat at H_z = 1 (eccentric, Eq. 15)."""
    ls = _as_tuple("l_hat", l_hat)
    return _run_study(11, [(lv, H_z, D_r) for lv in ls], protocol, protocols, omega, solver,
                      tol_db, settings, harmonic_balance)


def fig12(D_r=DEFAULT_D_R, *, l_hat=L_QZS, H_z=1.0, protocol="rest", protocols=PROTOCOLS,
          omega=None, solver=None, tol_db=0.01, settings=None,
          harmonic_balance=True) -> FigureResult:
    """Paper Fig. 12: T_x, T_y, T_z for several D_r, QZS (l_hat = 0.667), H_z = 1."""
    drs = _as_tuple("D_r", D_r)
    return _run_study(12, [(l_hat, H_z, dr) for dr in drs], protocol, protocols, omega,
                      solver, tol_db, settings, harmonic_balance)


def fig13(D_r=DEFAULT_D_R, *, l_hat=0.8, H_z=1.0, protocol="rest", protocols=PROTOCOLS,
          omega=None, solver=None, tol_db=0.01, settings=None,
          harmonic_balance=True) -> FigureResult:
    """Paper Fig. 13: as Fig. 12 with l_hat = 0.8."""
    drs = _as_tuple("D_r", D_r)
    return _run_study(13, [(l_hat, H_z, dr) for dr in drs], protocol, protocols, omega,
                      solver, tol_db, settings, harmonic_balance)
