"""Harmonic-balance branches beside the time integration of Figs. 6-13, and their checks.

The compute step of each dynamic figure continues the branch of periodic orbits of every
case by harmonic balance (:func:`hslds.harmonic_balance`, Omega from the grid's top down
to its bottom, stability and bifurcations) and stores it in the figure's Dataset
(:func:`hb_vars`); the draw step overlays it (:func:`draw_branch`: stable solid, unstable
dashed, bifurcations marked) on the time-integration points; two consistency checks read
the Dataset alone:

* :func:`jump_claims`: every jump of a sweep (up, down) of time integration sits at a
  fold of the HB branch, within the grid spacing of the sweep;
* :func:`nonperiodic_claim`: at every non-periodic point of time integration (PHYSICS.md
  §4) the branch has no stable periodic orbit, or the stable orbit that coexists there is
  named and shown to be an attractor (time integration started on it stays on it: the
  protocol's own initial state lies in another basin).

A case whose continuation fails is stored with its status and message and reported as
"not computed" in the claims, never dropped.

References
----------
B. Li, C. Shuai, J. Ma, Scientific Reports 14 (2024) 8212 (paper Eq. 11-15);
PHYSICS.md §3-4.
"""

from __future__ import annotations

import numpy as np

from ._base import Claim

__all__ = ["HB_RANGE_NOTE", "JUMP_DB", "HYSTERESIS_DB", "VERIFY_TOL_DB", "hb_branches",
           "hb_vars", "nonperiodic_omegas", "verify_rows", "draw_branch", "jump_claims",
           "nonperiodic_claim", "hb_legend_handles", "clear_hb_cache"]

#: a sweep's step between neighbouring grid points counts as a jump above this [dB]
#: (beyond the window-to-window spread of both points) ...
JUMP_DB = 3.0
#: ... where, at the point before the step, the other protocols sit on another state
#: (differ by more than this [dB]): a jump ends a hysteresis loop
HYSTERESIS_DB = 1.0
#: time integration started on a stable HB orbit must stay on it within this [dB]
VERIFY_TOL_DB = 0.1
#: a stable orbit whose largest Floquet multiplier is this close to 1 is weakly stable: a
#: perturbation decays by less than 1 % per period, too slowly for the steady-state test
#: of time integration (windows of a few periods, 0.1 % residual) to call it periodic
MARGINAL_MU = 0.99
#: HB settings of the figures (the truncation tolerance of T, the harmonics' cap)
HB_TOL_DB = 0.01
HB_MAX_HARMONICS = 60
HB_RANGE_NOTE = ("one branch continued by harmonic balance from the grid's highest Omega "
                 "down to its lowest (other branches, e.g. isolas, are not searched)")
_DIRS = ("x", "y", "z")
#: open markers of the located bifurcations (open circles are the non-periodic points)
_KIND_MARKERS = {"fold": "s", "branch point": "x", "period-doubling": "D",
                 "neimark-sacker": "^"}
_PROTO_WORDS = {"rest": "from rest", "sweep-up": "sweep up", "sweep-down": "sweep down"}

_HB_CACHE: dict = {}
#: a directory shared by the worker processes of one ``hslds reproduce`` run (set by the
#: runner before it forks, None otherwise): a branch computed by one worker is read by the
#: others (Figs. 7, 11, 12 share the QZS raft at H_z = 1, D_r = 0.5, and so on)
SHARED_DIR = None


def clear_hb_cache():
    """Forget the HB branches memoised between figure functions."""
    _HB_CACHE.clear()


def _shared(key, compute):
    """``compute()`` once per key across the processes sharing :data:`SHARED_DIR`: the
    first takes the key's ``flock`` and writes the pickled result, the others wait for
    the lock and read it (each process holds one lock at a time: no deadlock)."""
    import fcntl
    import hashlib
    import os
    import pickle
    from pathlib import Path

    if SHARED_DIR is None:
        return compute()
    d = Path(SHARED_DIR)
    name = hashlib.sha256(repr(key).encode()).hexdigest()[:32]
    path, lock = d / f"{name}.pkl", d / f"{name}.lock"
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        if path.exists():
            try:
                return pickle.loads(path.read_bytes())  # written by a sibling worker
            except (OSError, pickle.PickleError, EOFError, AttributeError):
                pass
        res = compute()
        tmp = path.with_name(f"{path.name}.{os.getpid()}.part")
        tmp.write_bytes(pickle.dumps(res))
        tmp.replace(path)
        return res
    finally:
        os.close(fd)


