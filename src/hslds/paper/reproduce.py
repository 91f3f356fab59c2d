"""Regenerate the paper's figures into a directory: scheduling, workers, safe files, reuse.

:func:`run_figures` is what ``hslds reproduce`` runs, usable from a notebook::

    from hslds.paper.reproduce import run_figures
    run = run_figures([6, 7], "out", jobs=2)
    run.written, run.report          # figures computed, path of report.html

It never prints: progress goes to the optional ``progress(event)`` callback.

Guarantees (issue 11.4):

- every figure is computed into a private temporary directory and its files are moved
  under their final names only when all of them are complete, by the parent process with
  SIGINT and SIGTERM held back for those few renames: no final-named file is ever part of
  an unfinished figure (the figure's ``.json`` is moved last);
- the worker processes die with their parent, whatever signal ends it (Linux:
  ``PR_SET_PDEATHSIG``), and are killed by it when the run is interrupted;
- a manifest (``manifest.json``) records, per figure, a key hashing the hslds version,
  its source files (all but the command line, the report and this runner), the main
  dependencies' versions and the figure function's parameters;
  a rerun reuses every figure whose key and files still match (``force=True``
  recomputes);
- a lock file (``.hslds-reproduce.lock``, holding the PID, locked with ``flock``) refuses
  a second run into a directory in use; a lock left by a process that died is stale (no
  one holds the ``flock``) and is taken over.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.metadata
import inspect
import json
import math
import os
import shutil
import signal
import sys
import time
import traceback
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from .._process import die_with_parent, signals_held
from ..results import Interrupted

__all__ = ["FIGURE_NUMBERS", "FigureEvent", "FigureRun", "DirectoryInUse", "run_figures",
           "figure_key", "available_cores", "LOCK_NAME", "MANIFEST_NAME"]

#: the figures of the paper that can be regenerated (Fig. 1 is the paper's schematic)
FIGURE_NUMBERS = tuple(range(2, 14))
LOCK_NAME = ".hslds-reproduce.lock"
MANIFEST_NAME = "manifest.json"
_TMP_PREFIX = ".tmp-fig"
#: the files of one figure, in the order they are moved into place (the .json last: a
#: figure whose .json is in place and matches the manifest is complete)
FIGURE_SUFFIXES = ("png", "svg", "csv", "nc", "json")
_DEPENDENCIES = ("numpy", "scipy", "numba", "matplotlib", "xarray")


class DirectoryInUse(RuntimeError):
    """Another run is writing into the output directory (its lock is held)."""


@dataclass(frozen=True)
class FigureEvent:
    """What :func:`run_figures` reports to its ``progress`` callback.

    ``kind`` is one of ``"compiling"`` (the solvers are being compiled; ``estimate_s``
    is the expected time), ``"compiled"`` (``elapsed_s`` taken), ``"reused"`` (the
    figure ``number`` is complete from an earlier run with the same key), ``"done"``
    (computed and written; ``elapsed_s`` its compute time) or ``"failed"`` (``error``
    is the last line of the traceback). ``done``/``total`` count the figures settled.
    """

    kind: str
    number: int | None = None
    done: int = 0
    total: int = 0
    elapsed_s: float = float("nan")
    estimate_s: float = float("nan")
    error: str = ""
    result: object = None


@dataclass
class FigureRun:
    """Record of a :func:`run_figures` call.

    Attributes
    ----------
    out_dir : Path
    requested : list of int
        The figures asked for, in order.
    results : list of FigureResult
        One per figure computed or reused (without the live matplotlib figure and
        dataset: the files hold them), sorted by number.
    written, reused : list of int
        Figures computed and written in this run; figures taken from an earlier run.
    failures : dict int -> str
        Figure number -> one-line reason (the traceback is in ``figNN.error.txt``).
    timings : dict int -> dict
        Per figure: ``compute_s``, ``save_s``, ``worker`` (PID), or ``reused``.
    jobs : int
    compile_s : float
        Time spent compiling the solvers before the figures (0 if they were ready).
    elapsed_s : float
        Wall time of the whole run [s].
    report : Path or None
        ``report.html``, when written (not after an interruption).
    interrupted : bool
    """

    out_dir: Path
    requested: list
    results: list = field(default_factory=list)
    written: list = field(default_factory=list)
    reused: list = field(default_factory=list)
    failures: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    jobs: int = 1
    compile_s: float = 0.0
    elapsed_s: float = float("nan")
    report: Path | None = None
    interrupted: bool = False

    @property
    def status(self) -> str:
        """``"interrupted"``, ``"failed"`` (no figure), ``"partial"`` or ``"completed"``."""
        if self.interrupted:
            return "interrupted"
        if self.failures and not self.results:
            return "failed"
        return "partial" if self.failures else "completed"

    @property
    def success(self) -> bool:
        return self.status == "completed"

    @property
    def message(self) -> str:
        parts = [f"{len(self.written)} figure(s) computed"]
        if self.reused:
            parts.append(f"{len(self.reused)} reused from an earlier run "
                         f"({', '.join(f'fig{n:02d}' for n in sorted(self.reused))})")
        if self.failures:
            parts.append(f"{len(self.failures)} failed "
                         f"({', '.join(f'fig{n:02d}' for n in sorted(self.failures))})")
        if self.interrupted:
            parts.append("interrupted")
        return "; ".join(parts)


# ------------------------------------------------------------------ keys and manifest
#: sources that do not change what a figure contains (the command line, the report,
#: this runner, the warm-up): left out of the key
_NOT_FIGURE_SOURCES = ("cli/", "report/", "paper/reproduce.py", "warmup.py", "_process.py")


def _source_digest() -> str:
    """SHA-256 over the hslds package's Python sources that can change a figure."""
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        if rel.startswith(_NOT_FIGURE_SOURCES):
            continue
        h.update(rel.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _versions() -> dict:
    out = {}
    for name in _DEPENDENCIES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "absent"
    return out


def figure_key(number: int, function, *, source_digest: str | None = None) -> str:
    """The key a figure's files are valid for: hslds version and sources, dependency
    versions, and the figure function's name and default parameters (SHA-256, hex)."""
    from .. import __version__

    try:
        params = {k: repr(p.default) for k, p in inspect.signature(function).parameters.items()}
    except (TypeError, ValueError):
        params = {}
    payload = {"hslds": __version__, "sources": source_digest or _source_digest(),
               "versions": _versions(), "figure": number,
               "function": f"{getattr(function, '__module__', '')}."
                           f"{getattr(function, '__qualname__', repr(function))}",
               "parameters": params, "python": sys.version.split()[0]}
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def _read_manifest(out_dir: Path) -> dict:
    try:
        doc = json.loads((out_dir / MANIFEST_NAME).read_text())
        figures = doc.get("figures", {})
        return figures if isinstance(figures, dict) else {}
    except (OSError, ValueError, AttributeError):
        return {}


def _write_json_atomic(path: Path, obj):
    tmp = path.with_name(f".{path.name}.{os.getpid()}.part")
    tmp.write_text(json.dumps(obj, indent=2, default=_json_default))
    tmp.replace(path)


def _json_default(obj):
    import numpy as np

    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    return str(obj)


def _file_record(path: Path) -> dict:
    st = path.stat()
    return {"size": st.st_size, "mtime_ns": st.st_mtime_ns}


def _complete_from_manifest(out_dir: Path, number: int, key: str, manifest: dict):
    """The FigureResult (no live figure) of a complete earlier figure, or None."""
    from .figures import Claim, FigureResult

    entry = manifest.get(str(number))
    if not isinstance(entry, dict) or entry.get("key") != key:
        return None
    files = entry.get("files", {})
    stem = f"fig{number:02d}"
    for suffix in FIGURE_SUFFIXES:
        path = out_dir / f"{stem}.{suffix}"
        rec = files.get(suffix)
        try:
            if rec is None or _file_record(path) != rec:
                return None
        except OSError:
            return None
    try:
        meta = json.loads((out_dir / f"{stem}.json").read_text())
        claims = [Claim(**c) for c in meta.get("claims", [])]
        return FigureResult(number, meta["title"], meta["caption"], None, None, claims,
                            meta.get("metadata", {}), float(meta.get("elapsed_s", math.nan)))
    except (OSError, ValueError, KeyError, TypeError):
        return None


# ------------------------------------------------------------------ the directory lock
@contextmanager
def _directory_lock(out_dir: Path):
    """Hold ``LOCK_NAME`` in out_dir (flock + PID); DirectoryInUse if another run has it.

    The ``flock`` is released by the kernel when its holder dies, however it dies: a lock
    file nobody holds is stale and is simply taken over.
    """
    import fcntl

    path = out_dir / LOCK_NAME
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            try:
                holder = os.pread(fd, 200, 0).decode(errors="replace").split()
            except OSError:
                holder = []
            os.close(fd)
            pid = holder[0] if holder else "unknown"
            raise DirectoryInUse(
                f"directory '{out_dir}' is in use by another hslds reproduce (PID {pid}; "
                f"lock {path}): wait for it to finish or choose another --out") from None
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # the holder removed it between our open and our lock: again
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()} {time.strftime('%Y-%m-%dT%H:%M:%S')}\n".encode(), 0)
        yield path
    finally:
        # removed while still held: a run waiting on the old file then finds it gone
        # and its own open creates a fresh one
        path.unlink(missing_ok=True)
        os.close(fd)


