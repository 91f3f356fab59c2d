"""Statics benchmark: a 200-angle swing curve of the full 8-isolator raft.

Prints wall times measured in this run (best of 5, after a warm-up call that includes any
numba compilation) and ratios between variants, never pass/fail.
"""

from __future__ import annotations

import time

import numpy as np


def _best(fn, repeat=5):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main():
    from hslds.analysis.swing import gravity_load, swing_equilibria
    from hslds.paper import standard_system
    from hslds.solvers.statics import static_equilibrium

    angles = np.linspace(0.0, 89.0, 200)
    system = standard_system(l_hat=0.667)  # the paper's QZS raft
    G = 10.0

    t0 = time.perf_counter()
    swing_equilibria(system, G, roll=angles[:3])
    print(f"first call (numba cache load or compile): {time.perf_counter() - t0:.2f} s")

    t_curve, curve = _best(lambda: swing_equilibria(system, G, roll=angles, with_modes=False))
    t_modes, _ = _best(lambda: swing_equilibria(system, G, roll=angles, with_modes=True))
    loads = gravity_load(G, roll=angles)
    t_each, _ = _best(lambda: [static_equilibrium(system, F) for F in loads], repeat=2)
    pitch = swing_equilibria(system, G, pitch=angles, with_modes=False)
    print(f"200-angle full-model roll curve (QZS l=0.667, G={G:g}, 0-89 deg): "
          f"{1e3 * t_curve:.1f} ms  ({curve.n_iterations} trust-region iterations, "
          f"{curve.n_force_evaluations} force evaluations, all converged: "
          f"{curve.all_converged and pitch.all_converged})")
    print(f"  with the natural frequencies at every angle (hslds.modes): {1e3 * t_modes:.1f} ms "
          f"({t_modes / t_curve:.1f}x)")
    print(f"  200 independent static_equilibrium calls from rest: {1e3 * t_each:.1f} ms "
          f"({t_each / t_curve:.1f}x the curve)")
    print(f"  max residual {np.max(curve.residual_norm):.1e}")


if __name__ == "__main__":
    main()
