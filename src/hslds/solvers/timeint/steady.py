"""Steady-state periodic response by time integration, for any System (paper Eq. 1, 11).

:func:`steady_state` integrates every frequency point over a transient whose length
follows from the slowest decay rate of the linearised damped system, then over RMS
windows of whole excitation periods until two successive windows agree and the
stroboscopic (once-per-period) map closes. It returns a :class:`SteadyStateRun` with the
raw evidence (window RMS values, uniform-phase samples of the transmitted force of the
final window, per-isolator RMS forces and peak deflections, stroboscopic states,
counters, status per point); :func:`hslds.transmissibility` turns it into
transmissibility in dB. :func:`steady_state_many` does the same for many systems in one
compiled run (parameter studies), with the same bits per point.

The work is cut along three seams: the inputs are checked (:func:`_check_common`,
:func:`_job`), lowered to designs, points and sequences (:mod:`.batch`, :func:`_points`,
:func:`_sequences`), and run in chunks by the solver (:func:`_execute`, which the
solver's :meth:`~hslds.solvers.timeint.TimeIntegrator.integrate` serves).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..._validation import as_real_array, check_frequencies, check_in_range, check_positive
from ...model import DecayRate, Excitation, System
from ...results import PROTOCOLS, Interrupted
from . import _core
from .batch import (
    OUTPUT_KEYS,
    EngineBatch,
    allocate_outputs,
    default_chunk,
    design_of,
    stacked_designs,
)
from .solvers import TimeIntegrator, default_solver

__all__ = [
    "SteadyStateSettings",
    "SteadyStateRun",
    "SteadyStateInterrupted",
    "DecayRate",
    "slowest_decay_rate",
    "steady_state",
    "steady_state_many",
    "STATUS_NAMES",
    "PROTOCOLS",
]

#: human-readable status per code (index = code)
STATUS_NAMES = (
    "converged",
    "not periodic",
    "not converged",
    "diverged",
    "step limit",
    "step size too small",
    "not run",
)

#: the one interrupt exception (:class:`hslds.results.Interrupted`) under its old name
SteadyStateInterrupted = Interrupted


@dataclass(frozen=True)
class SteadyStateSettings:
    """How the steady state is reached and measured (independent of the integrator).

    Parameters
    ----------
    tol_db : float
        Target accuracy of the RMS of the transmitted force [dB]. Sets the transient
        length (residual transient of relative size ``delta = 10^(tol_db/20) - 1``) and
        the convergence test between successive windows, which allows the residual
        transient half of it (:attr:`window_tol_db`), leaving the other half to the
        integration error.
    samples_per_period : int
        Least number of uniform-phase samples of the forces per excitation period (dense
        output; even). RMS over whole periods of a periodic signal is exact for its
        harmonics below half the number of samples per period.
    band_factor : float
        The samples also resolve every frequency below ``band_factor`` times the highest
        natural frequency of the system linearised at rest: at point ``Omega`` the
        samples per period are ``max(samples_per_period, 2 ceil(band_factor omega_max /
        Omega) + 2)`` (even). At low excitation frequency the response rings at the
        natural frequencies, a high harmonic of ``Omega``, and a fixed count per period
        would alias it.
    min_windows, max_windows : int
        Number of RMS windows (at least 2 to compare). T is reported from the last one,
        so the earliest window that can be reported is window ``min_windows``.
    transient_time : float or None
        Settling time before the earliest reportable window [time units]: the windows
        before it only serve the comparison, so the integration starts sampling
        ``(min_windows - 1)`` windows earlier. ``None``: ``ln(1/delta) / rate`` with
        ``rate`` from :func:`slowest_decay_rate`. Whole periods, rounded up.
    window_time : float or None
        Target window length [time units]. ``None``: ``1 / (2 rate)`` (half an e-fold
        of the slowest transient), rounded up to whole periods (at least one).
    max_window_periods : int
        Upper bound on periods per window (high frequencies).
    periodic_tol : float
        Stroboscopic-map tolerance: the state after k periods must return to within this
        fraction of each component's amplitude for the response to count as period-k.
    divergence_factor : float
        The integration stops as diverged when a displacement (velocity) exceeds this
        multiple of the largest amplitude of the response linearised at rest, at that
        frequency.

    Notes
    -----
    PHYSICS.md §3: the paper does not state its transient or window; the slow decay
    (rate 0.03 for the paper's raft) means a few hundred time units of transient.
    """

    tol_db: float = 0.01
    samples_per_period: int = 16
    band_factor: float = 4.0
    min_windows: int = 2
    max_windows: int = 16
    transient_time: float | None = None
    window_time: float | None = None
    max_window_periods: int = 64
    periodic_tol: float = 1e-2
    divergence_factor: float = 1e3

    def __post_init__(self):
        check_in_range("tol_db", self.tol_db, 1e-9, 3.0, low_open=True)
        for name in ("samples_per_period", "min_windows", "max_windows", "max_window_periods"):
            v = getattr(self, name)
            if int(v) != v:
                raise ValueError(f"parameter '{name}' = {v!r}: must be an integer")
        check_in_range("samples_per_period", self.samples_per_period, 4, 4096)
        if self.samples_per_period % 2:
            raise ValueError(f"parameter 'samples_per_period' = {self.samples_per_period!r}: "
                             "must be even (the aliasing check splits the samples in two "
                             "uniform halves)")
        check_in_range("band_factor", self.band_factor, 0.0, 100.0)
        check_in_range("min_windows", self.min_windows, 2, 1000)
        check_in_range("max_windows", self.max_windows, self.min_windows, 1000)
        check_in_range("max_window_periods", self.max_window_periods, 1, 100000)
        if self.transient_time is not None:
            check_positive("transient_time", self.transient_time, allow_zero=True)
        if self.window_time is not None:
            check_positive("window_time", self.window_time)
        check_in_range("periodic_tol", self.periodic_tol, 0.0, 1.0, low_open=True)
        check_positive("divergence_factor", self.divergence_factor)

    @property
    def residual_fraction(self) -> float:
        """Relative transient amplitude that changes an RMS by ``tol_db`` (coherent case)."""
        return 10 ** (self.tol_db / 20) - 1

    @property
    def window_tol_db(self) -> float:
        """Bound on the residual transient extrapolated from successive windows [dB].

        Half of ``tol_db``: the other half is the integration error's. With all of it,
        points of the paper's raft (eccentric, l_hat 0.667, Omega 0.348) stopped 0.0126
        dB from a converged reference; with half, within 0.005 dB, for 1-3 % more time.
        """
        return 0.5 * self.tol_db



def slowest_decay_rate(system: System, q0=None) -> DecayRate:
    """Slowest decay rate of the system linearised at ``q0`` (default rest).

    The same as ``system.linearised(q0).decay``
    (:attr:`hslds.model.linearisation.Linearisation.decay`, which documents how the rate of
    zero-stiffness directions is obtained).
    """
    return system.linearised(q0).decay


@dataclass
class SteadyStateRun:
    """Raw per-point evidence of a steady-state computation (see :func:`steady_state`).

    Arrays have the frequency points on the leading axis, in the order of ``omega``.
    Unused trailing entries of the padded arrays are NaN.

    Attributes
    ----------
    omega : (F,) excitation frequencies [rad/time unit]
    status : (F,) int, codes of :data:`STATUS_NAMES`
    steps, rejected, nfev, sample_evals : (F,) int
        Accepted steps, rejected steps (-1 if unknown), right-hand-side evaluations of
        the integrator, force evaluations at the uniform-phase samples.
    n_windows : (F,) int, RMS windows integrated after the transient
    period : (F,) int, detected period k of the stroboscopic map (0: none up to P)
    window_periods : (F,) int, periods per window P
    transient_periods : (F,) int, whole periods of transient
    window_rms : (F, max_windows, 3) RMS of the transmitted force per window, global axes
    samples : (F, max P * samples_per_period, 3) transmitted force of the final window at
        uniform phases (``n_windows`` > 0 only)
    samples_per_period : (F,) int, uniform-phase samples per excitation period
    aliasing_db : (F,) RMS of the transmitted force from the even against the odd
        samples of the final window, largest over the measured directions [dB]: each
        half is a uniform grid of half the rate, so a small value shows the samples
        resolve the response (the full-rate RMS is far more accurate than either half)
    isolator_rms : (F, N, 3) RMS force of each isolator on the foundation, final window
    peak_deflection : (F, N, 3) largest ``|local deflection|`` of each isolator axis over
        the samples of the final window (compare with the isolators' stroke)
    strobe : (F, max_windows * max P + 1, 12) state ``(q, q')`` at every period boundary
        from the start of the first window
    state_rms : (F, 12) RMS of each state component over the final window
    residual_db : (F,) extrapolated residual transient between the last two windows [dB]
    strobe_distance : (F,) stroboscopic distance of the detected (or best) period
    y_end, t_end : final state and time of each point
    excitation_rms : (F, 3) RMS of the excitation force components ``|F_v| / sqrt(2)``
    """

    omega: np.ndarray
    status: np.ndarray
    steps: np.ndarray
    rejected: np.ndarray
    nfev: np.ndarray
    sample_evals: np.ndarray
    n_windows: np.ndarray
    period: np.ndarray
    window_periods: np.ndarray
    transient_periods: np.ndarray
    window_rms: np.ndarray
    samples: np.ndarray
    isolator_rms: np.ndarray
    peak_deflection: np.ndarray
    strobe: np.ndarray
    state_rms: np.ndarray
    residual_db: np.ndarray
    strobe_distance: np.ndarray
    y_end: np.ndarray
    t_end: np.ndarray
    excitation_rms: np.ndarray
    samples_per_period: np.ndarray
    aliasing_db: np.ndarray
    decay: DecayRate
    settings: SteadyStateSettings
    solver: TimeIntegrator
    protocol: str
    elapsed_s: float = float("nan")
    extra: dict = field(default_factory=dict)

    @property
    def period_length(self) -> np.ndarray:
        return 2 * np.pi / self.omega

    @property
    def transient_time(self) -> np.ndarray:
        """Time integrated before the first window [time units], (F,).

        The earliest reportable window (number ``min_windows``) starts
        ``(min_windows - 1) * window_time`` later, after at least the settling time
        ``settings.transient_time`` (default ``ln(1/delta) / rate``).
        """
        return self.transient_periods * self.period_length

    @property
    def window_time(self) -> np.ndarray:
        """Length of each RMS window [time units], (F,)."""
        return self.window_periods * self.period_length

    @property
    def status_names(self) -> list[str]:
        return [STATUS_NAMES[int(s)] for s in self.status]

    def final_samples(self, i: int) -> np.ndarray:
        """Transmitted force at the uniform phases of point i's final window, (n, 3)."""
        n = int(self.window_periods[i]) * int(self.samples_per_period[i])
        return self.samples[i, :n]


# ----------------------------------------------------------------------- helpers
def samples_per_period(settings: SteadyStateSettings, omega, omega_max: float) -> np.ndarray:
    """Uniform-phase samples per period at each frequency (even), see SteadyStateSettings."""
    omega = np.asarray(omega, dtype=float)
    band = 2 * np.ceil(settings.band_factor * omega_max / omega - 1e-9).astype(np.int64) + 2
    return np.maximum(int(settings.samples_per_period), band).astype(np.int64)


@dataclass
class _Job:
    """One (system, excitation, grid, protocol) computation, lowered to points."""

    system: System
    excitation: Excitation
    omega: np.ndarray
    protocol: str
    design: object
    pts: dict
    extra: dict
    order: np.ndarray          # local point indices in the order they run
    seq_len: np.ndarray        # lengths of its sequences (along order)
    y_start: np.ndarray        # (n_seq, 12)
    out: dict = field(default_factory=dict)


# ------------------------------------------------------------------ 1. inputs
def _check_common(solver, settings, chunk_size, progress):
    solver = default_solver() if solver is None else solver
    if not isinstance(solver, TimeIntegrator):
        raise ValueError(
            f"parameter 'solver' = {solver!r}: must be a TimeIntegrator (DormandPrince853, "
            "DormandPrince, Tsit5, RK4, ScipyReference)"
        )
    settings = SteadyStateSettings() if settings is None else settings
    if not isinstance(settings, SteadyStateSettings):
        raise ValueError(f"parameter 'settings' = {settings!r}: must be SteadyStateSettings")
    if chunk_size is not None:
        check_positive("chunk_size", chunk_size)
    if progress is not None and not callable(progress):
        raise ValueError(f"parameter 'progress' = {progress!r}: must be callable")
    return solver, settings


def _check_job(system, excitation, omega, protocol, initial, name=""):
    """Validated ``(system, excitation, w, protocol, y_start)`` of one job."""
    if not isinstance(system, System):
        raise ValueError(f"parameter 'system{name}' = {system!r}: must be a hslds.System")
    if not isinstance(excitation, Excitation):
        raise ValueError(
            f"parameter 'excitation{name}' = {excitation!r}: must be a hslds.Excitation"
        )
    w = check_frequencies(omega)
    if protocol not in PROTOCOLS:
        raise ValueError(f"parameter 'protocol' = {protocol!r}: must be one of "
                         f"{tuple(PROTOCOLS)}")
    F = w.size
    if protocol == "linear":
        if initial is None:
            raise ValueError("parameter 'initial' is missing: protocol 'linear' needs (F, 12)")
        y0 = as_real_array("initial", initial, (F, 12))
    elif protocol.startswith("sweep"):
        y0 = (np.zeros((1, 12)) if initial is None
              else as_real_array("initial", initial, (12,))[None, :])
    else:
        if initial is not None:
            raise ValueError(
                "parameter 'initial' given with protocol 'rest': the rest protocol starts "
                "every point from rest; use 'linear' or a sweep"
            )
        y0 = np.zeros((F, 12))
    return system, excitation, w, protocol, np.ascontiguousarray(y0, dtype=float)


# ------------------------------------------------------------------ 2. lowering
def _points(design, excitation, w, settings, solver):
    """Per-point inputs of the engine at the frequencies ``w`` of one job."""
    lin = design.linearised
    decay = lin.decay
    rate = decay.rate
    period = 2 * np.pi / w
    delta = settings.residual_fraction
    t_tr = (math.log(1.0 / delta) / rate if settings.transient_time is None
            else settings.transient_time)
    t_win = 0.5 / rate if settings.window_time is None else settings.window_time
    P = np.clip(np.ceil(t_win / period - 1e-9), 1, settings.max_window_periods).astype(np.int64)
    # the settling time ends where the earliest reportable window begins; the windows
    # before that one are compared with it, never reported
    n_early = (int(settings.min_windows) - 1) * P
    n_tr = np.maximum(np.ceil(t_tr / period - 1e-9).astype(np.int64) - n_early, 0)
    A = excitation.amplitude_at(w)  # (F, 6) complex
    ref = np.abs(A[:, :3]) / math.sqrt(2.0)
    # response scales per point (so that a point's result never depends on the rest of
    # the grid): the largest amplitude of the system linearised at rest
    Q = lin.frequency_response(A, w)
    q_scale = np.max(np.abs(Q), axis=1)
    v_scale = q_scale * w
    w_max = lin.omega_max
    prm = solver.engine_parameters(period, q_scale, v_scale, w_max, rate)
    F = w.size
    bound_q = settings.divergence_factor * q_scale
    bound_v = settings.divergence_factor * v_scale
    pts = dict(
        Ar=np.ascontiguousarray(A.real), Ai=np.ascontiguousarray(A.imag), omega=w,
        n_tr=n_tr, P=P, n_samp=samples_per_period(settings, w, w_max),
        atol=np.ascontiguousarray(prm.atol, dtype=float),
        h_init=np.asarray(prm.h_init, dtype=float), h_max=np.asarray(prm.h_max, dtype=float),
        bound_q=bound_q, bound_v=bound_v, ref=ref, conv_rate=np.full(F, rate),
        relax_rate=np.asarray(prm.relax_rate, dtype=float))
    extra = {"transient_time_target": t_tr, "window_time_target": t_win,
             "divergence_bound_q": bound_q, "divergence_bound_v": bound_v,
             "omega_max": w_max}
    return pts, extra, prm


def _sequences(protocol, w, y0):
    """``(order, seq_len, y_start)`` of one job: independent points, or one sweep."""
    F = w.size
    if protocol == "sweep-up":
        return np.argsort(w, kind="stable"), np.array([F]), y0
    if protocol == "sweep-down":
        return np.argsort(-w, kind="stable"), np.array([F]), y0
    return np.arange(F), np.ones(F, dtype=np.int64), y0


def _job(system, excitation, w, protocol, y0, settings, solver):
    design = design_of(system)
    pts, extra, prm = _points(design, excitation, w, settings, solver)
    order, seq_len, y_start = _sequences(protocol, w, y0)
    return _Job(system, excitation, w, protocol, design, pts, extra, order, seq_len, y_start), prm


# ------------------------------------------------------------------ 3. running
def _allocate(job, settings):
    F = job.omega.size
    P, ns = job.pts["P"], job.pts["n_samp"]
    job.out = allocate_outputs(F, job.system.n_isolators, int(np.max(P * ns)),
                               int(settings.max_windows) * int(P.max()) + 1,
                               int(settings.max_windows))


def _run(job, solver, settings, elapsed):
    """The :class:`SteadyStateRun` of one job from its outputs."""
    out = job.out
    c = out["counts"]
    info = out["info"]
    pts = job.pts
    extra = dict(job.extra)
    lowered = job.design.lowered.get(bool(getattr(solver, "split_linear", False)))
    if lowered is not None:
        extra["kernel_axes_per_rhs"] = lowered.n_kernel_axes
    # contraction gate per point (_core.GATE_*: 0 never opened, 1 relaxed after it, 2
    # rolled back to it) and the time it opened [time units] (NaN: never)
    extra["contraction_gate"] = c[:, _core.C_GATE].copy()
    extra["gate_time"] = info[:, _core.I_TGATE].copy()
    extra["gate_block"] = info[:, _core.I_GATE_BLOCK].copy()
    return SteadyStateRun(
        omega=job.omega, status=c[:, _core.C_STATUS].copy(), steps=c[:, _core.C_STEPS].copy(),
        rejected=c[:, _core.C_REJECTED].copy(), nfev=c[:, _core.C_NFEV].copy(),
        sample_evals=np.nan_to_num(info[:, _core.I_SAMPLE_FEV]).astype(np.int64),
        n_windows=c[:, _core.C_WINDOWS].copy(), period=c[:, _core.C_PERIOD].copy(),
        window_periods=pts["P"], transient_periods=pts["n_tr"], window_rms=out["win_rms"],
        samples=out["samples"], isolator_rms=out["iso_rms"],
        peak_deflection=out["iso_peak"], strobe=out["strobe"],
        state_rms=out["state_rms"], residual_db=info[:, _core.I_RESIDUAL_DB].copy(),
        strobe_distance=info[:, _core.I_STROBE_DIST].copy(), y_end=out["y_end"],
        t_end=info[:, _core.I_TEND].copy(), excitation_rms=pts["ref"],
        samples_per_period=pts["n_samp"], aliasing_db=info[:, _core.I_ALIAS_DB].copy(),
        decay=job.design.linearised.decay, settings=settings, solver=solver,
        protocol=job.protocol, elapsed_s=elapsed, extra=extra)


def _plan(jobs, chunk_size, progress, threads):
    """Global sequences and the chunks that run them.

    Returns ``(job_of, local_of, order, seq_ptr, y_start, chunks)``: point number i
    (jobs' points concatenated) belongs to job ``job_of[i]`` as its point
    ``local_of[i]``; ``chunks`` is a list of lists of pieces ``(sequence, m0, m1)`` of
    the global ``order``. Independent points run in chunks of ``chunk_size`` sequences;
    sweeps in pieces of ``chunk_size`` points, the k-th piece of every sweep in chunk k
    (a sweep's pieces in order, each from the state the previous one ended in).
    """
    offs = np.cumsum([0] + [j.omega.size for j in jobs])
    job_of = np.repeat(np.arange(len(jobs)), [j.omega.size for j in jobs])
    local_of = np.concatenate([np.arange(j.omega.size) for j in jobs])
    order = np.concatenate([j.order + offs[k] for k, j in enumerate(jobs)]).astype(np.int64)
    seq_len = np.concatenate([j.seq_len for j in jobs]).astype(np.int64)
    seq_ptr = np.zeros(seq_len.size + 1, dtype=np.int64)
    np.cumsum(seq_len, out=seq_ptr[1:])
    y_start = np.ascontiguousarray(np.concatenate([j.y_start for j in jobs]))
    single = np.flatnonzero(seq_len == 1)
    multi = np.flatnonzero(seq_len > 1)
    chunks = []
    if (multi.size and single.size and not chunk_size and progress is None
            and order.size <= 4096):
        # independent points and sweeps together in one call: the lanes take the sweeps
        # first and share the points out (a sweep runs on one thread; alone, the other
        # threads would wait)
        chunks.append([(int(j), int(seq_ptr[j]), int(seq_ptr[j + 1]))
                       for j in range(seq_len.size)])
        return job_of, local_of, order, seq_ptr, y_start, chunks
    if single.size:
        c = int(chunk_size) if chunk_size else default_chunk(single.size, threads,
                                                              progress is not None, False)
        for a in range(0, single.size, c):
            chunks.append([(int(j), int(seq_ptr[j]), int(seq_ptr[j + 1]))
                           for j in single[a:a + c]])
    if multi.size:
        longest = int(seq_len[multi].max())
        if chunk_size:
            c = int(chunk_size)
        elif progress is not None:
            c = default_chunk(longest, threads, True, True)
        else:
            # sweeps side by side run in rounds, each waiting for its slowest piece: as
            # few rounds as Ctrl-C allows (pieces of at most 512 points)
            c = min(longest, 512)
        for a in range(0, longest, c):
            piece = [(int(j), int(seq_ptr[j]) + a, int(min(seq_ptr[j] + a + c, seq_ptr[j + 1])))
                     for j in multi if seq_ptr[j] + a < seq_ptr[j + 1]]
            chunks.append(piece)
    return job_of, local_of, order, seq_ptr, y_start, chunks


def _execute(jobs, solver, settings, prm, chunk_size, progress):
    """Run every job's points (jobs of stackable designs together) into their outputs."""
    import numba

    threads = numba.get_num_threads()
    for job in jobs:
        _allocate(job, settings)
    total = sum(j.omega.size for j in jobs)
    done = 0
    groups = {}
    for k, job in enumerate(jobs):
        groups.setdefault(job.design.shape_key, []).append(k)
    for members in groups.values():
        gjobs = [jobs[k] for k in members]
        designs, dindex = [], {}
        for job in gjobs:
            if id(job.design) not in dindex:
                dindex[id(job.design)] = len(designs)
                designs.append(job.design)
        points = {key: np.ascontiguousarray(np.concatenate([j.pts[key] for j in gjobs]))
                  for key in gjobs[0].pts}
        points["design"] = np.repeat(np.array([dindex[id(j.design)] for j in gjobs],
                                              dtype=np.int64),
                                     [j.omega.size for j in gjobs])
        job_of, local_of, order, seq_ptr, y_start, chunks = _plan(gjobs, chunk_size,
                                                                  progress, threads)
        carry = y_start.copy()
        stacked = stacked_designs(designs)
        for chunk in chunks:
            order_c = np.concatenate([order[m0:m1] for _, m0, m1 in chunk])
            lens = np.array([m1 - m0 for _, m0, m1 in chunk], dtype=np.int64)
            seq_ptr_c = np.zeros(lens.size + 1, dtype=np.int64)
            np.cumsum(lens, out=seq_ptr_c[1:])
            y_start_c = np.ascontiguousarray(carry[[j for j, _, _ in chunk]])
            out_c, scatter = _chunk_outputs(gjobs, job_of, local_of, order_c, settings)
            batch = EngineBatch(designs, stacked, points, prm, settings, order_c, seq_ptr_c,
                                y_start_c, out_c)
            solver.integrate(batch)
            if scatter:
                _scatter(gjobs, job_of, local_of, order_c, out_c)
            # each sequence's final state, for its next piece (rest after a failure)
            seqs = np.array([j for j, _, _ in chunk], dtype=np.int64)
            ends = seq_ptr_c[1:] - 1
            failed = out_c["counts"][ends, _core.C_STATUS] >= _core.DIVERGED
            carry[seqs] = np.where(failed[:, None], 0.0, out_c["y_end"][ends])
            done += order_c.size
            if progress is not None:
                progress(done, total)


def _chunk_outputs(jobs, job_of, local_of, order_c, settings):
    """Output arrays of a chunk: views of its job's outputs when the chunk is a run of
    consecutive points of one job (no copies), otherwise new arrays to scatter."""
    i0 = order_c[0]
    jb = job_of[i0]
    loc = local_of[order_c]
    if np.all(job_of[order_c] == jb) and np.all(np.diff(loc) == 1):
        a, b = int(loc[0]), int(loc[-1]) + 1
        return {k: v[a:b] for k, v in jobs[jb].out.items()}, False
    n_samples = max(jobs[k].out["samples"].shape[1] for k in np.unique(job_of[order_c]))
    n_strobe = max(jobs[k].out["strobe"].shape[1] for k in np.unique(job_of[order_c]))
    n_iso = jobs[jb].out["iso_rms"].shape[1]
    return allocate_outputs(order_c.size, n_iso, n_samples, n_strobe,
                            int(settings.max_windows)), True


def _scatter(jobs, job_of, local_of, order_c, out_c):
    jb = job_of[order_c]
    loc = local_of[order_c]
    for k in np.unique(jb):
        rows = np.flatnonzero(jb == k)
        dst = jobs[k].out
        li = loc[rows]
        for key in OUTPUT_KEYS:
            d = dst[key]
            if d.ndim >= 2 and key in ("samples", "strobe"):
                d[li] = out_c[key][rows, :d.shape[1]]
            else:
                d[li] = out_c[key][rows]


# ------------------------------------------------------------------ public
def steady_state(system: System, excitation: Excitation, omega, *, protocol: str = "rest",
                 solver: TimeIntegrator | None = None,
                 settings: SteadyStateSettings | None = None,
                 initial=None, chunk_size: int | None = None,
                 progress=None) -> SteadyStateRun:
    """Steady-state response at each excitation frequency by time integration.

    Parameters
    ----------
    system : System
    excitation : Excitation
        Harmonic forces and moments (any complex amplitudes; ``frequency_power = 2`` for
        rotating unbalance).
    omega : array_like (F,)
        Excitation frequencies [rad/time unit], each > 0.
    protocol : {"rest", "linear", "sweep-up", "sweep-down"}
        Initial condition of each point (:data:`hslds.results.PROTOCOLS`): from rest (the
        paper's ode45 runs), from the given ``initial`` states (the linear steady state
        for ``"linear"``), or carried from the previous point of an increasing /
        decreasing sweep (the first point starts from rest): jumps and hysteresis of the
        nonlinear response.
    solver : TimeIntegrator, optional
        Default :class:`DormandPrince853` (``rtol=1e-4``, a uniform tolerance).
    settings : SteadyStateSettings, optional
    initial : ndarray, optional
        ``protocol="linear"``: states ``(q, q')`` at t = 0 of every point, (F, 12).
        Sweeps: state at t = 0 of the first point of the sweep, (12,) (default rest).
    chunk_size : int, optional
        Points per compiled call (progress and Ctrl-C granularity).
    progress : callable, optional
        ``progress(n_done, n_total)`` after each chunk.

    Returns
    -------
    SteadyStateRun

    Raises
    ------
    ValueError
        Bad input, before any integration.
    hslds.results.Interrupted
        On KeyboardInterrupt, with the points computed so far in ``.partial`` (the
        others "not run"); also importable as ``SteadyStateInterrupted``.

    Notes
    -----
    Time t = 0 is phase 0 of ``F(t) = Re(A e^{i Omega t})``; transient and windows are
    whole periods, so every window starts at phase 0 and the stroboscopic map samples
    phase 0. Paper Eq. (11)-(13); PHYSICS.md §3.
    """
    t_start = time.perf_counter()
    job_in = _check_job(system, excitation, omega, protocol, initial)
    solver, settings = _check_common(solver, settings, chunk_size, progress)
    job, prm = _job(*job_in, settings, solver)
    try:
        _execute([job], solver, settings, prm, chunk_size, progress)
    except KeyboardInterrupt:
        raise Interrupted(_run(job, solver, settings, time.perf_counter() - t_start),
                          "steady-state computation") from None
    return _run(job, solver, settings, time.perf_counter() - t_start)


def steady_state_many(systems, excitations, omega, *, protocol: str = "rest",
                      solver: TimeIntegrator | None = None,
                      settings: SteadyStateSettings | None = None, initial=None,
                      chunk_size: int | None = None, progress=None) -> list:
    """:func:`steady_state` for many systems (designs) in one compiled run.

    Every (system, excitation, frequency grid) is a job; the jobs' points run together,
    in parallel over all of them (sweeps: the jobs' sweeps side by side), with the set-up
    of each distinct System done once (lowering, linearisation, decay rate) and systems
    of equal array shapes stacked into one call. Each point's result is the same, bit for
    bit, as from :func:`steady_state` on its system alone.

    Parameters
    ----------
    systems : sequence of System (J,)
    excitations : Excitation or sequence of Excitation (J,)
        One for all jobs, or one per job.
    omega : array_like (F,) or sequence of J arrays
        One grid for all jobs, or one per job.
    protocol : str or sequence of J str
        One protocol for all jobs, or one per job.
    solver, settings, chunk_size, progress
        As for :func:`steady_state` (``progress(n_done, n_total)`` counts the points of
        all jobs).
    initial : sequence of J entries, optional
        Per job, as ``initial`` of :func:`steady_state` (``None`` entries allowed).

    Returns
    -------
    list of SteadyStateRun (J,)

    Raises
    ------
    ValueError
        Bad input (naming the job), before any integration.
    hslds.results.Interrupted
        On KeyboardInterrupt; ``.partial`` is the list of runs, points not reached
        "not run".
    """
    t_start = time.perf_counter()
    systems = list(systems) if not isinstance(systems, System) else [systems]
    J = len(systems)
    if J == 0:
        raise ValueError("parameter 'systems' is empty: give at least one System")
    exc = _per_job("excitations", excitations, J, Excitation)
    grids = _per_job_grid(omega, J)
    inits = [None] * J if initial is None else list(initial)
    if len(inits) != J:
        raise ValueError(f"parameter 'initial' has {len(inits)} entries: must have one per "
                         f"system ({J})")
    protos = [protocol] * J if isinstance(protocol, str) else list(protocol)
    if len(protos) != J:
        raise ValueError(f"parameter 'protocol' has {len(protos)} entries: must be one "
                         f"protocol or one per system ({J})")
    solver, settings = _check_common(solver, settings, chunk_size, progress)
    checked = [_check_job(systems[k], exc[k], grids[k], protos[k], inits[k], f"[{k}]")
               for k in range(J)]
    jobs = []
    prm = None
    for c in checked:
        job, p = _job(*c, settings, solver)
        jobs.append(job)
        prm = p if prm is None else prm
    try:
        _execute(jobs, solver, settings, prm, chunk_size, progress)
    except KeyboardInterrupt:
        el = time.perf_counter() - t_start
        raise Interrupted([_run(j, solver, settings, el) for j in jobs],
                          "steady-state computation") from None
    el = time.perf_counter() - t_start
    return [_run(j, solver, settings, el) for j in jobs]


def _per_job(name, value, J, kind):
    if isinstance(value, kind):
        return [value] * J
    vals = list(value)
    if len(vals) != J:
        raise ValueError(f"parameter '{name}' has {len(vals)} entries: must be one "
                         f"{kind.__name__} or one per system ({J})")
    return vals


def _per_job_grid(omega, J):
    if isinstance(omega, np.ndarray) and omega.ndim == 2:
        omega = list(omega)
    if isinstance(omega, (list, tuple)) and omega and np.ndim(omega[0]) == 1:
        if len(omega) != J:
            raise ValueError(f"parameter 'omega' has {len(omega)} grids: must be one grid or "
                             f"one per system ({J})")
        return list(omega)
    return [omega] * J
