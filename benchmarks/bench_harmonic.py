"""Harmonic-balance benchmark: the eccentric QZS raft's frequency response with stability.

One run measures, interleaved and repeated (issue 12, Must show):

(a) ``hslds.harmonic_balance`` of the paper raft (l_hat = 0.667, H_z = 1, Eq. 11) under the
    eccentric excitation (Eq. 15) over Omega 0.05-3, with stability (Floquet multipliers
    at every point, bifurcations located), harmonics chosen per point so that T is
    converged to 0.01 dB, landing on the 100 frequencies of the dynamics benchmark;
(b) the hand-written SciPy RK45 sweep of benchmarks/bench_dynamics.py on those 100
    frequencies (the same time spans and windows as hslds's time integration);
(c) pyHarm-os, when it installs from the registry into its own venv (bench_out/, made
    on demand, never a project dependency), on the same problem written out as matrices
    and eight cubic connectors (benchmarks/_pyharm_peer.py), 9 harmonics, its
    pseudo-arclength FRF; run as a subprocess with a time limit, skipped with a message
    where it does not install.

(d) ``hslds.shooting`` (the compiled flow) against the solve_ivp shooting it replaced,
    from the same HB orbit on hard points (beside Neimark-Sacker points and folds).

Accuracy: max |T - T_ref| at the 100 frequencies where the reference is periodic, the
reference being the DOP853 rtol 1e-10 steady state from rest of bench_dynamics.py (cached
in bench_out/). HB gives every coexisting orbit at a frequency: the stable one nearest
the reference is compared (time integration from rest reaches one of them); pyHarm's
branch is interpolated at the frequency likewise. Times are wall-clock on this shared
machine: the ratios measured in the same run are the figures to read.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
OUT = HERE.parent / "bench_out"
L_HAT = 0.667
RANGE = (0.05, 3.0)
REPEATS = 3
PYHARM_NH = 9
PYHARM_TIMEOUT_S = 300


def _dynamics_module():
    spec = importlib.util.spec_from_file_location("bench_dynamics", HERE / "bench_dynamics.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


# ----------------------------------------------------------------- pyHarm-os peer
def pyharm_python():
    """Interpreter of a venv holding pyHarm-os (made on demand), or None with a reason."""
    venv = OUT / "pyharm_venv"
    py = venv / "bin" / "python"
    ok = py.exists() and subprocess.run([str(py), "-c", "import pyHarm"],
                                        capture_output=True).returncode == 0
    if ok:
        return py, None
    OUT.mkdir(exist_ok=True)
    try:
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True,
                       capture_output=True, timeout=300)
        r = subprocess.run([str(py), "-m", "pip", "install", "--quiet", "pyharm-os"],
                           capture_output=True, text=True, timeout=1800)
    except (subprocess.SubprocessError, OSError) as e:
        return None, f"could not make its venv: {e}"
    if r.returncode != 0:
        return None, "pip install pyharm-os failed: " + r.stderr.strip()[-300:]
    return py, None


def pyharm_problem(system, excitation):
    """The raft as pyHarm takes it: matrices and the cubic vertical springs."""
    B, _, kind, params, _ = system.arrays
    dirs, ks = [], []
    for i in range(B.shape[0]):
        for a in range(3):
            if kind[i, a] != 0:
                raise ValueError("the pyHarm peer handles polynomial laws only")
            n = int(params[i, a, 0])
            if n >= 2 and params[i, a, 2] != 0.0:
                raise ValueError("the pyHarm peer handles odd (linear + cubic) laws only")
            if n >= 3 and params[i, a, 3] != 0.0:
                b = B[i, a]
                nb = float(np.linalg.norm(b))
                dirs.append((b / nb).tolist())
                ks.append(float(params[i, a, 3]) * nb**4)
    return {"M": system.mass_matrix.tolist(), "C": system.damping_matrix.tolist(),
            "K": system.linearised().K.tolist(), "cubic_dirs": dirs, "cubic_k": ks,
            "force": excitation.amplitude_at(1.0).real.tolist(),
            "omega_range": list(RANGE), "nh": PYHARM_NH, "nti": 64, "ds0": 0.01,
            "ds_max": 0.05, "ds_min": 1e-6, "repeats": 1}


def run_pyharm(py, problem):
    """One pyHarm run in a subprocess: (seconds, omega, T) or (None, message)."""
    with tempfile.TemporaryDirectory() as tmp:
        pin, pout = Path(tmp) / "problem.json", Path(tmp) / "result.json"
        pin.write_text(json.dumps(problem))
        try:
            r = subprocess.run([str(py), str(HERE / "_pyharm_peer.py"), str(pin), str(pout)],
                               cwd=tmp, capture_output=True, text=True,
                               timeout=PYHARM_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            return None, f"did not finish within {PYHARM_TIMEOUT_S} s"
        if r.returncode != 0 or not pout.exists():
            return None, "failed: " + r.stderr.strip()[-300:]
        d = json.loads(pout.read_text())
    return d["times"][0], np.array(d["omega"]), np.array(d["T"])


# ----------------------------------------------------------------- shooting
#: hard points of hslds.shooting: (excitation, l_hat, HB range, frequencies); beside the
#: eccentric raft's Neimark-Sacker points 0.50035 / 0.62242, the vertical raft's folds
#: 0.44703 / 0.31210, and the superharmonic region's unstable orbit at 0.1
SHOOTING_POINTS = [("eccentric", 0.667, (0.45, 0.56), (0.5003, 0.5004)),
                   ("eccentric", 0.667, (0.58, 0.66), (0.6222, 0.6227)),
                   ("vertical", 0.667, (0.30, 0.46), (0.3122, 0.4470)),
                   ("eccentric", 0.667, (0.09, 0.11), (0.1,))]


def scipy_shooting(system, excitation, omega, y0, rtol=1e-11, atol=1e-13, tol=1e-10):
    """The shooting hslds had before the compiled flow: Newton on the period map with the
    variational equations integrated alongside by solve_ivp DOP853 (a Python right-hand
    side on the System's compiled restoring force and tangent stiffness)."""
    from scipy.integrate import solve_ivp

    Minv = np.linalg.inv(system.mass_matrix)
    C = np.asarray(system.damping_matrix, dtype=float)
    A = excitation.amplitude_at(omega).reshape(6)
    T = 2 * np.pi / omega

    def rhs(t, s):
        q, qd = s[:6], s[6:12]
        Ja = np.zeros((12, 12))
        Ja[:6, 6:] = np.eye(6)
        Ja[6:, :6] = -Minv @ system.tangent_stiffness(q)
        Ja[6:, 6:] = -Minv @ C
        return np.concatenate([qd, Minv @ ((A * np.exp(1j * omega * t)).real
                                           - system.restoring_force(q, qd)),
                               (Ja @ s[12:].reshape(12, 12)).ravel()])

    y = np.asarray(y0, dtype=float).copy()
    for _ in range(25):
        end = solve_ivp(rhs, (0.0, T), np.concatenate([y, np.eye(12).ravel()]),
                        method="DOP853", rtol=rtol, atol=atol).y[:, -1]
        g, mono = end[:12] - y, end[12:].reshape(12, 12)
        if np.linalg.norm(g) <= tol * np.linalg.norm(y):
            return y, np.linalg.eigvals(mono)
        y = y + np.linalg.solve(mono - np.eye(12), -g)
    raise RuntimeError("scipy shooting did not converge")


def shooting_bench(repeats):
    """hslds.shooting (compiled flow) against :func:`scipy_shooting` from the same HB
    start, interleaved: rows of (label, t_new list, t_old list, |dy|/|y|, max d|mu|)."""
    import hslds
    from hslds.paper import eccentric_excitation, standard_system, vertical_excitation

    rows = []
    for name, l_hat, rng, oms in SHOOTING_POINTS:
        system = standard_system(l_hat)
        exc = eccentric_excitation() if name == "eccentric" else vertical_excitation()
        hb = hslds.harmonic_balance(system, exc, rng, at=list(oms))
        for w in oms:
            # the orbit whose largest multiplier is nearest the unit circle
            i = min(hb.points_at(w),
                    key=lambda j: abs(np.max(np.abs(hb.multipliers[j])) - 1.0))
            y0 = hb.initial_state(i)
            hslds.shooting(system, exc, w, y0)  # compiled code loaded, not timed
            t_new, t_old = [], []
            for _ in range(repeats):
                t0 = time.perf_counter()
                sh = hslds.shooting(system, exc, w, y0)
                t_new.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                y_old, mu_old = scipy_shooting(system, exc, w, y0)
                t_old.append(time.perf_counter() - t0)
            dy = float(np.linalg.norm(sh.state - y_old) / np.linalg.norm(y_old))
            dmu = float(np.max(np.abs(np.sort(np.abs(sh.multipliers))
                                      - np.sort(np.abs(mu_old)))))
            rows.append((f"{name} Omega {w:g} (max |mu| "
                         f"{np.max(np.abs(sh.multipliers)):.5f}, {sh.status})",
                         t_new, t_old, dy, dmu))
    return rows


# ----------------------------------------------------------------- accuracy
def hb_error(hb, omega, ref, ok):
    """max over periodic reference points of |T - T_ref| for the nearest stable orbit."""
    worst = 0.0
    for n in np.flatnonzero(ok):
        idx = hb.points_at(omega[n])
        idx = [i for i in idx if hb.stable[i]] or list(idx)
        if not idx:
            return np.inf
        worst = max(worst, min(float(np.nanmax(np.abs(hb.db[i] - ref[n]))) for i in idx))
    return worst


def branch_error(om_b, T_b, omega, ref, ok):
    """Same for a branch given as points (interpolated on every segment crossing), and
    the number of periodic reference points the branch reaches."""
    worst = 0.0
    covered = 0
    for n in np.flatnonzero(ok):
        w = omega[n]
        cands = []
        for j in range(om_b.size - 1):
            a, b = om_b[j], om_b[j + 1]
            if (a - w) * (b - w) <= 0 and a != b:
                f = (w - a) / (b - a)
                cands.append(T_b[j] + f * (T_b[j + 1] - T_b[j]))
        if not cands:
            continue
        covered += 1
        worst = max(worst, min(float(np.nanmax(np.abs(c - ref[n]))) for c in cands))
    return worst, covered


def main():
    import hslds
    from hslds.paper import eccentric_excitation, standard_system

    dyn = _dynamics_module()
    omega = dyn.OMEGA
    system = standard_system(l_hat=L_HAT, H_z=1.0)
    exc = eccentric_excitation()
    ref_db, ref_per, _, cached = dyn.reference(L_HAT)
    ti = hslds.transmissibility(system, exc, omega)  # the protocol the SciPy sweep follows
    t_end, t_win, n_samp = ti.run.t_end, ti.window_time, ti.run.samples_per_period
    # warm-up: compiled kernels loaded, not timed
    hslds.harmonic_balance(system, exc, (1.0, 1.1))

    py, why = pyharm_python()
    problem = pyharm_problem(system, exc) if py is not None else None
    t_hb, t_sp, t_ph = [], [], []
    ph_result = None
    hb = user = None
    for rep in range(REPEATS):
        # the 100-point sweep: the continuation lands on the sweep's frequencies
        t0 = time.perf_counter()
        hb = hslds.harmonic_balance(system, exc, RANGE, at=omega)
        t_hb.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        user = dyn.user_scipy_sweep(L_HAT, omega, t_end, t_win, n_samp)
        t_sp.append(time.perf_counter() - t0)
        if py is not None and (rep == 0 or ph_result[0] is not None):
            ph_result = run_pyharm(py, problem)
            if ph_result[0] is not None:
                t_ph.append(ph_result[0])
    ok = ref_per
    # accuracy of the timed result at the 100 frequencies
    err_hb = hb_error(hb, omega, ref_db, ok)
    err_sp = float(np.nanmax(np.abs(user[ok] - ref_db[ok])))
    print(f"eccentric QZS raft (l_hat {L_HAT}, H_z 1), Omega {RANGE[0]}-{RANGE[1]}, "
          f"{REPEATS} interleaved repetitions, wall seconds min / median")
    print(f"  hslds HB: {hb.message}")
    print(f"    harmonics {hb.harmonics.min()}-{hb.harmonics.max()}, largest T truncation "
          f"estimate {np.nanmax(hb.harmonics_error_db):.4f} dB, "
          f"{hb.stats.get('floquet_evaluations', 0)} monodromy evaluations")
    print("    " + hb.describe_bifurcations().replace("\n", "\n    "))

    def row(name, ts, err):
        print(f"  {name:<34} {min(ts):8.2f} {np.median(ts):8.2f}   max |T - T_ref| "
              f"{err:.4f} dB ({int(ok.sum())} periodic reference points)")

    row("hslds harmonic_balance (stability)", t_hb, err_hb)
    row("SciPy RK45 sweep (hand-written)", t_sp, err_sp)
    if py is None:
        print(f"  pyHarm-os: skipped ({why})")
    elif not t_ph:
        print(f"  pyHarm-os {PYHARM_NH} harmonics: {ph_result[1]}")
    else:
        err_ph, covered = branch_error(ph_result[1], ph_result[2], omega, ref_db, ok)
        row(f"pyHarm-os {PYHARM_NH} harmonics", t_ph, err_ph)
        om_ph = ph_result[1]
        print(f"    pyHarm-os: {om_ph.size} points, Omega {om_ph.min():.3g}-{om_ph.max():.3g}, "
              f"its branch reaches {covered} of the {int(ok.sum())} periodic reference "
              "points (the error is over those)")
        print(f"  ratio pyHarm-os / hslds HB (median): {np.median(t_ph) / np.median(t_hb):.1f}x")
    print(f"  ratio SciPy RK45 / hslds HB: min {min(t_sp) / min(t_hb):.2f}x, median "
          f"{np.median(t_sp) / np.median(t_hb):.2f}x")
    print(f"  reference: DOP853 rtol 1e-10 from rest ({'cached' if cached else 'computed'})")

    print(f"shooting from the HB orbit, hslds (compiled flow) vs solve_ivp DOP853 variational "
          f"equations, {REPEATS} interleaved repetitions, wall seconds min / median")
    ratios = []
    for label, t_new, t_old, dy, dmu in shooting_bench(REPEATS):
        ratios.append((min(t_old) / min(t_new), np.median(t_old) / np.median(t_new)))
        print(f"  {label:<46} new {min(t_new):.3f} / {np.median(t_new):.3f}  old "
              f"{min(t_old):.3f} / {np.median(t_old):.3f}  ratio {ratios[-1][1]:.1f}x  "
              f"|dy|/|y| {dy:.1e}  d|mu| {dmu:.1e}")
    r = np.array(ratios)
    print(f"  ratio old / new over the points: min {r[:, 0].min():.1f}x, median "
          f"{np.median(r[:, 1]):.1f}x")


if __name__ == "__main__":
    os.environ.setdefault("MPLBACKEND", "Agg")
    main()