def excitation_named(name):
    """The paper's excitation: "vertical" (Eq. 14), else the eccentric one (Eq. 15)."""
    from ..raft import eccentric_excitation, vertical_excitation

    return vertical_excitation() if name == "vertical" else eccentric_excitation()


def hb_branches(cases, excitation: str, omega, at=None):
    """HB branch of each case ``(l_hat, H_z, D_r)``: a HarmonicBalanceResult, or the
    one-line reason it could not be computed (str). ``at[k]``: frequencies case k's
    branch must land on (every crossing a point). Memoised."""
    from ...analysis.frf import harmonic_balance
    from ..raft import standard_system

    hi, lo = float(np.max(omega)), float(np.min(omega))
    out = []
    for k, (lv, h, dr) in enumerate(cases):
        pts = tuple(sorted({float(v) for v in (at[k] if at is not None else ())}))
        key = (float(lv), float(h), float(dr), excitation, hi, lo, pts)
        if key not in _HB_CACHE:
            def compute(lv=lv, h=h, dr=dr, pts=pts):
                try:
                    res = harmonic_balance(standard_system(l_hat=lv, H_z=h, D_r=dr),
                                           excitation_named(excitation), (hi, lo),
                                           at=pts or None, tol_db=HB_TOL_DB,
                                           max_harmonics=HB_MAX_HARMONICS)
                    if res.omega.size == 0:
                        res = f"no point computed ({res.status}: {res.message})"
                except Exception as exc:  # noqa: BLE001 - reported as "not computed"
                    res = f"{type(exc).__name__}: {exc}"
                return res

            _HB_CACHE[key] = _shared(key, compute)
        out.append(_HB_CACHE[key])
    return out


def nonperiodic_omegas(ds, curve_dim):
    """Per curve, the grid frequencies where some protocol's point is not periodic (and
    did not fail)."""
    npr = (ds["periodic"].values == 0) & (ds["failed"].values == 0)  # (P, C, F)
    w = ds["omega"].values
    return [w[np.any(npr[:, k, :], axis=0)] for k in range(ds.sizes[curve_dim])]


def hb_vars(branches, curve_dim):
    """Data variables of the branches: dims ``(curve_dim, "hb_point")`` and
    ``(curve_dim, "hb_bifurcation")``, NaN / -1 / "" padded."""
    C = len(branches)
    ok = [b for b in branches if not isinstance(b, str)]
    n = max([b.omega.size for b in ok], default=1)
    m = max([len(b.bifurcations) for b in ok], default=1) or 1
    w = np.full((C, n), np.nan)
    T = np.full((C, n, 3), np.nan)
    st = np.full((C, n), -1, dtype=np.int8)
    H = np.full((C, n), -1, dtype=np.int64)
    bk = np.full((C, m), "", dtype=object)
    bw = np.full((C, m), np.nan)
    bT = np.full((C, m, 3), np.nan)
    bb = np.full((C, m), -1, dtype=np.int8)
    ba = np.full((C, m), -1, dtype=np.int8)
    status = np.full(C, "", dtype=object)
    message = np.full(C, "", dtype=object)
    elapsed = np.full(C, np.nan)
    for k, b in enumerate(branches):
        if isinstance(b, str):
            status[k], message[k] = "not computed", b
            continue
        p = b.omega.size
        w[k, :p], T[k, :p], st[k, :p], H[k, :p] = b.omega, b.db, b.stable, b.harmonics
        for j, f in enumerate(b.bifurcations):
            bk[k, j], bw[k, j], bT[k, j] = f.kind, f.omega, f.db
            bb[k, j], ba[k, j] = int(f.stable_before), int(f.stable_after)
        status[k] = b.status
        message[k] = b.message + ("; " + "; ".join(b.warnings) if b.warnings else "")
        elapsed[k] = float(b.stats.get("elapsed_s", np.nan))
    cp, cb = (curve_dim, "hb_point"), (curve_dim, "hb_bifurcation")
    return {
        "hb_omega": (cp, w, {"units": "1", "long_name": "Omega of the HB branch's points, "
                             "in branch order (a fold makes it go back)"}),
        "hb_T": ((*cp, "direction"), T, {"units": "dB", "long_name": "T by harmonic "
                                         "balance (paper Eq. 12, RMS over the orbit)"}),
        "hb_stable": (cp, st, {"units": "1", "long_name": "1 stable, 0 unstable "
                               "(Floquet multipliers), -1 no point"}),
        "hb_harmonics": (cp, H, {"units": "1", "long_name": "harmonics of the point"}),
        "hb_bifurcation_kind": (cb, bk.astype(str), {"units": "1", "long_name": "fold, "
                                "branch point, period-doubling or neimark-sacker"}),
        "hb_bifurcation_omega": (cb, bw, {"units": "1", "long_name": "Omega of the "
                                          "located bifurcation"}),
        "hb_bifurcation_T": ((*cb, "direction"), bT, {"units": "dB"}),
        "hb_bifurcation_stable_before": (cb, bb, {"units": "1", "long_name": "branch "
                                                  "stable before it, in branch order"}),
        "hb_bifurcation_stable_after": (cb, ba, {"units": "1"}),
        "hb_status": (curve_dim, status.astype(str), {"units": "1", "long_name": "HB "
                      "result status ('not computed': the continuation raised)"}),
        "hb_message": (curve_dim, message.astype(str), {"units": "1"}),
        "hb_elapsed": (curve_dim, elapsed, {"units": "s", "long_name": "HB wall time"}),
    }


