"""Benchmark: one restoring-force evaluation of the 8-isolator raft, compiled vs NumPy.

Run with ``.venv/bin/python benchmarks/run.py model``. Prints, side by side, the time per
evaluation of ``System.restoring_force(q, qdot)`` for one 12-state ``(q, qdot)`` on the
paper's nonlinear raft (8 isolators, HSLDS cubic z, linear x/y, damping):

- NumPy reference path (``method="reference"``),
- compiled path through the Python wrapper (``method="compiled"``, the default),
- the raw njit kernel ``kernels.generalized_force`` called from Python (dispatch only),
- the same kernel called inside a compiled loop (what a compiled solver pays),

and the ratios to the reference path. Times are minima over repeats; on a shared
machine they are noisy, the ratios less so.
"""

from __future__ import annotations

import timeit

import numba
import numpy as np

from hslds.model import kernels
from hslds.paper import standard_system


@numba.njit(cache=True)
def _kernel_loop(n, q, qd, B, kind, params, damp, out):
    # n evaluations inside compiled code; the state is nudged so nothing is hoisted
    acc = 0.0
    for _k in range(n):
        q[0] += 1e-12
        kernels.generalized_force(q, qd, B, kind, params, damp, out)
        acc += out[2]
    return acc


def _per_call(fn, repeat=5, min_time=0.2):
    t = timeit.Timer(fn)
    number, _ = t.autorange()
    number = max(number, int(number * min_time / 0.2))
    return min(t.repeat(repeat=repeat, number=number)) / number


def main():
    system = standard_system(l_hat=2 / 3, H_z=1.0, D_r=0.5, xi=0.06)
    rng = np.random.default_rng(0)
    q = rng.normal(scale=0.1, size=6)
    qd = rng.normal(scale=0.1, size=6)
    B, _, kind, params, damp = system.arrays
    out = np.empty(6)

    # warm up (numba compilation / cache load) and check the paths agree
    r_c = system.restoring_force(q, qd)
    r_r = system.restoring_force(q, qd, method="reference")
    kernels.generalized_force(q, qd, B, kind, params, damp, out)
    qq = q.copy()
    _kernel_loop(10, qq, qd, B, kind, params, damp, out)
    err = np.max(np.abs(r_c - r_r)) / np.max(np.abs(r_r))

    t_ref = _per_call(lambda: system.restoring_force(q, qd, method="reference"))
    t_cmp = _per_call(lambda: system.restoring_force(q, qd))
    t_raw = _per_call(lambda: kernels.generalized_force(q, qd, B, kind, params, damp, out))
    n_loop = 200_000
    qq = q.copy()
    t_loop = _per_call(lambda: _kernel_loop(n_loop, qq, qd, B, kind, params, damp, out),
                       repeat=3) / n_loop

    print(f"System.restoring_force, paper raft (8 isolators, HSLDS l_hat = 2/3), one "
          f"12-state (q, qdot); compiled vs reference max rel. difference {err:.1e}")
    print(f"{'path':<46} {'per evaluation':>16} {'speed-up vs NumPy':>18}")
    rows = [
        ("NumPy reference (method='reference')", t_ref),
        ("compiled, through the Python wrapper", t_cmp),
        ("raw njit kernel generalized_force from Python", t_raw),
        ("njit kernel inside a compiled loop", t_loop),
    ]
    for name, t in rows:
        print(f"{name:<46} {t * 1e6:>13.3f} us {t_ref / t:>17.1f}x")
    print("(timings on a shared 2-core machine are noisy; compare ratios within one run)")


if __name__ == "__main__":
    main()
