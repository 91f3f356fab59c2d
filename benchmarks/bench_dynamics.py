"""Dynamics benchmark: the paper's 100-point eccentric sweep, hslds against hand-written SciPy.

One run measures, side by side (issue 4):

(a) a hand-written ``scipy.integrate.solve_ivp`` RK45 loop with ode45's tolerances
    (rtol 1e-3, atol 1e-6) and a plain-Python right-hand side written from paper Eq. (11)
    and Eq. (13) directly, as a user would write it. It integrates from rest over the same
    time span as hslds (hslds's transient plus its RMS windows at that frequency) and takes
    the RMS over the same final window, sampled at the same phases (hslds's samples per
    period at that frequency), so both solve exactly the same problem and only the
    integrator differs;
(b) ``hslds.transmissibility`` (default: compiled Dormand-Prince 5(4), parallel over points);

for Omega in [0.05, 3] (100 points), eccentric excitation (Eq. 15), H_z = 1, l_hat = 0.667
and 0.9. Errors are against a DOP853 rtol 1e-10 reference on the same protocol computed by
hslds's scipy path with tol_db = 1e-3 and twice the sampling (cached in bench_out/,
computed once), at the points
that are periodic in both; non-periodic points are reported separately (T is only defined
to its spread there, PHYSICS.md §3). Then the time to regenerate Figs. 6-13, in this
process and in a fresh one whose numba cache starts empty (compilation included).

Times are wall-clock seconds on this machine now; other processes share the cores, so the
ratio of (a) to (b) measured in the same run is the figure to read.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from pathlib import Path

import numpy as np

L_HATS = (0.667, 0.9)
OMEGA = np.linspace(0.05, 3.0, 100)
OUT = Path(__file__).resolve().parent.parent / "bench_out"
#: the reference: a 10x tighter steady state and twice the sampling of hslds's defaults
REFERENCE_SETTINGS = {"tol_db": 1e-3, "samples_per_period": 64, "band_factor": 8.0}
#: bump when the steady-state rules change, so that the cached reference is recomputed
REFERENCE_RULES = "settle before the earliest reportable window; windows 1/(2 rate)"


# ----------------------------------------------------------------- (a) the user's loop
def user_scipy_sweep(l_hat, omega, t_end, t_window, samples_per_period):
    """What a user writes: Eq. (11) as a Python function, solve_ivp RK45, RMS of Eq. (13)."""
    from scipy.integrate import solve_ivp

    # paper's parameters (Table 1, Eq. 15), dimensionless
    klz = 1 - 2 * (1 - l_hat) / l_hat
    knz = (1 - l_hat**2) / l_hat**3
    xi, ax, ay1, ay2, az, klx, kly = 0.06, 1.0, 2.4, 1.2, 0.07, 1.0, 1.0
    sx, sy, sz = 0.8, 1.92, -0.07
    fx, fy, fz = 0.005, 0.005, 0.01
    Mx, My, Mz = sy * fz - sz * fy, sz * fx - sx * fz, sx * fy - sy * fx

    def rhs(t, s, W):
        x, y, z, a, b, g, xd, yd, zd, ad, bd, gd = s
        c = np.cos(W * t)
        xdd = fx * c - (xi * xd - xi * az * bd + klx * x - klx * az * b)
        ydd = fy * c - (xi * yd + xi * az * ad + kly * y + kly * az * a)
        zdd = fz * c - (xi * zd + klz * z + knz * z**3 + 1.5 * knz * ay1**2 * z * a**2
                        + 1.5 * knz * ay2**2 * z * a**2 + 3 * knz * ax**2 * z * b**2)
        add = Mx * c - (az * kly * y + az * xi * yd + az**2 * kly * a + 0.5 * ay1**2 * klz * a
                        + 0.5 * ay2**2 * klz * a + 1.5 * ay1**2 * knz * z**2 * a
                        + 1.5 * ay2**2 * knz * z**2 * a + 0.5 * ay1**4 * knz * a**3
                        + 0.5 * ay2**4 * knz * a**3 + 0.5 * xi * ay1**2 * ad
                        + 0.5 * xi * ay2**2 * ad + xi * az**2 * ad
                        + 1.5 * ax**2 * ay1**2 * knz * a * b**2
                        + 1.5 * ax**2 * ay2**2 * knz * a * b**2)
        bdd = My * c - (-az * klx * x - xi * az * xd + az**2 * klx * b + ax**2 * klz * b
                        + 3 * ax**2 * knz * z**2 * b + 1.5 * ax**2 * ay1**2 * knz * a**2 * b
                        + 1.5 * ax**2 * ay2**2 * knz * a**2 * b + ax**4 * knz * b**3
                        + xi * ax**2 * bd + xi * az**2 * bd)
        gdd = Mz * c - (0.5 * ay1**2 * klx * g + 0.5 * ay2**2 * klx * g + ax**2 * kly * g
                        + xi * ax**2 * gd + 0.5 * xi * ay1**2 * gd + 0.5 * xi * ay2**2 * gd)
        return [xd, yd, zd, ad, bd, gd, xdd, ydd, zdd, add, bdd, gdd]

    T = np.empty((omega.size, 3))
    for n, W in enumerate(omega):
        period = 2 * np.pi / W
        m = int(round(t_window[n] / period)) * int(samples_per_period[n])
        t_eval = t_end[n] - t_window[n] + np.arange(m) * period / samples_per_period[n]
        sol = solve_ivp(rhs, (0.0, t_end[n]), np.zeros(12), args=(W,), rtol=1e-3, atol=1e-6,
                        t_eval=t_eval)
        x, y, z, a, b, g, xd, yd, zd, ad, bd, gd = sol.y
        Ftx = xi * xd - xi * az * bd + klx * x - klx * az * b
        Fty = xi * yd + xi * az * ad + kly * y + kly * az * a
        Ftz = (xi * zd + klz * z + knz * z**3 + 1.5 * knz * ay1**2 * z * a**2
               + 1.5 * knz * ay2**2 * z * a**2 + 3 * knz * ax**2 * z * b**2)
        rms = np.sqrt([np.mean(Ftx**2), np.mean(Fty**2), np.mean(Ftz**2)])
        T[n] = 20 * np.log10(rms / (np.array([fx, fy, fz]) / math.sqrt(2)))
    return T


# ----------------------------------------------------------------- reference (cached)
def reference(l_hat):
    """DOP853 rtol 1e-10 on hslds's protocol, REFERENCE_SETTINGS, cached in bench_out/."""
    import hslds
    from hslds.paper import eccentric_excitation, standard_system
    from hslds.solvers.timeint import ScipyReference

    solver = ScipyReference("DOP853", rtol=1e-10, atol=1e-12)
    key = json.dumps({"l_hat": l_hat, "omega": OMEGA.tolist(), "solver": str(solver),
                      "protocol": "rest", "version": hslds.__version__,
                      "excitation": "eccentric Eq. 15", "H_z": 1.0, "rules": REFERENCE_RULES,
                      **REFERENCE_SETTINGS})
    path = OUT / f"dynamics_reference_{hashlib.sha1(key.encode()).hexdigest()[:12]}.npz"
    if path.exists():
        d = np.load(path)
        return d["db"], d["periodic"].astype(bool), float(d["elapsed"]), True
    t0 = time.perf_counter()
    res = hslds.transmissibility(standard_system(l_hat=l_hat, H_z=1.0), eccentric_excitation(),
                                 OMEGA, solver=solver, **REFERENCE_SETTINGS)
    elapsed = time.perf_counter() - t0
    OUT.mkdir(exist_ok=True)
    tmp = path.with_name(path.stem + ".part.npz")
    np.savez(tmp, db=res.db, periodic=res.periodic, elapsed=elapsed)
    tmp.replace(path)
    return res.db, res.periodic, elapsed, False