def verify_rows(ds, branches, cases, excitation: str, curve_dim, solver, settings):
    """Rows of the non-periodic check: per curve and non-periodic grid frequency, each
    stable HB orbit there (or one row without one), time integration started on it.

    Returns the data variables over the dim ``"np_row"``.
    """
    from ...analysis.forced_response import transmissibility
    from ..raft import standard_system

    protos = [str(p) for p in ds["protocol"].values]
    w = ds["omega"].values
    npr = (ds["periodic"].values == 0) & (ds["failed"].values == 0)
    rows = []
    for k, b in enumerate(branches):
        for i in np.flatnonzero(np.any(npr[:, k, :], axis=0)):
            where = ",".join(p for a, p in enumerate(protos) if npr[a, k, i])
            base = {"curve": k, "omega": float(w[i]), "protocols": where,
                    "hb_T": np.full(3, np.nan), "verify_T": np.full(3, np.nan),
                    "verify_periodic": -1, "n_orbits": -1, "n_stable": -1,
                    "mu": np.nan}
            if isinstance(b, str):
                rows.append(base)
                continue
            idx = b.points_at(float(w[i]))
            stable = [j for j in idx if b.stable[j]]
            base.update(n_orbits=int(idx.size), n_stable=len(stable))
            if not stable:
                rows.append(base)
                continue
            system = standard_system(*cases[k])
            for j in stable:
                r = transmissibility(system, excitation_named(excitation), [float(w[i])],
                                     protocol="sweep-up", solver=solver, settings=settings,
                                     initial=b.initial_state(int(j)), multistability="off")
                rows.append({**base, "hb_T": np.asarray(b.db[j], float),
                             "mu": float(np.max(np.abs(b.multipliers[j]))),
                             "verify_T": np.asarray(r.db[0], float),
                             "verify_periodic": int(r.periodic[0] and not r.failed[0])})
    R = len(rows)

    def col(name, dt):
        return np.array([r[name] for r in rows], dtype=dt) if R else np.zeros(0, dtype=dt)

    def vec(name):
        return np.stack([r[name] for r in rows]) if R else np.zeros((0, 3))

    d1, d2 = ("np_row",), ("np_row", "direction")
    return {
        "np_curve": (d1, col("curve", np.int64), {"units": "1", "long_name": "curve index "
                                                  "of a non-periodic point"}),
        "np_omega": (d1, col("omega", float), {"units": "1", "long_name": "Omega of a "
                                               "non-periodic time-integration point"}),
        "np_protocols": (d1, col("protocols", object).astype(str),
                         {"units": "1", "long_name": "protocols not periodic there"}),
        "np_n_orbits": (d1, col("n_orbits", np.int64), {"units": "1", "long_name": "HB "
                        "branch crossings at this Omega (-1: HB not computed)"}),
        "np_n_stable": (d1, col("n_stable", np.int64), {"units": "1", "long_name":
                        "stable ones among them"}),
        "np_hb_T": (d2, vec("hb_T"), {"units": "dB", "long_name": "T of this row's stable "
                                      "HB orbit (NaN: none)"}),
        "np_hb_mu": (d1, col("mu", float), {"units": "1", "long_name": "largest |Floquet "
                                            "multiplier| of that orbit"}),
        "np_verify_T": (d2, vec("verify_T"), {"units": "dB", "long_name": "T by time "
                        "integration started on that HB orbit (its state at t = 0)"}),
        "np_verify_periodic": (d1, col("verify_periodic", np.int8),
                               {"units": "1", "long_name": "1 if that run is periodic, "
                                "-1 not run"}),
    }


