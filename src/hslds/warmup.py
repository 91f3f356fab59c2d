"""Compile the solvers once: what ``hslds warmup`` (and ``make venv``) run.

The solvers are numba functions compiled on their first call and cached on disk; the
first dynamic call of a fresh installation therefore spends tens of seconds compiling.
:func:`warm_up` makes those first calls on a tiny problem, so that later runs start at
once; :func:`compiled_state` says whether that is still to do and how long it took last
time (``hslds transmissibility`` and ``hslds reproduce`` announce the compilation as a
phase of its own, so that no ETA includes it).

The record (``hslds-warmup.json`` in numba's cache directory of the time integrator) holds a key over
the modification times and sizes of hslds's numba source files, the numba and Python
versions: numba invalidates its cache on the same stamps, so an edited kernel file makes
the record stale too. The compiled code must also still be there (``make clean-cache``
removes it).
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

__all__ = ["PARTS", "CompiledState", "compiled_state", "warm_up", "warm_up_in_subprocess"]

#: what can be compiled ahead: the static solvers, the steady-state time integration
PARTS = ("statics", "dynamics")
_PACKAGE = Path(__file__).resolve().parent
_RECORD = "hslds-warmup.json"
#: the compiled functions whose cache files must exist for a part to count as compiled
_MARKERS = {
    "statics": (("hslds.solvers.statics", "trust_region_minimise"),),
    "dynamics": (("hslds.solvers.timeint._core", "integrate_point"),
                 ("hslds.solvers.timeint._core", "run_sequences")),
}
#: guess for a first compilation when none was measured on this machine [s]
DEFAULT_ESTIMATE_S = {"statics": 10.0, "dynamics": 40.0}
#: longest a warm-up that only loads numba's cache is expected to take [s]
_LOAD_S = 3.0


@dataclass(frozen=True)
class CompiledState:
    """Whether the solvers of ``parts`` are compiled, and the expected compile time.

    ``estimate_s`` is the last measured time of a compilation on this machine (or a
    default guess, ``measured=False``).
    """

    parts: tuple
    ready: bool
    estimate_s: float
    measured: bool


def _cache_path(module: str, function: str) -> Path:
    """numba's cache directory of one compiled function (wherever numba put it:
    ``__pycache__`` beside the source, NUMBA_CACHE_DIR, or the user-wide cache)."""
    import importlib

    dispatcher = getattr(importlib.import_module(module), function)
    return Path(dispatcher._cache._cache_path)


def _record_path() -> Path:
    return _cache_path(*_MARKERS["dynamics"][0]) / _RECORD


def _key() -> str:
    import numba

    h = hashlib.sha256(f"{numba.__version__} {sys.version}".encode())
    for path in sorted(_PACKAGE.rglob("*.py")):
        text = path.read_bytes()
        if b"numba" in text:
            st = path.stat()
            h.update(f"{path.relative_to(_PACKAGE)} {st.st_mtime_ns} {st.st_size}".encode())
    return h.hexdigest()


def _read_record() -> dict:
    try:
        doc = json.loads(_record_path().read_text())
        return doc if isinstance(doc, dict) else {}
    except (OSError, ValueError):
        return {}


def _markers_present(part: str) -> bool:
    for module, function in _MARKERS[part]:
        stem = f"{module.rsplit('.', 1)[-1]}.{function}-"
        if not any(_cache_path(module, function).glob(stem + "*.nbi")):
            return False
    return True


def _check_parts(parts) -> tuple:
    parts = tuple(parts)
    for p in parts:
        if p not in PARTS:
            raise ValueError(f"parameter 'parts' contains {p!r}: must be among {PARTS}")
    return parts


def compiled_state(parts=PARTS) -> CompiledState:
    """Are the solvers of ``parts`` compiled for this installation? (cheap: no compiling)"""
    parts = _check_parts(parts)
    record = _read_record()
    key = _key()
    ready = True
    estimate = 0.0
    measured = True
    for p in parts:
        entry = record.get(p, {}) if isinstance(record.get(p), dict) else {}
        if entry.get("key") != key or not _markers_present(p):
            ready = False
        seconds = entry.get("compile_s")
        if isinstance(seconds, (int, float)) and seconds > 0:
            estimate += float(seconds)
        else:
            estimate += DEFAULT_ESTIMATE_S[p]
            measured = False
    return CompiledState(parts, ready, estimate if not ready else 0.0, measured)


def _write_record(times: dict, compiled: dict):
    """Record the key and, for parts that were compiled now, the time it took.

    A part counts as compiled now when it was not ready before and took more than
    ``_LOAD_S`` (loading numba's cache takes about a second; compiling, tens): a warm-up
    that only loaded the cache keeps the earlier compile time.
    """
    record = _read_record()
    key = _key()
    for part, seconds in times.items():
        old = record.get(part) if isinstance(record.get(part), dict) else {}
        entry = {"key": key}
        if compiled[part] and seconds > _LOAD_S:
            entry["compile_s"] = round(float(seconds), 1)
        elif "compile_s" in old:
            entry["compile_s"] = old["compile_s"]
        record[part] = entry
    path = _record_path()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.part")
        tmp.write_text(json.dumps(record, indent=2))
        tmp.replace(path)
    except OSError:  # a read-only installation: nothing recorded, nothing wrong
        pass


def warm_up(parts=PARTS, *, progress=None) -> dict:
    """Compile the solvers of ``parts`` by running each once on the paper's raft.

    Parameters
    ----------
    parts : sequence of {"statics", "dynamics"}
    progress : callable, optional
        ``progress(part, elapsed_s)`` after each part.

    Returns
    -------
    dict
        part -> wall time [s] (tens of seconds on a fresh installation, about a second
        once compiled).

    Notes
    -----
    Runs in this process, parallel regions included: a process that forks workers
    afterwards should call :func:`warm_up_in_subprocess` instead.
    """
    import numpy as np

    parts = _check_parts(parts)
    times = {}
    compiled = {}
    for part in parts:
        compiled[part] = not compiled_state((part,)).ready
        t0 = time.perf_counter()
        if part == "statics":
            from .analysis.swing import swing_equilibria
            from .paper.raft import standard_system
            from .solvers.statics import static_equilibrium

            static_equilibrium(standard_system(2 / 3), np.array([0.01, 0.0, 0.02, 0, 0, 0]))
            static_equilibrium(standard_system(0.9), np.array([0.01, 0.0, 0.02, 0, 0, 0]))
            swing_equilibria(standard_system(0.9), 1.0, [1.0, 2.0], with_modes=False)
        else:
            from .analysis.forced_response import transmissibility
            from .paper.raft import eccentric_excitation, standard_system

            raft = standard_system(0.9)
            transmissibility(raft, eccentric_excitation(), [1.0], protocol="sweep-up")
            transmissibility(raft, eccentric_excitation(), [1.0, 1.1], protocol="rest")
        times[part] = time.perf_counter() - t0
        if progress is not None:
            progress(part, times[part])
    _write_record(times, compiled)
    return times


def warm_up_in_subprocess(parts=PARTS, *, timeout: float = 1800.0) -> dict:
    """:func:`warm_up` in a fresh Python process (so this one never runs a parallel region).

    The child dies with this process and ignores Ctrl-C (this process kills it); its
    output is kept unless it fails. Returns the child's per-part times.

    Raises
    ------
    RuntimeError
        The warm-up failed (its last lines of stderr in the message).
    """
    parts = _check_parts(parts)
    code = ("import json, signal, sys\n"
            "from hslds._process import die_with_parent\n"
            f"die_with_parent({os.getpid()})\n"
            "signal.signal(signal.SIGINT, signal.SIG_IGN)\n"
            "from hslds.warmup import warm_up\n"
            f"print(json.dumps(warm_up({parts!r})))\n")
    with subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True) as proc:
        try:
            out, err = proc.communicate(timeout=timeout)
        except BaseException:
            proc.kill()
            proc.wait()
            raise
    if proc.returncode != 0:
        tail = " | ".join(err.strip().splitlines()[-3:])
        raise RuntimeError(f"compiling the solvers failed (exit status {proc.returncode}): "
                           f"{tail}")
    try:
        return json.loads(out.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return {}
