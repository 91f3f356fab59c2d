"""Parameter-study benchmark (issue 13): the study machinery against the raw engine, Dask
against local, and 10^5 points of the eccentric paper raft with their peak memory.

(1) Throughput, the same 10^4 points (400 designs of the paper raft x 25 Omega, eccentric
    excitation, Eq. 15, every point from rest, no multistability check), measured
    interleaved and repeated in this run:
    raw     the batched engine as a user calls it: the 400 Systems built, then one
            ``transmissibility_many`` call (no study machinery);
    loop    a loop of ``hslds.transmissibility`` calls, one per design (for scale: what
            the study ran before the batched engine);
    study   ``hslds.parameter_study`` in this process (results in memory);
    store   the same into a Zarr store (block writes and markers included);
    dask    the same on a Dask LocalCluster of 2 single-threaded worker processes
            (started and warmed once, outside the timing).
    The study's cache of equal Systems is emptied before every study run (here and on
    the workers), so that no run reuses the set-up of an earlier one. Ratios: study / raw
    time (goal <= 1.25), dask throughput / local study throughput (goal >= 0.8), each
    taken within one repeat, reported as min and median over the repeats. Every
    variant's T is checked equal, bit for bit, to the raw call's.
(2) Scale: 1000 designs x 100 Omega and 10^4 designs x 10 Omega (10^5 points each), each
    run in a fresh process (numba cache warm): the study into a Zarr store, and the raw
    batched engine on the same points in calls of the study's block size (T kept, the
    rest dropped), alternating; wall time and peak resident memory (``ru_maxrss``) next
    to the same process's memory before the run. For scale: a single
    ``transmissibility_many`` call's memory per point, measured on 2000 points (peak of
    the memory traced by ``tracemalloc`` during the call).

Times are wall-clock on a shared 2-core machine; read the ratios of one run.
``HSLDS_BENCH_STUDY_REPEATS`` (default 5) and ``HSLDS_BENCH_STUDY_SCALE_REPEATS`` (default
1) set the repeats.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

REPEATS = int(os.environ.get("HSLDS_BENCH_STUDY_REPEATS", 5))
SCALE_REPEATS = int(os.environ.get("HSLDS_BENCH_STUDY_SCALE_REPEATS", 1))
# 10^4 points, about 5 s per run: with the 1000 points (0.5 s) of an earlier version the
# fixed cost of a study (Dask's task round trips, the store's metadata) was a third of a
# run, which says nothing about a study worth distributing
L_HATS = np.linspace(0.667, 1.0, 40)
H_ZS = np.linspace(0.5, 2.0, 10)
OMEGA = np.linspace(0.05, 3.0, 25)


def _make(l_hat, H_z):
    from hslds.paper import standard_system

    return standard_system(l_hat, H_z)


def _raw(exc):
    from hslds.analysis.forced_response import transmissibility_many

    systems = [_make(lh, hz) for lh in L_HATS for hz in H_ZS]
    res = transmissibility_many(systems, exc, OMEGA, multistability="off")
    return np.stack([r.db for r in res]).reshape(L_HATS.size, H_ZS.size, OMEGA.size, 3)


def _loop(exc):
    import hslds

    out = np.empty((L_HATS.size, H_ZS.size, OMEGA.size, 3))
    for i, lh in enumerate(L_HATS):
        for j, hz in enumerate(H_ZS):
            out[i, j] = hslds.transmissibility(_make(lh, hz), exc, OMEGA,
                                               multistability="off").db
    return out


def _forget_systems():
    from hslds.study import evaluators

    evaluators._SYSTEMS.clear()


def _study(exc, **kw):
    from hslds.study import parameter_study

    _forget_systems()
    res = parameter_study(_make, {"l_hat": L_HATS, "H_z": H_ZS}, exc, OMEGA, progress=False,
                          **kw)
    _ENGINE.setdefault("dask" if "scheduler" in kw else "local", []).append(
        res.stats["engine_s"] / res.stats["elapsed_s"])
    return res["T_db"].values


#: per study run, the engine time (summed over the tasks) over the study's wall time
_ENGINE: dict = {}


def throughput():
    from dask.distributed import Client, LocalCluster

    from hslds.paper import eccentric_excitation

    exc = eccentric_excitation()
    n_points = L_HATS.size * H_ZS.size * OMEGA.size
    tmp = Path(tempfile.mkdtemp(prefix="bench_study_"))
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    client = Client(cluster)
    blocks = {}
    try:
        ref = _raw(exc)  # warm: compiled code loaded in this process
        _study(exc, scheduler=client)  # warm: each worker loads the compiled engine once
        _ENGINE.clear()

        def dask(k):
            client.run(_forget_systems)
            return _study(exc, scheduler=client)

        variants = {
            "raw": lambda k: _raw(exc),
            "loop": lambda k: _loop(exc),
            "study": lambda k: _study(exc),
            "store": lambda k: _study(exc, store=tmp / f"s{k}.zarr"),
            "dask": dask,
        }
        times = {k: [] for k in variants}
        names = list(variants)
        for rep in range(REPEATS):
            # interleaved, the order rotated each repeat (no variant always runs first)
            for name in names[rep % len(names):] + names[:rep % len(names)]:
                fn = variants[name]
                t0 = time.perf_counter()
                T = fn(rep)
                times[name].append(time.perf_counter() - t0)
                assert np.array_equal(T, ref, equal_nan=True), f"{name} changed T"
        from hslds.study import FrequencyResponse, Grid, TimeIntegration
        from hslds.study.run import _block_shape

        ev = FrequencyResponse(_make, exc, OMEGA, TimeIntegration())
        grid = Grid({"l_hat": L_HATS, "H_z": H_ZS})
        for label, workers in (("study", 0), ("dask", 2)):
            shape = _block_shape(grid, ev, None, workers)[0]
            blocks[label] = len(grid.blocks(shape))
    finally:
        client.close()
        cluster.close()
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"(1) throughput on the same {n_points} points ({L_HATS.size * H_ZS.size} designs x "
          f"{OMEGA.size} Omega), {REPEATS} interleaved repeats; T equal bit for bit in all; "
          f"the study in {blocks['study']} block(s) locally, {blocks['dask']} on Dask")
    print(f"    {'variant':8s} {'min [s]':>8s} {'median [s]':>11s} {'points/s (min)':>15s}")
    for k, v in times.items():
        print(f"    {k:8s} {min(v):8.3f} {np.median(v):11.3f} {n_points / min(v):15.0f}")
    # the ratios of each repeat (the variants of one repeat ran back to back), then their
    # min and median over the repeats
    def ratios(num, den, invert=False):
        r = np.array(times[num]) / np.array(times[den])
        return 1 / r if invert else r

    for what, r, goal in (
            ("study / raw time", ratios("study", "raw"), "(goal <= 1.25)"),
            ("store / raw time", ratios("store", "raw"), "(goal <= 1.25)"),
            ("loop / raw time", ratios("loop", "raw"), "(the loop it replaced)"),
            ("dask / local throughput", ratios("dask", "study", invert=True),
             "(goal >= 0.80; local = the study in this process)")):
        print(f"    {what:24s} min {r.min():.3f}, median {np.median(r):.3f}   {goal}")
    # where the Dask run's time goes, whatever the machine's load: the engine's share of
    # its wall time (tasks summed over the 2 workers: 2.0 would be no overhead at all)
    e = {k: np.array(v) for k, v in _ENGINE.items()}
    print(f"    engine time / wall time: local study min {e['local'].min():.3f}, median "
          f"{np.median(e['local']):.3f} (1.0: no machinery overhead); dask, the tasks "
          f"summed, min {e['dask'].min():.3f}, median {np.median(e['dask']):.3f} (2.0 with "
          "2 workers always busy)")


_SCALE_SCRIPT = """
import json, resource, sys, time
import numpy as np
from hslds.analysis.forced_response import transmissibility_many
from hslds.paper import eccentric_excitation, standard_system
from hslds.study import FrequencyResponse, Grid, TimeIntegration, parameter_study
from hslds.study.run import _block_shape