# ------------------------------------------------------------------ drawing
def _segments(stable):
    out, n = [], stable.size
    if n == 0:
        return out
    i0 = 0
    for i in range(1, n + 1):
        if i == n or stable[i] != stable[i0]:
            out.append((i0, i, bool(stable[i0] > 0)))
            i0 = i
    return out


def draw_branch(ax, ds, curve_dim, k, d, color):
    """Overlay curve k's HB branch along direction d: stable solid, unstable dashed,
    located bifurcations marked (s fold, x branch point, D period doubling, ^ NS)."""
    if "hb_omega" not in ds:
        return
    sel = {curve_dim: k}
    w = ds["hb_omega"].isel(sel).values
    T = ds["hb_T"].isel(sel).values[:, d]
    st = ds["hb_stable"].isel(sel).values
    keep = st >= 0
    w, T, st = w[keep], T[keep], st[keep]
    if w.size == 0 or not np.any(np.isfinite(T)):
        return
    for i0, i1, stable in _segments(st):
        j1 = min(i1 + 1, w.size)  # overlap one point: a continuous line
        ax.plot(w[i0:j1], T[i0:j1], "-" if stable else "--", color=color,
                lw=0.9 if stable else 0.8, alpha=0.9, label="_nolegend_")
    kinds = ds["hb_bifurcation_kind"].isel(sel).values
    bw = ds["hb_bifurcation_omega"].isel(sel).values
    bT = ds["hb_bifurcation_T"].isel(sel).values[:, d]
    for kind, x, y in zip(kinds, bw, bT, strict=True):
        if kind and np.isfinite(x) and np.isfinite(y):
            ax.plot([x], [y], _KIND_MARKERS.get(str(kind), "x"), color=color, mfc="none",
                    ms=5, mew=0.9, label="_nolegend_")


def hb_legend_handles(ds):
    """Legend entries of the HB overlay (grey), for the kinds present."""
    from matplotlib.lines import Line2D

    if "hb_omega" not in ds or not np.any(ds["hb_stable"].values >= 0):
        return [], []
    hs = [Line2D([], [], color="0.3", lw=0.9), Line2D([], [], color="0.3", lw=0.8, ls="--")]
    labels = ["HB, stable", "HB, unstable"]
    kinds = {str(v) for v in np.ravel(ds["hb_bifurcation_kind"].values) if str(v)}
    for kind in sorted(kinds):
        hs.append(Line2D([], [], marker=_KIND_MARKERS.get(kind, "x"), ls="none",
                         color="0.3", mfc="none", ms=5))
        labels.append(f"HB {kind}")
    return hs, labels


# ------------------------------------------------------------------ claims
def _not_computed(ds, curve_dim, labels):
    st = ds["hb_status"].values
    msg = ds["hb_message"].values
    return [(k, f"{labels[k]}: HB not computed ({msg[k]})") for k in range(st.size)
            if str(st[k]) == "not computed"]


def _range_of(ds, curve_dim, k):
    w = ds["hb_omega"].isel({curve_dim: k}).values
    w = w[np.isfinite(w)]
    return (float(w.min()), float(w.max())) if w.size else (np.nan, np.nan)


