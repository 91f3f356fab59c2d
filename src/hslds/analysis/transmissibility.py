"""Force transmissibility of the nonlinear system by steady-state time integration.

``transmissibility(system, excitation, omega)`` integrates paper Eq. (1) (Eq. 11 for the
paper's raft) to a periodic steady state at each frequency and returns
``T_v = 20 log10(RMS(F_tv) / RMS(F_v))`` (paper Eq. 12-13) with the evidence that the
steady state was reached: convergence and periodicity flags, the detected period, the
spread of T between windows where the response is not periodic, the harmonic content
of the transmitted force, per-isolator RMS forces and solver counters.
"""

from __future__ import annotations

import functools
import html
import math
from dataclasses import dataclass, fields
from fractions import Fraction

import numpy as np

from ..model import Excitation, System
from ..solvers.timeint import (
    STATUS_NAMES,
    DormandPrince,
    SteadyStateInterrupted,
    SteadyStateRun,
    SteadyStateSettings,
    TimeIntegrator,
    _core,
    steady_state,
)
from .linear import check_frequencies, linear_transmissibility

__all__ = ["transmissibility", "TransmissibilityResult", "TransmissibilityInterrupted",
           "harmonic_name", "PROTOCOLS"]

PROTOCOLS = ("rest", "linear", "sweep-up", "sweep-down")
DIRECTIONS = ("x", "y", "z")
_FAILED = (_core.DIVERGED, _core.STEP_LIMIT, _core.STEP_TOO_SMALL, _core.NOT_RUN)


class TransmissibilityInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`transmissibility`; ``.partial`` is the result so far.

    Points not reached have status ``"not run"`` and NaN in ``.db``.
    """

    def __init__(self, partial):
        super().__init__("transmissibility interrupted; partial result in .partial")
        self.partial = partial


def harmonic_name(order) -> str:
    """Readable name of a harmonic order: ``0 -> "DC"``, ``1 -> "Ω"``, ``3 -> "3Ω"``,
    ``1/2 -> "Ω/2"``, ``3/2 -> "3Ω/2"``."""
    fr = Fraction(order).limit_denominator(1000)
    if fr == 0:
        return "DC"
    num = "" if fr.numerator == 1 else str(fr.numerator)
    return f"{num}Ω" if fr.denominator == 1 else f"{num}Ω/{fr.denominator}"


def _direction_index(direction) -> int:
    if isinstance(direction, str) and direction in DIRECTIONS:
        return DIRECTIONS.index(direction)
    if direction in (0, 1, 2) and not isinstance(direction, bool):
        return int(direction)
    raise ValueError(f"parameter 'direction' = {direction!r}: must be 'x', 'y' or 'z'")


@dataclass
class TransmissibilityResult:
    """Force transmissibility from steady-state time integration (paper Eq. 12-13).

    Attributes
    ----------
    omega : ndarray (F,)
        Excitation frequencies [rad/time unit], in the order given.
    db : ndarray (F, 3)
        ``T_x, T_y, T_z`` [dB] from the RMS over the final window (whole periods); at
        points whose response is not periodic, over all windows after the first (the
        long-run RMS; :attr:`spread_db` gives the window-to-window spread).
        NaN where the excitation has no force component in that direction (no reference
        RMS), and at points whose integration failed (``status`` "diverged", "step
        limit", "step size too small" or "not run"); :attr:`message` lists both.
    converged : ndarray (F,) bool
        Periodic steady state reached: successive windows agree within ``tol_db`` after
        extrapolating the residual transient, and the stroboscopic map closes.
    periodic : ndarray (F,) bool
        The stroboscopic map closes with some period k (see :attr:`period`).
    period : ndarray (F,) int
        Detected k of a period-k response (1: period of the excitation; 0: none found
        up to the number of periods per window).
    spread_db : ndarray (F, 3)
        Max minus min of T over the RMS windows after the first: the honest uncertainty
        of T where the response is not periodic (PHYSICS.md §3).
    status : list of str
        Per point: "converged", "not periodic", "not converged", "diverged", "step
        limit", "step size too small" or "not run".
    isolator_rms : ndarray (F, N, 3)
        RMS force of each isolator on the foundation, global axes [force units].
    harmonic_orders : ndarray (H,)
        Orders ``k / L`` of the reported lines (multiples of Omega/L, L the least common
        multiple of the detected periods, so subharmonics appear).
    harmonics : ndarray (F, H, 3)
        Amplitude of the transmitted force at ``order * Omega`` [force units]; each
        entry collects the Fourier bins of the final window nearest that order (exact
        lines for periodic points). NaN above the orders a point resolves (half its
        samples per period, ``run.samples_per_period``), and at failed points.
    aliasing_db : ndarray (F,)
        Sampling check of the final window: T from the even against the odd samples
        (each half a uniform grid at half the rate), largest difference over the
        measured directions [dB]. Small values show the samples resolve the response;
        :attr:`message` names periodic points where it exceeds ``tol_db`` (at
        non-periodic points the halves also differ because the response has content
        between the harmonics; T there is known only to :attr:`spread_db`).
    steps, rejected, nfev, sample_evals : ndarray (F,) int
        Solver counters per point (rejected = -1 where the solver does not report it).
    transient_time, window_time : ndarray (F,)
        Transient integrated before the first window and the window length actually
        used [time units] (whole periods).
    n_windows : ndarray (F,) int
    protocol : str
    solver : TimeIntegrator
    settings : SteadyStateSettings
    message : str
    run : SteadyStateRun
        The raw evidence (window RMS values, samples, stroboscopic states).
    """

    omega: np.ndarray
    db: np.ndarray
    converged: np.ndarray
    periodic: np.ndarray
    period: np.ndarray
    spread_db: np.ndarray
    status: list
    isolator_rms: np.ndarray
    aliasing_db: np.ndarray
    steps: np.ndarray
    rejected: np.ndarray
    nfev: np.ndarray
    sample_evals: np.ndarray
    transient_time: np.ndarray
    window_time: np.ndarray
    n_windows: np.ndarray
    protocol: str
    solver: TimeIntegrator
    settings: SteadyStateSettings
    message: str
    run: SteadyStateRun

    # ------------------------------------------------------------ harmonics
    # computed on first use (an FFT per point, ~10 % of a sweep's time otherwise)
    @property
    def harmonic_orders(self) -> np.ndarray:
        return self._harmonic_lines[0]

    @property
    def harmonics(self) -> np.ndarray:
        return self._harmonic_lines[1]

    @functools.cached_property
    def _harmonic_lines(self):
        return _harmonics(self.run, self.period)

    # ------------------------------------------------------------ summaries
    @property
    def ok(self) -> bool:
        """True when every point converged to a periodic steady state."""
        return bool(np.all(self.converged))

    @property
    def failed(self) -> np.ndarray:
        """Points whose integration failed or did not run (NaN in :attr:`db`), (F,) bool."""
        return np.isin(self.run.status, _FAILED)

    @property
    def elapsed_s(self) -> float:
        return self.run.elapsed_s

    @property
    def counters(self) -> dict:
        """Total solver work over all points."""
        rej = self.rejected
        return {"steps": int(self.steps.sum()),
                "rejected_steps": int(rej.sum()) if np.all(rej >= 0) else -1,
                "rhs_evaluations": int(self.nfev.sum()),
                "sample_evaluations": int(self.sample_evals.sum()),
                "elapsed_s": float(self.elapsed_s)}

    def power_fraction(self, order, direction) -> np.ndarray:
        """Fraction of the oscillating power of ``F_t,direction`` at ``order * Omega``, (F,).

        The DC line is excluded from the total; NaN where the force is identically zero.
        """
        d = _direction_index(direction)
        k = int(np.argmin(np.abs(self.harmonic_orders - float(Fraction(order)))))
        if not math.isclose(self.harmonic_orders[k], float(Fraction(order)), abs_tol=1e-9):
            raise ValueError(
                f"parameter 'order' = {order!r}: not on the harmonic grid (multiples of "
                f"1/{self._denominator})"
            )
        p = self.harmonics[:, :, d] ** 2
        ac = np.nansum(p[:, self.harmonic_orders > 0], axis=1)
        live = self._nonzero(d)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(live, p[:, k] / np.where(live, ac, 1.0), np.nan)

    def _nonzero(self, d) -> np.ndarray:
        """Points where the transmitted force along d is not zero up to rounding.

        Symmetric layouts cancel some components exactly (e.g. F_t,z under a pure roll
        moment); their "spectrum" is rounding noise, not a harmonic.
        """
        h = self.harmonics[:, self.harmonic_orders > 0, d]
        ac = np.where(np.all(np.isnan(h), axis=1), np.nan, np.sqrt(np.nansum(h**2, axis=1)))
        scale = np.nansum(self.isolator_rms[:, :, d], axis=1)
        return np.isfinite(ac) & (ac > 1e-9 * scale) & (ac > 0)

    @property
    def _denominator(self) -> int:
        if self.harmonic_orders.size < 2:
            return 1
        return int(round(1 / self.harmonic_orders[1]))

    def dominant_harmonic(self, direction) -> tuple[np.ndarray, list]:
        """Strongest oscillating line of ``F_t,direction`` at each point.

        Returns
        -------
        order : ndarray (F,)
            Its order (multiple of Omega; NaN where the force is zero up to rounding, as
            a component cancelled by symmetry, or was not computed).
        name : list of str
            ``"Ω"``, ``"3Ω"`` (superharmonic), ``"Ω/2"`` (subharmonic), ... or ``""``.
        """
        d = _direction_index(direction)
        ac = self.harmonic_orders > 0
        amp = self.harmonics[:, ac, d]
        orders = self.harmonic_orders[ac]
        out = np.full(self.omega.size, np.nan)
        names = []
        live = self._nonzero(d)
        for i in range(self.omega.size):
            a = amp[i]
            if not live[i]:
                names.append("")
                continue
            out[i] = orders[int(np.nanargmax(a))]
            names.append(harmonic_name(out[i]))
        return out, names

    def describe_point(self, i: int) -> str:
        """One line about point i: T, status, period, dominant harmonic per direction."""
        parts = [f"Omega={self.omega[i]:.4g}: {self.status[i]}"]
        if self.period[i]:
            parts.append(f"period {self.period[i]}")
        for d, v in enumerate(DIRECTIONS):
            if np.isfinite(self.db[i, d]):
                _, names = self.dominant_harmonic(v)
                parts.append(f"T_{v}={self.db[i, d]:.2f} dB ({names[i]})")
        return ", ".join(parts)

    # ------------------------------------------------------------ exports
    def to_xarray(self):
        """Everything as an :class:`xarray.Dataset` (dims omega, direction, isolator, order)."""
        import xarray as xr

        n_iso = self.isolator_rms.shape[1]
        ds = xr.Dataset(
            {
                "T": (("omega", "direction"), self.db,
                      {"units": "dB", "long_name": "force transmissibility (Eq. 12)"}),
                "spread": (("omega", "direction"), self.spread_db,
                           {"units": "dB", "long_name": "spread of T between windows"}),
                "converged": ("omega", self.converged),
                "periodic": ("omega", self.periodic),
                "period": ("omega", self.period, {"long_name": "k of period-k response"}),
                "status": ("omega", np.array(self.status, dtype=object)),
                "isolator_rms": (("omega", "isolator", "direction"), self.isolator_rms,
                                 {"units": "force", "long_name": "RMS isolator force"}),
                "harmonics": (("omega", "order", "direction"), self.harmonics,
                              {"units": "force",
                               "long_name": "transmitted-force amplitude at order*Omega"}),
                "aliasing_check": ("omega", self.aliasing_db,
                                   {"units": "dB",
                                    "long_name": "T from even against odd samples"}),
                "samples_per_period": ("omega", self.run.samples_per_period),
                "steps": ("omega", self.steps),
                "rejected_steps": ("omega", self.rejected),
                "rhs_evaluations": ("omega", self.nfev),
                "transient_time": ("omega", self.transient_time, {"units": "time"}),
                "window_time": ("omega", self.window_time, {"units": "time"}),
                "n_windows": ("omega", self.n_windows),
            },
            coords={"omega": ("omega", self.omega, {"units": "rad/time"}),
                    "direction": list(DIRECTIONS),
                    "isolator": np.arange(1, n_iso + 1),
                    "order": self.harmonic_orders},
            attrs={
                "method": "steady-state time integration",
                "protocol": self.protocol,
                "solver": str(self.solver.describe()),
                "settings": str({f.name: getattr(self.settings, f.name)
                                 for f in fields(self.settings)}),
                "decay_rate": self.run.decay.rate,
                "transient_basis": self.run.decay.note,
                "message": self.message,
                "elapsed_s": float(self.elapsed_s),
            },
        )
        return ds

    def plot(self, ax=None, directions=None, label=None, mark_nonperiodic=True, **line_kw):
        """Plot T [dB] against Omega; non-periodic points as open circles, failed as x.

        Parameters
        ----------
        ax : matplotlib Axes, optional
        directions : sequence of "x", "y", "z", optional
            Default: every direction with a finite T.
        label : str, optional
            Legend label prefix.

        Returns
        -------
        matplotlib.axes.Axes
        """
        from ..plotting import new_axes, style_context

        if directions is None:
            directions = [v for d, v in enumerate(DIRECTIONS)
                          if np.any(np.isfinite(self.db[:, d]))]
        with style_context():
            fig, ax = new_axes(ax)
            order = np.argsort(self.omega)
            w = self.omega[order]
            for v in directions:
                d = _direction_index(v)
                y = self.db[order, d]
                lab = f"{label} " if label else ""
                (line,) = ax.plot(w, y, label=f"{lab}T_{v}", **line_kw)
                if mark_nonperiodic:
                    bad = ~self.periodic[order] & np.isfinite(y)
                    if np.any(bad):
                        ax.plot(w[bad], y[bad], "o", mfc="none", ms=4,
                                color=line.get_color(), label="_nolegend_")
            fail = self.failed[order]
            if np.any(fail):
                lo = np.nanmin(self.db) if np.any(np.isfinite(self.db)) else 0.0
                ax.plot(w[fail], np.full(fail.sum(), lo), "x", color="k",
                        label="integration failed")
            ax.set_xlabel("Ω")
            ax.set_ylabel("T [dB]")
            ax.legend()
        return ax

    def _repr_html_(self):
        n = self.omega.size
        counts = {s: self.status.count(s) for s in STATUS_NAMES if self.status.count(s)}
        rows = [("points", f"{n} (Ω {self.omega.min():.4g} to {self.omega.max():.4g})"),
                ("protocol", self.protocol), ("solver", self.solver.name),
                ("status", ", ".join(f"{k}: {v}" for k, v in counts.items()))]
        for d, v in enumerate(DIRECTIONS):
            col = self.db[:, d]
            if np.any(np.isfinite(col)):
                rows.append((f"T_{v} [dB]", f"{np.nanmin(col):.2f} to {np.nanmax(col):.2f}"))
        c = self.counters
        rows.append(("cost", f"{c['steps']} steps, {c['rhs_evaluations']} RHS evaluations, "
                             f"{c['elapsed_s']:.3g} s"))
        rows.append(("message", self.message))
        body = "".join(f"<tr><th style='text-align:left'>{html.escape(k)}</th>"
                       f"<td style='text-align:left'>{html.escape(str(v))}</td></tr>"
                       for k, v in rows)
        return f"<table><caption>TransmissibilityResult</caption>{body}</table>"

    def __repr__(self):
        return (f"TransmissibilityResult({self.omega.size} points, protocol={self.protocol!r}, "
                f"converged={int(self.converged.sum())}/{self.omega.size})")


# ------------------------------------------------------------------ building
def _harmonics(run: SteadyStateRun, period: np.ndarray):
    """Harmonic lines of the transmitted force on a common grid of orders k/L.

    Orders above half a point's samples per period are not resolved there: NaN.
    """
    ns_all = run.samples_per_period
    found = [int(p) for p in period if p > 0]
    L = 1
    for p in found:
        L = L * p // math.gcd(L, p)
    if L > 24:  # a grid this fine is unreadable; fall back to integer orders
        L = 1
    H = int(np.max(ns_all)) // 2
    orders = np.arange(H * L + 1) / L
    F = run.omega.size
    out = np.full((F, orders.size, 3), np.nan)
    for i in range(F):
        if run.n_windows[i] < 1 or run.status[i] in _FAILED:
            continue
        ns = int(ns_all[i])
        P = int(run.window_periods[i])
        p = int(period[i]) if period[i] > 0 else P
        m = max(P // p, 1)
        n = m * p * ns
        S = run.final_samples(i)[-n:]
        X = np.fft.rfft(S, axis=0)
        amp = np.abs(X) / n
        amp[1:] *= 2.0
        if n % 2 == 0:
            amp[-1] /= 2.0
        b = np.arange(X.shape[0])
        k = np.rint(b * L / (m * p)).astype(int)
        keep = k < orders.size
        pw = np.stack([np.bincount(k[keep], weights=amp[keep, d] ** 2, minlength=orders.size)
                       for d in range(3)], axis=1)
        pw[orders > ns // 2] = np.nan
        out[i] = np.sqrt(pw)
    return orders, out


def _message(res_db, run, ref, omega, converged, periodic, spread):
    n = omega.size
    parts = []
    st = run.status
    nc = int(np.sum(st == _core.CONVERGED))
    parts.append(f"{nc} of {n} points converged to a periodic steady state")
    nonper = np.flatnonzero(st == _core.NOT_PERIODIC)
    if nonper.size:
        parts.append(
            f"{nonper.size} not periodic (Omega {_fmt_list(omega[nonper])}): T is the "
            f"RMS over the windows after the first, spread between windows up to "
            f"{np.nanmax(spread[nonper]):.2g} dB")
    drift = np.flatnonzero(st == _core.NOT_CONVERGED)
    if drift.size:
        parts.append(f"{drift.size} periodic but windows still drifting (Omega "
                     f"{_fmt_list(omega[drift])}): increase max_windows")
    for code in _FAILED:
        idx = np.flatnonzero(st == code)
        if idx.size:
            parts.append(f"{idx.size} {STATUS_NAMES[code]} (Omega {_fmt_list(omega[idx])}): "
                         "T is NaN there")
    # at non-periodic points the even and odd samples differ by more than aliasing (the
    # response has content at frequencies that are not harmonics); T there is only known
    # to its spread, reported above
    alias = np.where(np.isin(st, _FAILED + (_core.NOT_PERIODIC,)), np.nan, run.aliasing_db)
    coarse = np.flatnonzero(alias > run.settings.tol_db)
    if coarse.size:
        parts.append(f"{coarse.size} with T from the even and odd samples differing by more "
                     f"than tol_db (up to {np.nanmax(alias[coarse]):.2g} dB; Omega "
                     f"{_fmt_list(omega[coarse])}): raise samples_per_period or band_factor")
    noref = [DIRECTIONS[d] for d in range(3) if np.all(ref[:, d] == 0)]
    if noref:
        parts.append("T_" + ", T_".join(noref) + " NaN: the excitation has no force "
                     "component in that direction")
    return "; ".join(parts)


def _fmt_list(values, limit=6):
    s = ", ".join(f"{v:.4g}" for v in values[:limit])
    return s + (", ..." if len(values) > limit else "")


def _build(run: SteadyStateRun) -> TransmissibilityResult:
    F = run.omega.size
    ref = run.excitation_rms
    idx = np.arange(F)
    last = np.clip(run.n_windows - 1, 0, None)
    rms = run.window_rms[idx, last]
    # not periodic: the long-run RMS over the windows after the first (equal lengths)
    nonper = (run.status == _core.NOT_PERIODIC) & (run.n_windows >= 2)
    for i in np.flatnonzero(nonper):
        rms[i] = np.sqrt(np.mean(run.window_rms[i, 1:run.n_windows[i]] ** 2, axis=0))
    failed = np.isin(run.status, _FAILED) | (run.n_windows < 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        db = np.where(ref > 0, 20 * np.log10(rms / np.where(ref > 0, ref, 1.0)), np.nan)
        win_db = 20 * np.log10(run.window_rms / np.where(ref > 0, ref, 1.0)[:, None, :])
    db[failed] = np.nan
    # spread over the windows after the first (all windows when there are only two)
    nw = run.n_windows[:, None]
    k = np.arange(win_db.shape[1])[None, :]
    first = np.where(nw >= 3, 1, 0)
    inside = ((k >= first) & (k < nw))[..., None]
    with np.errstate(invalid="ignore"):
        hi = np.max(np.where(inside, win_db, -np.inf), axis=1)
        lo = np.min(np.where(inside, win_db, np.inf), axis=1)
    spread = np.where(((run.n_windows >= 2) & ~failed)[:, None], hi - lo, np.nan)
    spread[:, ~np.any(ref > 0, axis=0)] = np.nan
    period = np.where(failed, 0, run.period)
    periodic = period > 0
    converged = run.status == _core.CONVERGED
    iso = run.isolator_rms.copy()
    iso[failed] = np.nan
    alias = run.aliasing_db.copy()
    alias[failed] = np.nan
    message = _message(db, run, ref, run.omega, converged, periodic, spread)
    return TransmissibilityResult(
        omega=run.omega, db=db, converged=converged, periodic=periodic, period=period,
        spread_db=spread, status=run.status_names, isolator_rms=iso,
        aliasing_db=alias, steps=run.steps, rejected=run.rejected,
        nfev=run.nfev, sample_evals=run.sample_evals, transient_time=run.transient_time,
        window_time=run.window_time, n_windows=run.n_windows, protocol=run.protocol,
        solver=run.solver, settings=run.settings, message=message, run=run)


def transmissibility(system: System, excitation: Excitation, omega, protocol: str = "rest",
                     solver: TimeIntegrator | None = None, *,
                     settings: SteadyStateSettings | None = None, initial=None,
                     chunk_size=None, progress=None, **options) -> TransmissibilityResult:
    """Force transmissibility ``T_x, T_y, T_z`` of a nonlinear system by time integration.

    Parameters
    ----------
    system : hslds.System
    excitation : hslds.Excitation
        Harmonic forces and moments at the centre of gravity (paper Eq. 14, 15), any
        complex amplitudes, or a rotating unbalance (``frequency_power = 2``).
    omega : array_like (F,)
        Excitation frequencies [rad/time unit] (paper: Omega = omega / omega_n), > 0.
    protocol : {"rest", "sweep-up", "sweep-down", "linear"}
        ``"rest"``: every point from rest, as the paper's ode45 runs (independent points,
        computed in parallel). ``"sweep-up"`` / ``"sweep-down"``: increasing / decreasing
        Omega, each point starting from the previous point's final state (jumps,
        hysteresis). ``"linear"``: every point from the steady state of the system
        linearised at rest (``linear_transmissibility``'s complex response).
    solver : TimeIntegrator, optional
        ``DormandPrince(rtol, atol)`` (default), ``RK4(steps_per_period)`` or
        ``ScipyReference(method, rtol, atol)``.
    settings : SteadyStateSettings, optional
        Transient, windows, tolerance; ``**options`` override single fields
        (``tol_db=``, ``samples_per_period=``, ``max_windows=``, ``transient_time=``, ...).
    initial : array_like (12,), optional
        Sweeps only: state ``(q, q')`` at t = 0 of the first point (default rest), e.g.
        ``previous.run.y_end[i]`` to continue a sweep from point i of an earlier result.
    chunk_size : int, optional
        Points per compiled call; progress and Ctrl-C act between chunks.
    progress : callable or True, optional
        ``progress(n_done, n_total)`` after each chunk, or True for a tqdm bar.

    Returns
    -------
    TransmissibilityResult

    Raises
    ------
    ValueError
        Bad input (Omega <= 0, NaN, empty grid, wrong types), before any integration.
    TransmissibilityInterrupted
        On Ctrl-C; a KeyboardInterrupt whose ``.partial`` holds the points computed.

    Notes
    -----
    ``T_v = 20 log10(RMS(F_tv) / RMS(F_v))``, ``RMS(F_v) = |F_v(Omega)| / sqrt(2)``, with
    ``F_t`` the sum of the isolator forces on the foundation (paper Eq. 12-13) and the
    RMS over the final window of whole periods (over the windows after the first where
    the response is not periodic). ``T_v`` is NaN where the excitation has no
    force component along v (no reference); a pure moment excitation therefore has no
    finite T, though ``isolator_rms`` and ``harmonics`` are still computed.

    The transient (whole periods) follows from the slowest decay rate of the linearised
    damped system: long enough for a transient of the size of the response to fall
    below ``tol_db``; windows are about one decay time long, successive windows are
    compared (residual extrapolated with the decay rate) and the stroboscopic map must
    close. Points that never become periodic (e.g. the QZS raft under eccentric
    excitation between about Omega 0.48 and 0.63, PHYSICS.md §3) are flagged with
    ``periodic = False`` and their ``spread_db``.
    """
    if not isinstance(system, System):
        raise ValueError(f"parameter 'system' = {system!r}: must be a hslds.System")
    if not isinstance(excitation, Excitation):
        raise ValueError(
            f"parameter 'excitation' = {excitation!r}: must be a hslds.Excitation (see "
            "hslds.paper.eccentric_excitation, Excitation.rotating_unbalance)")
    w = check_frequencies(omega)
    if protocol not in PROTOCOLS:
        raise ValueError(f"parameter 'protocol' = {protocol!r}: must be one of {PROTOCOLS}")
    solver = DormandPrince() if solver is None else solver
    if not isinstance(solver, TimeIntegrator):
        raise ValueError(
            f"parameter 'solver' = {solver!r}: must be DormandPrince, RK4 or ScipyReference")
    if settings is None:
        settings = SteadyStateSettings()
    if not isinstance(settings, SteadyStateSettings):
        raise ValueError(f"parameter 'settings' = {settings!r}: must be SteadyStateSettings")
    if options:
        names = {f.name for f in fields(SteadyStateSettings)}
        for k in options:
            if k not in names:
                raise ValueError(f"parameter '{k}' is unknown: transmissibility options are "
                                 f"{sorted(names)}")
        current = {f.name: getattr(settings, f.name) for f in fields(settings)}
        settings = SteadyStateSettings(**{**current, **options})
    bar = None
    if progress is True:
        from tqdm.auto import tqdm

        bar = tqdm(total=w.size, desc="transmissibility", unit="pt")
        last = [0]

        def progress(done, total):  # noqa: F811 - wraps the tqdm bar
            bar.update(done - last[0])
            last[0] = done
    elif progress is not None and not callable(progress):
        raise ValueError(f"parameter 'progress' = {progress!r}: must be callable or True")

    if initial is not None and not protocol.startswith("sweep"):
        raise ValueError(f"parameter 'initial' given with protocol {protocol!r}: only the "
                         "sweep protocols take a starting state")
    run_protocol = protocol
    if protocol == "linear":
        lin = linear_transmissibility(system, excitation, w)
        Q = lin.response
        initial = np.concatenate([Q.real, (1j * w[:, None] * Q).real], axis=1)
    try:
        run = steady_state(system, excitation, w, protocol=run_protocol, solver=solver,
                           settings=settings, initial=initial, chunk_size=chunk_size,
                           progress=progress)
    except SteadyStateInterrupted as exc:
        raise TransmissibilityInterrupted(_build(exc.partial)) from None
    finally:
        if bar is not None:
            bar.close()
    return _build(run)