def make(l_hat, H_z):
    return standard_system(l_hat, H_z)

what, n_l, n_h, n_w, store = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), \\
    int(sys.argv[4]), sys.argv[5]
exc = eccentric_excitation()
params = {"l_hat": np.linspace(0.667, 1.0, n_l), "H_z": np.linspace(0.5, 2.0, n_h)}
omega = np.linspace(0.05, 3.0, n_w)
# warm: the compiled engine loaded from numba's cache (not part of the time)
parameter_study(make, {"l_hat": [0.8], "H_z": [1.0]}, exc, omega[:2], progress=False)
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
out = {}
r0 = resource.getrusage(resource.RUSAGE_SELF)
t0 = time.perf_counter()
if what == "study":
    res = parameter_study(make, params, exc, omega, store=store, progress=False)
    out = {"points": int(res["status"].size), "counts": res.status_counts,
           "blocks": res.stats["blocks"], "engine_s": res.stats["engine_s"]}
else:  # the raw batched engine on the same points, in calls of the study's block size
    grid = Grid(params)
    shape = _block_shape(grid, FrequencyResponse(make, exc, omega, TimeIntegration()),
                         None)[0]
    T = np.full(grid.shape + (n_w, 3), np.nan)
    blocks = grid.blocks(shape)
    for _, sl in blocks:
        designs = grid.designs(sl)
        rs = transmissibility_many([make(**d) for d in designs], exc, omega,
                                   multistability="off")
        T[sl] = np.stack([r.db for r in rs]).reshape(T[sl].shape)
    out = {"points": int(T[..., 0].size), "blocks": len(blocks)}