def main():
    import numba

    import hslds
    from hslds.paper import eccentric_excitation, standard_system
    from hslds.paper.figures import FIGURES
    from hslds.paper.figures.dynamics import clear_cache

    exc = eccentric_excitation()
    print(f"cores: {os.cpu_count()}, numba threads: {numba.get_num_threads()} "
          f"({numba.threading_layer() if _layer_ready() else 'layer not started'})")
    t0 = time.perf_counter()
    hslds.transmissibility(standard_system(0.9), exc, OMEGA[:2])
    print(f"first hslds call (numba cache load or compile): {time.perf_counter() - t0:.1f} s")

    rows = []
    tot_user = tot_hslds = 0.0
    for l_hat in L_HATS:
        system = standard_system(l_hat=l_hat, H_z=1.0)
        ref_db, ref_per, ref_t, cached = reference(l_hat)
        res = hslds.transmissibility(system, exc, OMEGA)  # the protocol both follow
        t_end = res.run.t_end
        t_win = res.window_time
        n_samp = res.run.samples_per_period
        # the machine is shared and its speed drifts: the SciPy sweep runs in five parts,
        # each followed by three hslds sweeps, so both are timed over the same minutes;
        # hslds's time is the median of those 15 runs
        user_db = np.empty((OMEGA.size, 3))
        t_user = 0.0
        h_times = []
        for part in np.array_split(np.arange(OMEGA.size), 5):
            t0 = time.perf_counter()
            user_db[part] = user_scipy_sweep(l_hat, OMEGA[part], t_end[part], t_win[part],
                                             n_samp[part])
            t_user += time.perf_counter() - t0
            for _ in range(3):
                t0 = time.perf_counter()
                res = hslds.transmissibility(system, exc, OMEGA)
                h_times.append(time.perf_counter() - t0)
        best = float(np.median(h_times))
        spread_t = (min(h_times), max(h_times))
        ok = ref_per & res.periodic
        err_h = np.nanmax(np.abs(res.db[ok] - ref_db[ok]))
        err_u = np.nanmax(np.abs(user_db[ok] - ref_db[ok]))
        np_pts = OMEGA[~ok]
        spread = np.nanmax(res.spread_db[~res.periodic]) if np.any(~res.periodic) else 0.0
        tot_user += t_user
        tot_hslds += best
        rows.append((l_hat, t_user, best, err_u, err_h, np_pts, spread, res, ref_t, cached,
                     spread_t))
    print(f"\n100-point eccentric sweep Omega 0.05-3, H_z = 1, from rest "
          f"(same time span for both: {rows[0][7].run.t_end.min():.0f}-"
          f"{rows[0][7].run.t_end.max():.0f} time units per point; hslds: median of 15 "
          f"runs interleaved with the SciPy sweep)")
    print(f"{'l_hat':>6} {'SciPy RK45 [s]':>15} {'hslds [s]':>10} {'ratio':>7} "
          f"{'SciPy max err [dB]':>19} {'hslds max err [dB]':>19}  non-periodic points")
    for l_hat, tu, th, eu, eh, npp, sp, res, _, _, (t_lo, t_hi) in rows:
        nonper = (f"{npp.size} (Omega {npp.min():.3f}-{npp.max():.3f}, spread <= {sp:.2f} dB)"
                  if npp.size else "none")
        print(f"{l_hat:>6g} {tu:>15.2f} {th:>10.3f} {tu / th:>6.0f}x {eu:>19.4f} {eh:>19.4f}  "
              f"{nonper}")
        c = res.counters
        print(f"{'':>6} hslds: {c['steps']} steps, {c['rejected_steps']} rejected, "
              f"{c['rhs_evaluations']} RHS + {c['sample_evaluations']} sample evaluations "
              f"({res.solver.name} rtol {res.solver.rtol:g}); hslds runs {t_lo:.3f}-"
              f"{t_hi:.3f} s")
    print(f"both sweeps: SciPy {tot_user:.2f} s, hslds {tot_hslds:.3f} s, "
          f"ratio {tot_user / tot_hslds:.0f}x")
    for l_hat, *_, ref_t, cached, _ in rows:
        print(f"reference l_hat={l_hat:g}: DOP853 rtol 1e-10, {REFERENCE_SETTINGS}, "
              + ("cached in bench_out/" if cached else f"computed now in {ref_t:.0f} s"))

    clear_cache()
    t0 = time.perf_counter()
    times = {}
    for n in range(6, 14):
        t1 = time.perf_counter()
        FIGURES[n]()
        times[n] = time.perf_counter() - t1
    total = time.perf_counter() - t0
    print(f"\nFigs. 6-13 regenerated in {total:.1f} s (" + ", ".join(
        f"{n}: {t:.1f}" for n, t in times.items()) + ") with the compiled code loaded")
    cold = _cold_figures()
    if cold is not None:
        print(f"Figs. 6-13 in a fresh process with an empty numba cache (compilation "
              f"included): {cold:.1f} s")


def _cold_figures():
    """Wall time of Figs. 6-13 in a new interpreter whose numba cache starts empty."""
    import subprocess
    import sys
    import tempfile

    code = ("import time; t = time.perf_counter()\n"
            "from hslds.paper.figures import FIGURES\n"
            "[FIGURES[n]() for n in range(6, 14)]\n"
            "print(time.perf_counter() - t)")
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": tmp, "MPLBACKEND": "Agg"}
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                             text=True, timeout=900)
    if out.returncode != 0:
        print("cold-cache figure run failed:", out.stderr[-500:])
        return None
    return float(out.stdout.strip().splitlines()[-1])


def _layer_ready():
    try:
        import numba

        numba.threading_layer()
        return True
    except ValueError:
        return False


if __name__ == "__main__":
    main()