def find_jumps(ds, curve_dim, protocol, k):
    """Jumps of one sweep's curve k: ``(omega_before, omega_after, change_dB, direction)``
    in the sweep's order. A jump: T changes by more than :data:`JUMP_DB` beyond the
    spreads of both points between neighbouring grid points, in some direction, while at
    the point before it another protocol sits on another state (more than
    :data:`HYSTERESIS_DB` apart)."""
    protos = [str(p) for p in ds["protocol"].values]
    a = protos.index(protocol)
    w = ds["omega"].values
    order = np.argsort(w) if protocol == "sweep-up" else np.argsort(w)[::-1]
    T = ds["T"].values[:, k][:, order]          # (P, F, 3)
    sp = np.nan_to_num(ds["spread"].values[:, k][:, order])
    failed = ds["failed"].values[:, k][:, order] > 0
    out = []
    for i in range(order.size - 1):
        if failed[a, i] or failed[a, i + 1]:
            continue
        step = np.abs(T[a, i + 1] - T[a, i]) - 0.5 * (sp[a, i] + sp[a, i + 1])
        step = np.where(np.isfinite(step), step, -np.inf)
        d = int(np.argmax(step))
        if step[d] <= JUMP_DB:
            continue
        others = [b for b in range(len(protos)) if b != a and not failed[b, i]]
        gap = max((float(np.nanmax(np.abs(T[b, i] - T[a, i]))) for b in others), default=0.0)
        if gap > HYSTERESIS_DB:
            signed = float(T[a, i + 1, d] - T[a, i, d])
            out.append((float(w[order[i]]), float(w[order[i + 1]]), signed, d))
    return out


def jump_claims(ds, number, curve_dim, labels, model, ptxt):
    """Consistency checks (one per sweep): every sweep jump sits at an HB fold."""
    protos = [str(p) for p in ds["protocol"].values]
    if "hb_omega" not in ds:
        return []
    missing = _not_computed(ds, curve_dim, labels)
    miss_k = {k for k, _ in missing}
    claims = []
    for p in ("sweep-up", "sweep-down"):
        if p not in protos:
            continue
        rows, ok, n_jumps, worst, quiet = [], True, 0, 0.0, []
        for k in range(len(labels)):
            jumps = find_jumps(ds, curve_dim, p, k)
            if k in miss_k:
                if jumps:
                    rows.append(f"{labels[k]}: {len(jumps)} jump(s), HB not computed")
                continue
            kinds = ds["hb_bifurcation_kind"].isel({curve_dim: k}).values
            bw = ds["hb_bifurcation_omega"].isel({curve_dim: k}).values
            folds = np.array([x for kd, x in zip(kinds, bw, strict=True)
                              if str(kd) == "fold" and np.isfinite(x)])
            lo_hb, hi_hb = _range_of(ds, curve_dim, k)
            used = set()
            for w0, w1, step, d in jumps:
                n_jumps += 1
                a, b = min(w0, w1), max(w0, w1)
                h = b - a
                where = f"Ω {w0:.4f} -> {w1:.4f} (T_{_DIRS[d]} {step:+.1f} dB, spacing {h:.4f})"
                if not (lo_hb <= a and b <= hi_hb):
                    ok = False
                    rows.append(f"{labels[k]}: jump {where} outside the HB branch's range")
                    continue
                if folds.size == 0:
                    ok = False
                    rows.append(f"{labels[k]}: jump {where}, no HB fold on the branch")
                    continue
                dist = np.maximum(0.0, np.maximum(a - folds, folds - b))
                j = int(np.argmin(dist))
                used.add(j)
                worst = max(worst, float(dist[j] / h))
                inside = dist[j] == 0.0
                ok &= bool(dist[j] <= h)
                rows.append(f"{labels[k]}: jump {where}; nearest HB fold Ω = {folds[j]:.5f}"
                            + (" (inside the step)" if inside else
                               f" ({dist[j]:.4f} outside the step, {dist[j] / h:.2f} "
                               "spacings)"))
            if k not in miss_k and folds.size > len(used):
                quiet.append(f"{labels[k]}: " + ", ".join(
                    f"{v:.5f}" for j, v in enumerate(folds) if j not in used))
        if missing:
            rows += [t for _, t in missing]
        ours = "; ".join(rows) if rows else f"no jump in the {_PROTO_WORDS[p]} curves"
        if quiet:
            # a fold the sweep does not jump at: the sweep is on another branch there, or
            # the loop is narrower than the grid or its jump smaller than JUMP_DB
            ours += ". HB folds without a jump of this sweep: " + "; ".join(quiet)
        verdict = ("not computed" if len(miss_k) == len(labels) else
                   "passed" if ok else "failed")
        claims.append(Claim(
            id=f"fig{number:02d}.hb_jumps_at_folds.{p}",
            kind="consistency check",
            statement=f"Every jump of the {_PROTO_WORDS[p]} curves of time integration sits "
                      "at a fold of the harmonic-balance branch (PHYSICS.md §4: a slow sweep "
                      "jumps where the branch it follows turns back).",
            paper="(PHYSICS.md §4; the paper does not sweep)",
            ours=ours, verdict=verdict,
            explanation=(f"jump: between neighbouring grid points T changes by more than "
                         f"{JUMP_DB:g} dB beyond both points' spreads while another protocol "
                         f"is more than {HYSTERESIS_DB:g} dB away at the point before it; "
                         f"folds located on the HB branch ({HB_RANGE_NOTE}); {n_jumps} "
                         f"jump(s); largest distance {worst:.2f} grid spacings"),
            tolerance="the fold inside the grid step of the jump, or at most one grid "
                      "spacing (that step's width) outside it",
            fails_if="a jump farther than one grid spacing from every HB fold, outside the "
                     "branch's range, or on a branch without a fold",
            model=f"{model}; harmonic balance (hslds.harmonic_balance, T to "
                  f"{HB_TOL_DB:g} dB, Floquet stability)",
            setting="harmonic balance", protocol=ptxt.replace("protocol rest", f"protocol {p}"),
            difference=f"max {worst:.2f} spacings" if n_jumps else ""))
    return claims