wall = time.perf_counter() - t0
r1 = resource.getrusage(resource.RUSAGE_SELF)
cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
peak = r1.ru_maxrss
print(json.dumps({"wall_s": wall, "cpu_s": cpu, "base_kb": base, "peak_kb": peak, **out}))
"""

_CALL_MEMORY = """
import json, tracemalloc
import numpy as np
from hslds.analysis.forced_response import transmissibility_many
from hslds.paper import eccentric_excitation, standard_system
s = [standard_system(0.8, h) for h in np.linspace(0.5, 2.0, 20)]
transmissibility_many(s[:1], eccentric_excitation(), [1.0, 2.0], multistability="off")
tracemalloc.start()  # numpy's arrays are traced: the call's own working memory
transmissibility_many(s, eccentric_excitation(), np.linspace(0.05, 3.0, 100),
                      multistability="off")
peak = tracemalloc.get_traced_memory()[1]
print(json.dumps({"base_kb": 0, "peak_kb": peak / 1024}))
"""


def _child(code, *args):
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(code), *map(str, args)],
                         capture_output=True, text=True, check=False)
    if out.returncode:
        raise RuntimeError(out.stderr[-3000:])
    return json.loads(out.stdout.strip().splitlines()[-1])


def scale():
    print("(2) 10^5 points of the eccentric paper raft, 2 cores, each run in a fresh process: "
          "the study into a Zarr store, and the raw batched engine in calls of the study's "
          f"block size; {SCALE_REPEATS} alternating repeat(s)")
    m = _child(_CALL_MEMORY)
    per_point = (m["peak_kb"] - m["base_kb"]) / 2000
    print(f"    for scale: one transmissibility_many call holds {per_point:.1f} KB per point "
          f"(2000 points: +{(m['peak_kb'] - m['base_kb']) / 1024:.0f} MB), i.e. "
          f"{per_point * 1e5 / 1024**2:.1f} GB for 10^5 points in one call")
    tmp = Path(tempfile.mkdtemp(prefix="bench_study_scale_"))
    try:
        for n_l, n_h, n_w in ((40, 25, 100), (100, 100, 10)):
            runs = {"study": [], "raw": []}
            for rep in range(SCALE_REPEATS):
                for what in runs:
                    store = tmp / f"{what}{rep}_{n_l}x{n_h}x{n_w}.zarr"
                    load = os.getloadavg()[0]
                    runs[what].append({**_child(_SCALE_SCRIPT, what, n_l, n_h, n_w, store),
                                       "load": (load + os.getloadavg()[0]) / 2})
                    shutil.rmtree(store, ignore_errors=True)
            walls = {k: [r["wall_s"] for r in v] for k, v in runs.items()}
            r = runs["study"][-1]
            peak = max(x["peak_kb"] for x in runs["study"]) / 1024
            base = min(x["base_kb"] for x in runs["study"]) / 1024
            raw_peak = max(x["peak_kb"] for x in runs["raw"]) / 1024
            print(f"    {n_l * n_h:6d} designs x {n_w:3d} Omega = {r['points']} points in "
                  f"{r['blocks']} blocks: study wall min {min(walls['study']):6.1f} s, median "
                  f"{np.median(walls['study']):6.1f} s ({r['points'] / min(walls['study']):.0f}"
                  f" points/s); raw engine min {min(walls['raw']):6.1f} s, median "
                  f"{np.median(walls['raw']):6.1f} s; study / raw (min) "
                  f"{min(walls['study']) / min(walls['raw']):.3f}   (goal: wall < 120 s)")
            cpu = [x["cpu_s"] for x in runs["study"]]
            load = [x["load"] for x in runs["study"]]
            print(f"           study CPU time min {min(cpu):6.1f} s (/ 2 cores: "
                  f"{min(cpu) / 2:.1f} s, the wall time on an idle machine at full "
                  f"parallel use); machine load average during the study "
                  f"{min(load):.1f}-{max(load):.1f}")
            print(f"           peak RSS of the study {peak:.0f} MB (before it {base:.0f} MB, "
                  f"+{peak - base:.0f} MB; raw engine {raw_peak:.0f} MB); statuses "
                  f"{r['counts']}")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main():
    os.environ.setdefault("PYTHONWARNINGS", "ignore")
    throughput()
    scale()


if __name__ == "__main__":
    main()
