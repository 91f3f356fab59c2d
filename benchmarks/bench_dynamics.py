"""Dynamics benchmark: the paper's 100-point eccentric sweep, hslds against hand-written SciPy.

One run measures, side by side (issue 4):

(a) a hand-written ``scipy.integrate.solve_ivp`` RK45 loop with ode45's tolerances
    (rtol 1e-3, atol 1e-6) and a plain-Python right-hand side written from paper Eq. (11)
    and Eq. (13) directly, as a user would write it. It integrates from rest over the same
    time span as hslds (hslds's transient plus its RMS windows at that frequency) and takes
    the RMS over the same final window, sampled at the same phases (hslds's samples per
    period at that frequency), so both solve exactly the same problem and only the
    integrator differs;
(b) ``hslds.transmissibility`` (default: compiled Dormand-Prince 8(5,3), attractor-safe
    uniform tolerance, parallel over points), every point from rest
    (``multistability="off"``: the same problem as the SciPy loop), on all threads and on
    one thread;

for Omega in [0.05, 3] (100 points), eccentric excitation (Eq. 15), H_z = 1, l_hat = 0.667
and 0.9. Errors are against a DOP853 rtol 1e-10 reference on the same protocol computed by
hslds's scipy path with tol_db = 1e-3 and twice the sampling (cached in bench_out/,
computed once), at the points
that are periodic in both; non-periodic points are reported separately (T is only defined
to its spread there, PHYSICS.md §3). Then the time to regenerate Figs. 6-13, in this
process and in a fresh one whose numba cache starts empty (compilation included). Also,
each measured side by side in the same run: the default against the Dormand-Prince 5(4)
default before it, the opt-in contraction-gated transient and the relaxed transient of
an earlier default;
the cost of the multistability
evidence; the engine before its bundled signature (issue 9) against now; and many
designs in one call against a loop over them.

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


#: the engine before its inputs were bundled (issue 9): timed side by side with the
#: current one when the repository's history is at hand
BEFORE_BUNDLING = "2e71c9c"


def main():
    import numba

    import hslds
    from hslds.paper import eccentric_excitation, standard_system
    from hslds.paper.figures import FIGURES
    from hslds.paper.figures.dynamics import clear_cache

    exc = eccentric_excitation()
    threads = numba.get_num_threads()
    print(f"cores: {os.cpu_count()}, numba threads: {threads} "
          f"({numba.threading_layer() if _layer_ready() else 'layer not started'})")
    t0 = time.perf_counter()
    hslds.transmissibility(standard_system(0.9), exc, OMEGA[:2])
    print(f"first hslds call (numba cache load or compile): {time.perf_counter() - t0:.1f} s")

    def sweep(system):
        # the problem the SciPy loop solves: every point from rest, nothing else
        return hslds.transmissibility(system, exc, OMEGA, multistability="off")

    rows = []
    tot_user = tot_hslds = tot_one = 0.0
    for l_hat in L_HATS:
        system = standard_system(l_hat=l_hat, H_z=1.0)
        ref_db, ref_per, ref_t, cached = reference(l_hat)
        res = sweep(system)  # the protocol both follow
        t_end = res.run.t_end
        t_win = res.window_time
        n_samp = res.run.samples_per_period
        # the machine is shared and its speed drifts: the SciPy sweep runs in five parts,
        # each followed by three hslds sweeps on all threads and one on one thread, so
        # all are timed over the same minutes; hslds's time is the median of its runs
        user_db = np.empty((OMEGA.size, 3))
        t_user = 0.0
        h_times, one_times = [], []
        for part in np.array_split(np.arange(OMEGA.size), 5):
            t0 = time.perf_counter()
            user_db[part] = user_scipy_sweep(l_hat, OMEGA[part], t_end[part], t_win[part],
                                             n_samp[part])
            t_user += time.perf_counter() - t0
            for _ in range(3):
                t0 = time.perf_counter()
                res = sweep(system)
                h_times.append(time.perf_counter() - t0)
            numba.set_num_threads(1)
            try:
                t0 = time.perf_counter()
                sweep(system)
                one_times.append(time.perf_counter() - t0)
            finally:
                numba.set_num_threads(threads)
        best = float(np.median(h_times))
        one = float(np.median(one_times))
        spread_t = (min(h_times), max(h_times))
        ok = ref_per & res.periodic
        err_h = np.nanmax(np.abs(res.db[ok] - ref_db[ok]))
        err_u = np.nanmax(np.abs(user_db[ok] - ref_db[ok]))
        np_pts = OMEGA[~ok]
        spread = np.nanmax(res.spread_db[~res.periodic]) if np.any(~res.periodic) else 0.0
        tot_user += t_user
        tot_hslds += best
        tot_one += one
        rows.append((l_hat, t_user, best, err_u, err_h, np_pts, spread, res, ref_t, cached,
                     spread_t, one))
    print(f"\n100-point eccentric sweep Omega 0.05-3, H_z = 1, from rest "
          f"(same time span for both: {rows[0][7].run.t_end.min():.0f}-"
          f"{rows[0][7].run.t_end.max():.0f} time units per point; hslds: median of 15 "
          f"runs on {threads} threads and of 5 on one, interleaved with the SciPy sweep)")
    print(f"{'l_hat':>6} {'SciPy RK45 [s]':>15} {'hslds [s]':>10} {'ratio':>7} "
          f"{'1 thread [s]':>13} {'ratio':>7} {'SciPy max err [dB]':>19} "
          f"{'hslds max err [dB]':>19}  non-periodic points")
    for l_hat, tu, th, eu, eh, npp, sp, res, _, _, (t_lo, t_hi), one in rows:
        nonper = (f"{npp.size} (Omega {npp.min():.3f}-{npp.max():.3f}, spread <= {sp:.2f} dB)"
                  if npp.size else "none")
        print(f"{l_hat:>6} {tu:>15.2f} {th:>10.3f} {tu / th:>6.0f}x {one:>13.3f} "
              f"{tu / one:>6.0f}x {eu:>19.4f} {eh:>19.4f}  {nonper}")
        c = res.stats
        print(f"{'':>6} hslds: {c['steps']} steps, {c['rejected_steps']} rejected, "
              f"{c['rhs_evaluations']} RHS + {c['sample_evaluations']} sample evaluations "
              f"({res.solver.name} rtol {res.solver.rtol:g}, "
              f"relax_transient={res.solver.relax_transient}, contraction_gate="
              f"{res.solver.contraction_gate}); hslds runs {t_lo:.3f}-"
              f"{t_hi:.3f} s")
    print(f"both sweeps: SciPy {tot_user:.2f} s, hslds {tot_hslds:.3f} s on {threads} "
          f"threads (ratio {tot_user / tot_hslds:.0f}x), {tot_one:.3f} s on one thread "
          f"(ratio {tot_user / tot_one:.0f}x)")
    for l_hat, *_, ref_t, cached, _, _ in rows:
        print(f"reference l_hat={l_hat:g}: DOP853 rtol 1e-10, {REFERENCE_SETTINGS}, "
              + ("cached in bench_out/" if cached else f"computed now in {ref_t:.0f} s"))

    _safety_cost(exc)
    _multistability_cost(exc)
    _engine_before_bundling()
    _many_systems(exc)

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


def _alternate(fns, repeats):
    """Wall times of ``fns`` run alternately ``repeats`` times: ``{name: [times]}``."""
    times = {k: [] for k in fns}
    for _ in range(repeats):
        for k, f in fns.items():
            t0 = time.perf_counter()
            f()
            times[k].append(time.perf_counter() - t0)
    return times


def _fmt_times(times, base):
    med = {k: float(np.median(v)) for k, v in times.items()}
    mins = {k: min(v) for k, v in times.items()}
    return ", ".join(f"{k} {med[k]:.3f} s (min {mins[k]:.3f}; {med[k] / med[base]:.2f}x "
                     f"median, {mins[k] / mins[base]:.2f}x min)" for k in times)


def _safety_cost(exc):
    """The default against the 5(4) default before it (uniform tolerance), its opt-in
    gated transient and the relaxed transient of an earlier default."""
    import hslds
    from hslds.paper import standard_system
    from hslds.solvers.timeint import DormandPrince, DormandPrince853

    systems = [standard_system(l_hat, H_z=1.0) for l_hat in L_HATS]
    solvers = {"DOP853 (default)": DormandPrince853(),
               "5(4) uniform (the default before)": DormandPrince(),
               "5(4) gated": DormandPrince(contraction_gate=True),
               "5(4) relaxed transient": DormandPrince(relax_transient=True)}
    fns = {k: (lambda s=s: [hslds.transmissibility(x, exc, OMEGA, solver=s,
                                                   multistability="off") for x in systems])
           for k, s in solvers.items()}
    res = {k: f() for k, f in fns.items()}
    steps = {k: sum(r.stats["steps"] for r in v) for k, v in res.items()}
    nfev = {k: sum(int(r.stats["rhs_evaluations"]) for r in v) for k, v in res.items()}
    base = "5(4) uniform (the default before)"
    diff = max(float(np.nanmax(np.abs(a.db - b.db)))
               for a, b in zip(res["5(4) gated"], res[base], strict=True))
    kept = sum(int(np.sum(r.run.extra["contraction_gate"] == 1)) for r in res["5(4) gated"])
    back = sum(int(np.sum(r.run.extra["contraction_gate"] == 2)) for r in res["5(4) gated"])
    times = _alternate(fns, 8)
    print("\nmethod and transient tolerance (both sweeps, 8 alternating runs): "
          + _fmt_times(times, base) + "; steps (right-hand-side evaluations) "
          + ", ".join(f"{k} {v} ({nfev[k]})" for k, v in steps.items())
          + f"; gate kept at {kept} of {2 * OMEGA.size} points, rolled back at {back}; "
          f"max |T_gated - T_uniform| {diff:.4f} dB")


def _multistability_cost(exc):
    """transmissibility with its default multistability check against from rest alone."""
    import hslds
    from hslds.paper import standard_system

    system = standard_system(0.667, H_z=1.0)
    fns = {"rest only": lambda: hslds.transmissibility(system, exc, OMEGA,
                                                       multistability="off"),
           "default (+ both sweeps)": lambda: hslds.transmissibility(system, exc, OMEGA),
           "perturbed": lambda: hslds.transmissibility(system, exc, OMEGA,
                                                       multistability="perturbed")}
    res = fns["default (+ both sweeps)"]()
    times = _alternate(fns, 5)
    print(f"cost of the multistability evidence (l_hat 0.667 sweep; "
          f"{int(res.multistable.sum())} multistable points found): "
          + _fmt_times(times, "rest only"))


def _engine_before_bundling():
    """The engine now against its version before the bundled signature, same run."""
    import subprocess
    import sys
    import tempfile

    import hslds
    from hslds.paper import eccentric_excitation, standard_system
    from hslds.solvers.timeint import DormandPrince

    root = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as tmp:
        try:
            tar = subprocess.run(["git", "-C", str(root), "archive", BEFORE_BUNDLING,
                                  "src/hslds"], capture_output=True, check=True).stdout
            subprocess.run(["tar", "-x", "-C", tmp], input=tar, check=True)
        except (OSError, subprocess.CalledProcessError):
            print(f"engine before the bundling ({BEFORE_BUNDLING}): not available here")
            return
        os.rename(os.path.join(tmp, "src", "hslds"), os.path.join(tmp, "hslds_before"))
        sys.path.insert(0, tmp)
        try:
            import hslds_before
            import hslds_before.paper as before_paper

            new_sys = [standard_system(l, H_z=1.0) for l in L_HATS]
            old_sys = [before_paper.standard_system(l, H_z=1.0) for l in L_HATS]
            new_exc, old_exc = eccentric_excitation(), before_paper.eccentric_excitation()
            # the same method both: the Dormand-Prince 5(4) default of then
            dp5 = DormandPrince()
            fns = {"before": lambda: [hslds_before.transmissibility(s, old_exc, OMEGA)
                                      for s in old_sys],
                   "now": lambda: [hslds.transmissibility(s, new_exc, OMEGA, solver=dp5,
                                                          multistability="off")
                                   for s in new_sys]}
            t0 = time.perf_counter()
            fns["before"]()
            first = time.perf_counter() - t0
            a, b = fns["now"](), fns["before"]()
            diff = max(float(np.nanmax(np.abs(x.db - y.db))) for x, y in zip(a, b, strict=True))
            times = _alternate(fns, 10)
            print(f"engine before the bundled signature ({BEFORE_BUNDLING}) and now, both "
                  f"sweeps, 10 alternating runs: " + _fmt_times(times, "before")
                  + f"; max |T_now - T_before| {diff:.1e} dB; first call of the old build "
                  f"(its compilation) {first:.0f} s")
        finally:
            sys.path.remove(tmp)
            for name in [m for m in sys.modules if m.startswith("hslds_before")]:
                del sys.modules[name]


def _many_systems(exc):
    """Many designs in one call against a loop over them (parameter studies, issue 13)."""
    import hslds
    from hslds.analysis.forced_response import transmissibility_many
    from hslds.paper import standard_system

    w = np.linspace(0.05, 3.0, 10)
    rng = np.random.default_rng(0)
    params = [(float(a), float(b)) for a, b in zip(rng.uniform(0.667, 0.95, 60),
                                                   rng.uniform(0.0, 1.0, 60), strict=True)]

    def build():
        return [standard_system(l_hat=a, H_z=b) for a, b in params]

    def loop():
        return [hslds.transmissibility(s, exc, w, multistability="off") for s in build()]

    def many():
        return transmissibility_many(build(), exc, w, multistability="off")

    times = _alternate({"loop": loop, "many": many}, 3)
    tb = min(_alternate({"build": build}, 3)["build"])
    n = len(params) * w.size
    print(f"{len(params)} designs x {w.size} Omega ({n} points, new systems each run, "
          f"building them {tb:.2f} s): " + _fmt_times(times, "loop")
          + f"; {n / min(times['many']):.0f} points/s in one call")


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