def _fmt_T(T):
    return "(" + ", ".join("-" if not np.isfinite(v) else f"{v:.1f}" for v in T) + ") dB"


def nonperiodic_claim(ds, number, curve_dim, labels, model, ptxt):
    """Consistency check: the non-periodic windows of time integration are where the HB
    branch has no stable orbit, or the coexisting stable orbit is shown to attract."""
    if "hb_omega" not in ds:
        return []
    protos = [str(p) for p in ds["protocol"].values]
    missing = _not_computed(ds, curve_dim, labels)
    w = ds["omega"].values
    npw = nonperiodic_omegas(ds, curve_dim)
    total = sum(int(v.size) for v in npw)
    rows_k = ds["np_curve"].values if "np_curve" in ds else np.zeros(0, int)
    texts, ok = [], True
    n_none = n_coexist = n_weak = n_bad = n_uncovered = 0
    T_all = ds["T"].values
    periodic = ds["periodic"].values > 0
    for k in range(len(labels)):
        if npw[k].size == 0:
            continue
        sel = np.flatnonzero(rows_k == k)
        om = ds["np_omega"].values[sel]
        nst = ds["np_n_stable"].values[sel]
        nor = ds["np_n_orbits"].values[sel]
        hbT = ds["np_hb_T"].values[sel]
        vT = ds["np_verify_T"].values[sel]
        vp = ds["np_verify_periodic"].values[sel]
        mu = ds["np_hb_mu"].values[sel]
        pr = ds["np_protocols"].values[sel]
        groups = np.split(np.sort(npw[k]), np.flatnonzero(
            np.diff(np.searchsorted(w, np.sort(npw[k]))) > 1) + 1)
        win = ", ".join(f"{g[0]:.3f}-{g[-1]:.3f}" if g.size > 1 else f"{g[0]:.3f}"
                        for g in groups)
        protos_here = sorted({p for s in pr for p in str(s).split(",") if p})
        head = (f"{labels[k]}: {npw[k].size} non-periodic point(s) at Ω {win} ("
                + ", ".join(_PROTO_WORDS.get(p, p) for p in protos_here) + ")")
        if str(ds["hb_status"].values[k]) == "not computed":
            texts.append(head + ": HB not computed")
            continue
        none_w, co, weak, bad, unc = [], [], [], [], []
        for r in range(sel.size):
            if nor[r] <= 0:
                unc.append(om[r])
            elif nst[r] == 0:
                none_w.append(om[r])
            else:
                i = int(np.argmin(np.abs(w - om[r])))
                reached = [p for a, p in enumerate(protos) if periodic[a, k, i]
                           and np.nanmax(np.abs(T_all[a, k, i] - hbT[r])) <= VERIFY_TOL_DB * 5]
                near = bool(np.nanmax(np.abs(vT[r] - hbT[r])) <= VERIFY_TOL_DB)
                stays = bool(vp[r] == 1 and near)
                marginal = bool(not stays and near and mu[r] >= MARGINAL_MU)
                item = (f"Ω {om[r]:.3f}: stable HB orbit T = {_fmt_T(hbT[r])} "
                        f"(|mu|max {mu[r]:.4f}) coexists ({nor[r]} orbit(s) on the branch "
                        "there); time integration started on it "
                        + ("stays on it" if stays else
                           f"keeps its T ({_fmt_T(vT[r])}) but is not called periodic: "
                           f"weakly stable (|mu|max >= {MARGINAL_MU:g}), next to a "
                           "bifurcation; the non-periodic run(s) there: " + ", ".join(
                               f"{_PROTO_WORDS[p]} T {_fmt_T(T_all[a, k, i])}"
                               for a, p in enumerate(protos) if not periodic[a, k, i])
                           if marginal else
                           f"does not stay (T {_fmt_T(vT[r])}, "
                           f"{'periodic' if vp[r] == 1 else 'not periodic'})")
                        + ("; reached by " + ", ".join(_PROTO_WORDS[p] for p in reached)
                           if reached else "; reached by no protocol (each protocol's "
                           "start lies in another basin)"))
                (co if stays else weak if marginal else bad).append(item)
        n_none += len(set(none_w))
        n_coexist += len(co)
        n_weak += len(weak)
        n_bad += len(bad)
        n_uncovered += len(unc)
        ok &= not bad and not unc
        parts = [head]
        if none_w:
            parts.append(f"no stable HB orbit at {len(set(none_w))} of them")
        if co:
            parts.append("; ".join(co))
        if weak:
            parts.append("; ".join(weak))
        if bad:
            parts.append("NOT CONSISTENT: " + "; ".join(bad))
        if unc:
            parts.append(f"the HB branch does not reach Ω {', '.join(f'{v:.3f}' for v in unc)}")
        texts.append(": ".join(parts[:2]) + ("; " + "; ".join(parts[2:]) if parts[2:] else ""))
    all_missing = bool(missing) and len(missing) == len(labels)
    ours = ("; ".join(texts) if texts else
            "no non-periodic point under any protocol (" + ", ".join(
                _PROTO_WORDS[p] for p in protos) + ")")
    verdict = "not computed" if all_missing else "passed" if ok else "failed"
    return [Claim(
        id=f"fig{number:02d}.hb_nonperiodic_windows",
        kind="consistency check",
        statement="The non-periodic points of time integration (PHYSICS.md §4) lie where "
                  "the harmonic-balance branch has no stable periodic orbit; where a stable "
                  "orbit coexists, time integration started on it stays on it (it is an "
                  "attractor, and the protocol's initial state lies in another basin).",
        paper="(PHYSICS.md §4; the paper does not discuss non-periodic motion)",
        ours=ours, verdict=verdict,
        explanation=(f"{total} non-periodic point(s) over all protocols: {n_none} without a "
                     f"stable HB orbit, {n_coexist} stable orbit(s) that attract, {n_weak} "
                     f"weakly stable (|mu|max >= {MARGINAL_MU:g}: a perturbation decays by "
                     "less than 1 % per period, too slowly for the steady-state test), "
                     f"{n_bad} that do not attract, {n_uncovered} outside the branch; HB "
                     "lands on each "
                     f"non-periodic Omega exactly (at=); {HB_RANGE_NOTE}; the check run "
                     "starts from the HB orbit's state at t = 0 with the figure's solver and "
                     "settings"),
        tolerance=f"time integration from the stable HB orbit stays periodic within "
                  f"{VERIFY_TOL_DB:g} dB of its T (weakly stable orbits, |mu|max >= "
                  f"{MARGINAL_MU:g}: within {VERIFY_TOL_DB:g} dB, periodic or not)",
        fails_if="a non-periodic point where the branch has a stable orbit that time "
                 "integration started on it does not keep, or a non-periodic point the "
                 "branch does not reach",
        model=f"{model}; harmonic balance (hslds.harmonic_balance, T to {HB_TOL_DB:g} dB, "
              "Floquet stability)",
        setting="harmonic balance", protocol=ptxt.replace("protocol rest", "every protocol"),
        difference=f"{n_bad} inconsistent" if total else "")]