# ------------------------------------------------------------------ workers
def available_cores() -> int:
    """Cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # not on Linux
        return max(1, os.cpu_count() or 1)


def _worker_init(numba_threads: int, parent_pid: int):
    die_with_parent(parent_pid)
    # Ctrl-C goes to the whole process group: only the parent acts on it (it kills the
    # workers); a worker writes only into its private temporary directory anyway
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # SIGTERM to the group: a worker ends at once (the default action), the parent cleans up
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        import numba

        numba.set_num_threads(max(1, min(numba_threads, numba.config.NUMBA_NUM_THREADS)))
    except (ImportError, ValueError):  # threads are an optimisation only
        pass


def _compute_figure(number: int, tmp_dir: str):
    """Compute one figure and write its files into ``tmp_dir`` (worker or in-process).

    Returns ``(number, result_without_figure_or_None, timing, error_text_or_None)``. An
    ``Exception`` of the figure function becomes an error record (the other figures go on);
    ``KeyboardInterrupt`` propagates.
    """
    from .figures import FIGURES, FigureResult

    timing = {"worker": os.getpid()}
    t0 = time.perf_counter()
    try:
        result = FIGURES[number]()
        timing["compute_s"] = time.perf_counter() - t0
        if not isinstance(result, FigureResult):
            raise TypeError(f"figure function for Fig. {number} returned "
                            f"{type(result).__name__}, not a FigureResult")
        if result.number != number:
            raise ValueError(f"figure function for Fig. {number} returned Fig. {result.number}")
        if not (isinstance(result.elapsed_s, float) and math.isfinite(result.elapsed_s)):
            result.elapsed_s = timing["compute_s"]
        t1 = time.perf_counter()
        result.save(tmp_dir)
        timing["save_s"] = time.perf_counter() - t1
    except Exception:  # noqa: BLE001 - one failing figure must not stop the others
        timing.setdefault("compute_s", time.perf_counter() - t0)
        return number, None, timing, traceback.format_exc()
    finally:
        import matplotlib.pyplot as plt

        plt.close("all")
    # the matplotlib figure and the dataset stay in the worker (the files hold them), so
    # only the light part crosses the process boundary
    lite = dataclasses.replace(result, figure=None, data=None)
    return number, lite, timing, None


def _compile_before_fork(order):
    """Load (compiling if needed) the solvers' serial code in the parent before forking.

    Forked workers inherit it instead of each compiling the same numba kernels at the same
    time. Only serial code runs here (one static solve): the parent must not start a numba
    parallel region before it forks (GNU OpenMP aborts a forked child), and every
    transmissibility runs the engine's parallel driver, so the dynamic figures' workers
    load their kernels from the disk cache themselves (seconds).
    """
    import numpy as np

    from ..solvers.statics import static_equilibrium
    from .raft import standard_system

    raft = standard_system(0.9)
    if any(n <= 5 for n in order):
        static_equilibrium(raft, np.array([0.01, 0.0, 0.01, 0.0, 0.0, 0.0]))


def _previous_timing(out_dir: Path, number: int) -> float | None:
    try:
        meta = json.loads((out_dir / f"fig{number:02d}.json").read_text())
        value = float(meta.get("elapsed_s"))
        return value if math.isfinite(value) else None
    except (OSError, ValueError, TypeError, AttributeError):
        return None


def _schedule(numbers, out_dir: Path):
    """Longest first (by the previous run's timings in out_dir; unknown ones first)."""
    def key(n):
        t = _previous_timing(out_dir, n)
        return (0 if t is None else 1, -(t or 0.0), -n)

    return sorted(numbers, key=key)


def _remove_temporaries(out_dir: Path):
    for path in out_dir.glob(_TMP_PREFIX + "*"):
        shutil.rmtree(path, ignore_errors=True)
    for path in out_dir.glob("*.part"):
        path.unlink(missing_ok=True)


# ------------------------------------------------------------------ the runner
def run_figures(numbers=None, out_dir="out", *, jobs: int | None = None, force: bool = False,
                progress=None, report: bool = True, command: str = "",
                warm_up: bool = True) -> FigureRun:
    """Regenerate paper figures into ``out_dir`` (files per figure, report.html, run.json).

    Parameters
    ----------
    numbers : iterable of int, optional
        Figures to make (2-13; default all). Figures whose module failed to import are
        recorded as failures.
    out_dir : path-like
        Output directory (created). Per figure ``figNN.png/.svg/.csv/.nc/.json``
        (``figNN.error.txt`` when it failed), plus ``report.html``, ``run.json`` and
        ``manifest.json``.
    jobs : int, optional
        Worker processes (default: one per core, at most one per figure); 1 computes in
        this process.
    force : bool
        Recompute every figure even if an earlier run left it complete with the same key.
    progress : callable, optional
        ``progress(FigureEvent)`` for every event (compiling, reused, done, failed).
    report : bool
        Write report.html and run.json at the end.
    command : str
        The command line recorded in run.json and the report.
    warm_up : bool
        Compile the solvers first (in a separate process, once per installation, see
        :mod:`hslds.warmup`) when they are not compiled yet, reporting it as a phase.

    Returns
    -------
    FigureRun

    Raises
    ------
    ValueError
        Bad ``numbers`` or ``jobs``, before any work.
    DirectoryInUse
        Another run holds out_dir's lock.
    OSError
        out_dir cannot be created or written.
    hslds.results.Interrupted
        Ctrl-C (or SIGTERM turned into KeyboardInterrupt by the caller); ``.partial`` is
        the FigureRun so far. The workers are killed, temporaries removed, every figure
        completed so far is in place and in the manifest.
    """
    from .figures import FIGURES

    requested = list(FIGURE_NUMBERS if numbers is None else numbers)
    for n in requested:
        if isinstance(n, bool) or not isinstance(n, int) or n not in FIGURE_NUMBERS:
            raise ValueError(f"parameter 'numbers' contains {n!r}: figures are 2-13")
    requested = list(dict.fromkeys(requested))
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise ValueError(f"parameter 'jobs' = {jobs!r}: must be an integer >= 1")
    if progress is not None and not callable(progress):
        raise ValueError(f"parameter 'progress' = {progress!r}: must be callable")
    emit = progress or (lambda event: None)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    run = FigureRun(out_dir=out, requested=requested)
    runnable = [n for n in requested if n in FIGURES]
    for n in requested:
        if n not in FIGURES:
            run.failures[n] = "not available in this installation (figure module failed to import)"

    with _directory_lock(out):
        _remove_temporaries(out)
        digest = _source_digest()
        keys = {n: figure_key(n, FIGURES[n], source_digest=digest) for n in runnable}
        manifest = _read_manifest(out)
        total = len(requested)
        todo = []
        for n in runnable:
            previous = None if force else _complete_from_manifest(out, n, keys[n], manifest)
            if previous is None:
                todo.append(n)
                continue
            run.results.append(previous)
            run.reused.append(n)
            run.timings[n] = {"reused": True, "compute_s": previous.elapsed_s}
            emit(FigureEvent("reused", n, len(run.results) + len(run.failures), total,
                             elapsed_s=previous.elapsed_s, result=previous))
        jobs = min(jobs or available_cores(), max(1, len(todo)))
        run.jobs = jobs
        order = _schedule(todo, out)

        def settle(number, result, timing, error):
            run.timings[number] = timing
            stem = f"fig{number:02d}"
            tmp = out / f"{_TMP_PREFIX}{number:02d}"
            if error is None:
                with signals_held():
                    files = {}
                    for suffix in FIGURE_SUFFIXES:
                        target = out / f"{stem}.{suffix}"
                        (tmp / target.name).replace(target)
                        files[suffix] = _file_record(target)
                    (out / f"{stem}.error.txt").unlink(missing_ok=True)
                    manifest[str(number)] = {"key": keys[number], "files": files,
                                             "elapsed_s": result.elapsed_s}
                    _write_json_atomic(out / MANIFEST_NAME, {"figures": manifest})
                    # the record says what the directory holds, even if a signal held
                    # back during the renames is acted on the moment this block ends
                    run.results.append(result)
                    run.written.append(number)
                    shutil.rmtree(tmp, ignore_errors=True)
                emit(FigureEvent("done", number, len(run.results) + len(run.failures), total,
                                 elapsed_s=timing.get("compute_s", math.nan), result=result))
            else:
                shutil.rmtree(tmp, ignore_errors=True)
                last = error.strip().splitlines()[-1] if error.strip() else "failed"
                run.failures[number] = last
                (out / f"{stem}.error.txt").write_text(error)
                manifest.pop(str(number), None)
                _write_json_atomic(out / MANIFEST_NAME, {"figures": manifest})
                emit(FigureEvent("failed", number, len(run.results) + len(run.failures),
                                 total, error=last))

        try:
            if order and warm_up:
                run.compile_s = _warm_up_phase(order, jobs, emit)
            if jobs == 1:
                for n in order:
                    settle(*_compute_figure(n, str(out / f"{_TMP_PREFIX}{n:02d}")))
            else:
                _run_parallel(order, out, jobs, settle)
        except KeyboardInterrupt:
            _remove_temporaries(out)
            run.interrupted = True
            run.elapsed_s = time.perf_counter() - start
            run.results.sort(key=lambda r: r.number)
            raise Interrupted(run, "reproduce") from None
        run.results.sort(key=lambda r: r.number)
        run.elapsed_s = time.perf_counter() - start
        if report:
            _write_report(run, command)
            run.elapsed_s = time.perf_counter() - start
    return run


def _warm_up_phase(order, jobs, emit) -> float:
    """Compile what the figures need before they start (so no ETA includes it)."""
    from .. import warmup

    parts = ("statics",) if all(n <= 5 for n in order) else ("statics", "dynamics")
    t0 = time.perf_counter()
    state = warmup.compiled_state(parts)
    if not state.ready:
        emit(FigureEvent("compiling", estimate_s=state.estimate_s))
        if jobs > 1:
            # the parent must not run a numba parallel region before forking: compile
            # everything in a separate process (the disk cache keeps it)
            warmup.warm_up_in_subprocess(parts)
        else:
            warmup.warm_up(parts)
    if jobs > 1:
        _compile_before_fork(order)  # from the disk cache now: seconds
    elapsed = time.perf_counter() - t0
    if not state.ready:
        emit(FigureEvent("compiled", elapsed_s=elapsed))
    return elapsed


def _run_parallel(order, out_dir: Path, jobs: int, settle):
    from .figures import _hb

    # the workers share the HB branches of equal cases through this directory (removed
    # with the other temporaries)
    shared = out_dir / f"{_TMP_PREFIX}-hb-shared"
    shared.mkdir(exist_ok=True)
    previous, _hb.SHARED_DIR = _hb.SHARED_DIR, str(shared)
    try:
        _run_pool(order, out_dir, jobs, settle)
    finally:
        _hb.SHARED_DIR = previous
        shutil.rmtree(shared, ignore_errors=True)


def _run_pool(order, out_dir: Path, jobs: int, settle):
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    # fork: workers inherit the parent's imported modules and compiled code (fast start);
    # the parent itself never runs a numba parallel region, so forking it is safe
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    threads = max(1, available_cores() // jobs)
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context(method),
                               initializer=_worker_init, initargs=(threads, os.getpid()))
    try:
        pending = {pool.submit(_compute_figure, n, str(out_dir / f"{_TMP_PREFIX}{n:02d}")): n
                   for n in order}
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                n = pending.pop(fut)
                try:
                    outcome = fut.result()
                except Exception:  # noqa: BLE001 - e.g. a worker killed by the OS
                    outcome = (n, None, {}, traceback.format_exc())
                settle(*outcome)
    except BaseException:
        # the executor forgets its processes on shutdown: take the list first; SIGKILL,
        # so that no worker prints a traceback of its interrupted pipe on the way out
        procs = list((pool._processes or {}).values())
        for proc in procs:
            proc.kill()
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            proc.join(timeout=10)
        raise
    pool.shutdown(wait=True)


def _write_report(run: FigureRun, command: str):
    from ..report import build_report, run_metadata, verdict_counts

    meta = run_metadata(command=command, jobs=run.jobs, figures_requested=run.requested,
                        timings=run.timings, failures=run.failures, total_s=run.elapsed_s,
                        compile_s=round(run.compile_s, 1),
                        reused=", ".join(f"fig{n:02d}" for n in sorted(run.reused)) or "none")
    run.report = build_report(run.out_dir, run.results, meta)
    counts = verdict_counts(run.results)
    _write_json_atomic(run.out_dir / "run.json", {
        **{k: v for k, v in meta.items() if k not in ("timings", "failures")},
        "timings": {str(k): v for k, v in sorted(run.timings.items())},
        "failures": {str(k): v for k, v in sorted(run.failures.items())},
        "reused": sorted(run.reused),
        "verdicts": dict(counts),
        "claims": [{"figure": r.number, **dataclasses.asdict(c)} for r in run.results
                   for c in r.claims],
    })
