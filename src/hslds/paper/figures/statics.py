"""Paper Figs. 2-5: static swing responses of the raft, the paper's reduced models beside
the full 8-isolator raft, with every statement the paper makes about them checked.

Defaults, and why:

- Angles 0 to 89 deg in 0.5 deg steps. The paper does not state its range; swing angles must
  stay inside (-90, 90) deg (beyond, the raft is upside down); the range covers the
  classification-rule angles (<= 22.5 deg) and the "large angles" the paper's claims are
  about. Fig. 4's "about 12 % and 30 %" need 97 deg (roll) and 61 deg (pitch) with the
  printed models (PHYSICS.md §2): the claims report where each is reached.
- Loads ``G = 1`` and ``10`` (Figs. 2-3) and ``G = 10`` (Figs. 4-5): the paper's.
- HSLDS ``l_hat = 0.667`` as the paper prints it (``k_lz = 0.0015``); ``2/3`` is accepted.
- Fig. 4 ``l_hat = 0.667, 0.8, 0.9, 1.0`` (the paper's). Fig. 5 ``H_z = 0, 0.5, 1``: the
  paper's values are not listed; these are the ones PHYSICS.md §3 infers for Figs. 7-13.

"paper" curves: Eq. (3) (load share 4) and Eq. (4) (load share 2) via corrected Eq. (5) and
numerically solved Eq. (6) (:mod:`hslds.paper.swing`); "full": the 8-isolator raft by
:func:`hslds.static_equilibrium` under the same Eq. (9)-(10) loads.
"""

from __future__ import annotations

import time

import numpy as np
import xarray as xr

from ...analysis.swing import check_angles
from ...plotting import style_context
from ..swing import paper_stiffness, pitching_statics, rolling_statics, swing_response
from ._base import Claim, FigureResult

__all__ = ["fig02", "fig03", "fig04", "fig05", "DEFAULT_ANGLES_DEG"]

#: default swing angles [deg]: 0 to 89 in 0.5 deg steps (see the module docstring)
DEFAULT_ANGLES_DEG = np.linspace(0.0, 89.0, 179)

CAPTIONS = {
    2: ("Dimensionless displacement responses obtained under rolling motion for the "
        "HSLDS-FRVIS (l = 0.667) and the ELS (l = 1) defined in Fig. 1 as functions of the "
        "dimensionless rolling angle rho under different dimensionless loads G: (a) G = 1; "
        "(b) G = 10."),
    3: ("Dimensionless displacement responses obtained under pitching motion for the "
        "HSLDS-FRVIS and the equivalent linear system (ELS) as functions of the dimensionless "
        "pitching angle phi for different G: (a) G = 1; (b) G = 10."),
    4: ("Dimensionless displacement responses obtained in the z direction under swing "
        "motions for the HSLDS-FRVIS and ELS as functions of rho and phi for different "
        "degrees of nonlinearity l with G = 10: (a) rolling motion; (b) pitching motion."),
    5: ("Dimensionless displacement responses obtained under rolling motion for different "
        "systems as functions of rho with G = 10 and different vibration isolator "
        "installation positions: (a) HSLDS-FRVIS (l = 0.667); (b) ELS."),
}

MODEL_LABEL = {"paper": "paper's reduced model (Eq. 3/4, load share 4/2)",
               "full": "full 8-isolator raft (hslds.static_equilibrium)"}
#: the paper's loads in Figs. 2-3
PAPER_LOADS = (1.0, 10.0)
#: Fig. 4: the paper's "about 12 % / 30 %" read to +-0.5 points (an integer percentage)
RATIO_TOL = 0.005
#: PHYSICS.md §2: angles [deg] where the printed models reach 12 % (roll) and 30 % (pitch)
RATIO_EXPECTED_ANGLE = {"roll": 97.0, "pitch": 61.0}
#: tolerance [deg] of our angle to PHYSICS.md's (stated as "near")
RATIO_ANGLE_TOL = 1.0
#: Fig. 4 "little different from l = 0.667": |z(0.9) - z(0.667)| at most this fraction of
#: |z(0.9) - z(ELS)| ("much less than the ELS")
LITTLE_DIFFERENT = 0.25
COMPONENTS = {"roll": ("x", "z", "beta"), "pitch": ("y", "z", "alpha")}
INDEX = {"x": 0, "y": 1, "z": 2, "alpha": 3, "beta": 4, "gamma": 5}
SYMBOL = {"x": "x", "y": "y", "z": "z", "alpha": r"$\alpha$", "beta": r"$\beta$"}
COLOR = {"x": "C0", "y": "C0", "z": "C1", "alpha": "C2", "beta": "C2"}
UNITS = {"x": "l_c", "y": "l_c", "z": "l_c", "alpha": "rad", "beta": "rad"}


def _angles(angles):
    a = DEFAULT_ANGLES_DEG if angles is None else np.asarray(angles, dtype=float)
    a = np.atleast_1d(a)
    check_angles("angles", a)
    if a.ndim != 1 or a.size < 3 or np.any(np.diff(a) <= 0):
        raise ValueError(f"parameter 'angles' = {a!r}: must be 1-D, ascending, >= 3 values")
    return a


def _check_loads(G):
    G = np.atleast_1d(np.asarray(G, dtype=float))
    if G.ndim != 1 or G.size == 0 or np.any(~np.isfinite(G)) or np.any(G <= 0):
        raise ValueError(f"parameter 'G' = {G!r}: every load must be finite and > 0")
    return G


def _crossings(ang, diff):
    """Angles where ``diff`` changes sign (linear interpolation), ignoring 0 deg."""
    out = []
    for k in range(ang.size - 1):
        d0, d1 = diff[k], diff[k + 1]
        if ang[k] <= 0 or d0 == 0:
            continue
        if d0 * d1 < 0:
            out.append(float(ang[k] - d0 * (ang[k + 1] - ang[k]) / (d1 - d0)))
    return out


def _fmt_angles(v):
    return ", ".join(f"{a:.1f}" for a in v) + " deg" if v else "none"


def _fmt_angle(a):
    return f"{a:.1f} deg" if np.isfinite(a) else "not reached below 179 deg"


def _provenance(**kw):
    base = {"source": "Li, Shuai & Ma, Sci. Rep. 14:8212 (2024); PHYSICS.md section 2",
            "loads": "Eq. 9-10 (exact weight direction for one angle)",
            "paper_model": "Eq. 3 (load share 4) via corrected Eq. 5 with real cube roots; "
                           "Eq. 4/6 (load share 2) by bisection to adjacent floats",
            "full_model": "8-isolator raft, hslds.static_equilibrium (trust-region Newton, "
                          "residual rtol 1e-12)",
            "angle_units": "deg (the paper's rho, phi are in rad, theta = 1 rad)"}
    base.update({k: (list(v) if isinstance(v, (tuple, np.ndarray)) else v) for k, v in kw.items()})
    return base


def _two_system_figure(number, motion, angles, G, l_hslds, H_z, D_r):
    """Figs. 2 and 3: HSLDS vs ELS for each load, paper and full models."""
    t0 = time.perf_counter()
    ang = _angles(angles)
    G = _check_loads(G)
    paper_stiffness(l_hslds)
    comps = COMPONENTS[motion]
    lat = comps[0]
    systems = (float(l_hslds), 1.0)
    models = ("paper", "full")
    arr = {c: np.zeros((2, G.size, 2, ang.size)) for c in comps}
    iters = 0
    for m, model in enumerate(models):
        for g, GG in enumerate(G):
            for s, l in enumerate(systems):
                r = swing_response(motion, ang, GG, l, H_z, D_r, model=model)
                iters += int(r.attrs.get("n_iterations", 0))
                if not np.all(r.converged):
                    raise RuntimeError(f"fig{number:02d}: {r.message}")
                for c in comps:
                    arr[c][m, g, s] = r.q[:, INDEX[c]]
    ds = xr.Dataset(
        {c: (("model", "G", "l_hat", "angle"), arr[c],
             {"units": UNITS[c], "long_name": f"static {c} displacement"}) for c in comps},
        coords={"model": list(models), "G": G, "l_hat": list(systems),
                "system": ("l_hat", ["HSLDS", "ELS"]),
                "angle": ("angle", ang, {"units": "deg",
                                         "long_name": "rolling angle rho" if motion == "roll"
                                         else "pitching angle phi"})},
        attrs=_provenance(figure=number, motion=motion, G=G, l_hslds=l_hslds, H_z=H_z, D_r=D_r,
                          full_model_iterations=iters),
    )

    # ---- claims
    claims = []
    word = "rolling" if motion == "roll" else "pitching"
    for m, model in enumerate(models):
        tag = "" if model == "paper" else ".full"
        pre = "" if model == "paper" else "[full 8-isolator raft] "
        lat_H, lat_E = arr[lat][m, :, 0], arr[lat][m, :, 1]
        full_scale = np.max(np.abs(lat_E), axis=-1, keepdims=True)
        dev = np.max(np.abs(lat_H - lat_E) / full_scale)
        with np.errstate(divide="ignore", invalid="ignore"):
            point = np.abs(lat_H - lat_E) / np.abs(lat_E)
        point[:, ang <= 0] = 0.0
        above = [float(ang[np.flatnonzero(point[g] > 0.01).max() + 1])
                 if np.any(point[g] > 0.01) and np.flatnonzero(point[g] > 0.01).max() + 1 < ang.size
                 else float("nan") for g in range(G.size)]
        claims.append(Claim(
            id=f"fig{number:02d}.{lat}_hslds_equals_els{tag}",
            statement=pre + f"the responses of the HSLDS-FRVIS and ELS are nearly equivalent in "
                            f"the {lat} direction under {word}",
            paper="nearly equivalent (read as: within 1 % of the plotted range)",
            ours=f"largest |{lat}_HSLDS - {lat}_ELS| = {100 * dev:.2f} % of the largest |{lat}_ELS|"
                 f"; pointwise within 1 % above "
                 + ", ".join(f"{a:.1f} deg (G={g:g})" for a, g in zip(above, G, strict=True)),
            verdict="reproduced" if dev <= 0.01 else "not reproduced",
            explanation=(f"{lat} = n F / k_l + a_z * rotation: only the small a_z coupling sees "
                         "the z nonlinearity. Pointwise the relative gap is large at small "
                         "angles, where the soft QZS rotation is large and the lateral response "
                         "small; tolerance 1 % of the full scale."),
            protocol=f"angles {ang[0]:g}-{ang[-1]:g} deg, {ang.size} points",
        ))
        for g, GG in enumerate(G):
            dz = arr["z"][m, g, 0] - arr["z"][m, g, 1]
            cr = _crossings(ang, dz)
            end_ratio = arr["z"][m, g, 0, -1] / arr["z"][m, g, 1, -1]
            # the paper's loads are G = 1 and 10; others get the claim of the nearer
            # regime, labelled as an extrapolation
            extra = "" if GG in PAPER_LOADS else (
                f"[extrapolated (not the paper's parameters): G = {GG:g}, the paper's loads "
                "are 1 and 10] ")
            xid = "" if GG in PAPER_LOADS else ".extrapolated"
            if GG >= 5:
                below_from = cr[-1] if cr else (ang[1] if dz[-1] < 0 else float("nan"))
                ok = dz[-1] < 0 and np.isfinite(below_from)
                # gap growing beyond the last crossing
                tail = ang >= (below_from if np.isfinite(below_from) else ang[-1])
                grows = bool(np.all(np.diff(-dz[tail]) >= -1e-12)) if tail.sum() > 1 else False
                # the reduced model's crossing: the expectation for the full raft's
                dz0 = arr["z"][0, g, 0] - arr["z"][0, g, 1]
                cr0 = _crossings(ang, dz0)
                paper_from = cr0[-1] if cr0 else float("nan")
                if ok and grows and below_from < 30:
                    verdict = "reproduced"
                elif (ok and grows and model == "full" and np.isfinite(paper_from)
                      and below_from > paper_from):
                    verdict = "differs"
                else:
                    verdict = "not reproduced"
                claims.append(Claim(
                    id=f"fig{number:02d}.z_hslds_below_els_G{GG:g}{tag}{xid}",
                    statement=pre + extra + f"G = {GG:g}: the z response of the HSLDS-FRVIS is nearly "
                                    "always less than or equal to that of the ELS, and the gap "
                                    "grows with the angle",
                    paper="z_HSLDS <= z_ELS (nearly always), gap increasing",
                    ours=f"z_HSLDS < z_ELS above {below_from:.1f} deg (sign changes at "
                         f"{_fmt_angles(cr)}); gap {'grows monotonically' if grows else 'not monotone'}"
                         f" beyond; z_HSLDS/z_ELS = {end_ratio:.3f} at {ang[-1]:g} deg",
                    verdict=verdict,
                    explanation="reproduced if z_HSLDS < z_ELS beyond an angle below 30 deg with "
                                "a growing gap; differs (full raft only) if it holds beyond a "
                                "larger angle than the reduced model's crossing "
                                f"({_fmt_angles([paper_from])}): the full raft carries a "
                                "quarter (roll) or half (pitch) of the reduced model's isolator "
                                "load, so its crossing lies at larger angles (PHYSICS.md "
                                "section 2)",
                    protocol=f"sign of z_HSLDS - z_ELS on the {ang.size}-point grid",
                ))
            else:
                if motion == "roll":
                    ok = bool(cr) and dz[-1] < 0 and len(cr) == 1
                    claims.append(Claim(
                        id=f"fig{number:02d}.z_G{GG:g}{tag}{xid}",
                        statement=pre + extra + f"G = {GG:g}: the z response of the HSLDS-FRVIS is "
                                        "generally greater than that of the ELS, and less only "
                                        "at relatively large angles",
                        paper="z_HSLDS > z_ELS except at large rho",
                        ours=f"z_HSLDS > z_ELS up to {_fmt_angles(cr)}, below beyond",
                        verdict="reproduced" if ok else "not reproduced",
                        explanation="one sign change from above to below within the range",
                        protocol=f"sign of z_HSLDS - z_ELS on the {ang.size}-point grid",
                    ))
                else:
                    always = bool(np.all(dz[ang > 0] > 0))
                    # "differs": the statement holds on a shorter range, [0, first crossing)
                    # (the paper's range is not stated, PHYSICS.md section 2)
                    shorter = bool(cr) and bool(np.all(dz[(ang > 0) & (ang < cr[0])] > 0))
                    claims.append(Claim(
                        id=f"fig{number:02d}.z_G{GG:g}{tag}{xid}",
                        statement=pre + extra + f"G = {GG:g}, pitching: the z response of the "
                                        "HSLDS-FRVIS is always greater than that of the ELS",
                        paper="z_HSLDS > z_ELS for all phi",
                        ours=("z_HSLDS > z_ELS over the whole range" if always else
                              f"z_HSLDS > z_ELS only up to {_fmt_angles(cr)}; below beyond"),
                        verdict="reproduced" if always else (
                            "differs" if shorter else "not reproduced"),
                        explanation=("the paper's angle range is not stated (PHYSICS.md "
                                     "section 2); differs if z_HSLDS > z_ELS on every angle "
                                     "before the first sign change: holds within the "
                                     f"paper's range only if it ends below {cr[0]:.1f} deg"
                                     if cr else "z_HSLDS > z_ELS at every angle > 0"),
                        protocol=f"sign of z_HSLDS - z_ELS on the {ang.size}-point grid",
                    ))

    # ---- figure
    from matplotlib.figure import Figure

    with style_context():
        fig = Figure(figsize=(7.6, 6.4), layout="constrained")
        axes = fig.subplots(2, G.size, squeeze=False)
        for m, model in enumerate(models):
            for g, GG in enumerate(G):
                ax = axes[m, g]
                for c in comps:
                    for s, ls in ((0, "-"), (1, "--")):
                        ax.plot(ang, arr[c][m, g, s], color=COLOR[c], ls=ls,
                                label=f"{SYMBOL[c]}, " + (f"HSLDS l={systems[0]:g}" if s == 0
                                                          else "ELS l=1"))
                panel = "abcdefgh"[m * G.size + g]
                ax.set_title(f"({panel}) G = {GG:g}, "
                             + ("paper's reduced model" if model == "paper" else "full 8-isolator raft"))
                ax.set_xlabel(("rolling angle " + r"$\rho$" if motion == "roll"
                               else "pitching angle " + r"$\varphi$") + " [deg]")
                ax.set_ylabel(f"{comps[0]}, z [l_c];  {SYMBOL[comps[2]]} [rad]")
                if m == 0 and g == 0:
                    ax.legend(fontsize=7, ncol=1)
        fig.suptitle(f"Fig. {number}: static {word} response, HSLDS (solid) vs ELS (dashed)",
                     fontsize=10)
    return FigureResult(
        number=number, title=f"Static {word} response of HSLDS and ELS rafts",
        caption=CAPTIONS[number], figure=fig, data=ds, claims=claims,
        metadata={"parameters": {"angles_deg": [float(ang[0]), float(ang[-1]), int(ang.size)],
                                 "G": G.tolist(), "l_hslds": l_hslds, "H_z": H_z, "D_r": D_r},
                  "models": MODEL_LABEL},
        elapsed_s=time.perf_counter() - t0,
    )


def fig02(angles=None, G=(1.0, 10.0), l_hslds=0.667, H_z=1.0, D_r=0.5) -> FigureResult:
    """Paper Fig. 2: rolling response (x, z, beta) of HSLDS and ELS for each load G.

    Parameters
    ----------
    angles : array_like, optional
        Rolling angles [deg], ascending, inside (-90, 90); default 0-89 deg, 0.5 deg steps.
    G : sequence of float
        Dimensionless loads (paper: 1 and 10).
    l_hslds : float
        Compression factor of the HSLDS system (paper: 0.667).
    H_z, D_r : float
        Table 1 layout.

    Notes
    -----
    Paper Eq. (3), (5), (7), (9); PHYSICS.md §2 (load share 4, corrected Eq. 5). The full
    8-isolator raft under the same loads is drawn in the second row.
    """
    return _two_system_figure(2, "roll", angles, G, l_hslds, H_z, D_r)


def fig03(angles=None, G=(1.0, 10.0), l_hslds=0.667, H_z=1.0, D_r=0.5) -> FigureResult:
    """Paper Fig. 3: pitching response (y, z, alpha) of HSLDS and ELS for each load G.

    Notes
    -----
    Paper Eq. (4), (6), (8), (10); PHYSICS.md §2 (load share 2). Parameters as
    :func:`fig02`.
    """
    return _two_system_figure(3, "pitch", angles, G, l_hslds, H_z, D_r)


def _ratio_angle(motion, target, l_hat, G, H_z, D_r, load_share):
    """Angle [deg] in (0, 180) where z(l_hat)/z(ELS) equals ``target`` (reduced-model
    formulas continued past 90 deg, where the angle is no longer physical)."""
    from scipy.optimize import brentq

    def ratio(deg):
        r = np.deg2rad(np.asarray(deg, dtype=float))
        lat, fz = G * np.sin(r), G * (1 - np.cos(r))
        if motion == "roll":
            zh = rolling_statics(lat, fz, l_hat, H_z, load_share=load_share)[1]
            ze = rolling_statics(lat, fz, 1.0, H_z, load_share=load_share)[1]
        else:
            zh = pitching_statics(lat, fz, l_hat, H_z, D_r, load_share=load_share)[1]
            ze = pitching_statics(lat, fz, 1.0, H_z, D_r, load_share=load_share)[1]
        return zh / ze - target

    grid = np.linspace(1.0, 179.0, 179)
    vals = ratio(grid)
    k = np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))
    if k.size == 0:
        return float("nan")
    return float(brentq(lambda d: float(ratio(d)), grid[k[0]], grid[k[0] + 1], xtol=1e-10))


def fig04(angles=None, G=10.0, l_hats=(0.667, 0.8, 0.9, 1.0), H_z=1.0, D_r=0.5,
          l_compare=0.9) -> FigureResult:
    """Paper Fig. 4: z response under roll and pitch for several compression factors.

    Parameters
    ----------
    angles : array_like, optional
        Swing angles [deg]; default 0-89 deg.
    G : float
        Dimensionless load (paper: 10).
    l_hats : sequence of float
        Compression factors in [2/3, 1] (paper: 0.667, 0.8, 0.9, 1.0); must contain 1.0.
    l_compare : float
        The system of the paper's "about 12 % and 30 %" sentence (0.9).

    Notes
    -----
    The ratio curves ``z(l) / z(ELS)`` are reported for both models; PHYSICS.md §2: with
    the printed models the roll ratio for l = 0.9 reaches 12 % near 97 deg and the pitch
    ratio 30 % near 61 deg, so the two numbers cannot both hold at the end of one angle
    range. Beyond 90 deg the angle is not physical: the crossing is computed by continuing
    the reduced-model formulas, and said so.
    """
    t0 = time.perf_counter()
    ang = _angles(angles)
    G = float(_check_loads(G)[0])
    l_hats = tuple(float(v) for v in l_hats)
    for v in l_hats:
        paper_stiffness(v)
    if 1.0 not in l_hats:
        raise ValueError(f"parameter 'l_hats' = {l_hats!r}: must contain the ELS, 1.0")
    if l_compare not in l_hats:
        raise ValueError(f"parameter 'l_compare' = {l_compare!r}: must be one of l_hats")
    models = ("paper", "full")
    motions = ("roll", "pitch")
    z = np.zeros((2, 2, len(l_hats), ang.size))
    for m, model in enumerate(models):
        for k, motion in enumerate(motions):
            for j, l in enumerate(l_hats):
                r = swing_response(motion, ang, G, l, H_z, D_r, model=model)
                if not np.all(r.converged):
                    raise RuntimeError(f"fig04: {r.message}")
                z[m, k, j] = r.q[:, 2]
    j_els = l_hats.index(1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = z / z[:, :, j_els : j_els + 1, :]
    ratio[..., ang == 0] = np.nan  # 0/0 at rest: undefined, not a number to plot
    targets = {"roll": 0.12, "pitch": 0.30}
    share = {"paper": {"roll": 4.0, "pitch": 2.0}, "full": {"roll": 1.0, "pitch": 1.0}}
    reach = {(model, motion): _ratio_angle(motion, targets[motion], l_compare, G, H_z, D_r,
                                           share[model][motion])
             for model in models for motion in motions}
    jc = l_hats.index(l_compare)
    end = {(model, motion): float(ratio[m, k, jc, -1])
           for m, model in enumerate(models) for k, motion in enumerate(motions)}
    ds = xr.Dataset(
        {"z": (("model", "motion", "l_hat", "angle"), z,
               {"units": "l_c", "long_name": "static z displacement"}),
         "ratio_to_els": (("model", "motion", "l_hat", "angle"), ratio,
                          {"units": "1", "long_name": "z(l_hat) / z(ELS); NaN at 0 deg (0/0)"})},
        coords={"model": list(models), "motion": list(motions), "l_hat": list(l_hats),
                "angle": ("angle", ang, {"units": "deg"})},
        attrs=_provenance(figure=4, G=G, l_hats=l_hats, H_z=H_z, D_r=D_r,
                          **{f"angle_ratio_{targets[mo]:.2f}_{mo}_{md}_deg": reach[(md, mo)]
                             for md in models for mo in motions}),
    )
    def fmt(a):
        return f"{a:.1f} deg" + (" (beyond 90 deg: not a physical angle)" if a >= 90 else "")

    claims = []
    for model in models:
        tag = "" if model == "paper" else ".full"
        pre = "" if model == "paper" else "[full 8-isolator raft] "
        for motion in motions:
            tgt = targets[motion]
            a = reach[(model, motion)]
            e = end[(model, motion)]
            expected = RATIO_EXPECTED_ANGLE[motion] if model == "paper" else None
            if np.isfinite(e) and abs(e - tgt) <= RATIO_TOL:
                verdict = "reproduced"
                note = (f"{100 * e:.1f} % at {ang[-1]:g} deg is within {100 * RATIO_TOL:g} "
                        "points of the paper's")
            elif (expected is not None and np.isfinite(a)
                  and abs(a - expected) <= RATIO_ANGLE_TOL):
                verdict = "differs"
                note = (f"off the paper's by more than {100 * RATIO_TOL:g} points at "
                        f"{ang[-1]:g} deg; the angle where {100 * tgt:.0f} % is reached, "
                        f"{a:.1f} deg, agrees within {RATIO_ANGLE_TOL:g} deg with PHYSICS.md "
                        f"section 2 (near {expected:g} deg): the roll ratio reaches 12 % at "
                        f"{reach[(model, 'roll')]:.1f} deg, the pitch ratio 30 % at "
                        f"{reach[(model, 'pitch')]:.1f} deg, so no single angle range gives "
                        "both")
            else:
                verdict = "not reproduced"
                note = (f"off the paper's by more than {100 * RATIO_TOL:g} points at "
                        f"{ang[-1]:g} deg, and "
                        + (f"the {100 * tgt:.0f} % angle ({_fmt_angle(a)}) is more than "
                           f"{RATIO_ANGLE_TOL:g} deg from PHYSICS.md section 2's "
                           f"{expected:g} deg" if expected is not None else
                           "PHYSICS.md gives no expectation for the full 8-isolator raft"))
            claims.append(Claim(
                id=f"fig04.{motion}_ratio_{int(round(100 * tgt))}pct{tag}",
                statement=pre + f"the z response for l = {l_compare:g} at the maximum "
                                f"{'rolling' if motion == 'roll' else 'pitching'} angle is about "
                                f"{100 * tgt:.0f} % of the linear system's",
                paper=f"about {100 * tgt:.0f} %",
                ours=(f"{100 * tgt:.0f} % reached at {fmt(a)}; {100 * e:.1f} % at {ang[-1]:g} deg"
                      if np.isfinite(a) else f"never reaches {100 * tgt:.0f} % below 179 deg; "
                      f"{100 * e:.1f} % at {ang[-1]:g} deg"),
                verdict=verdict,
                explanation="the paper's angle range is not stated; " + note,
                protocol="Brent root of z(l)/z(ELS) - target in angle, reduced-model closed "
                         "forms with the model's load share",
                difference=f"{100 * (e - tgt):+.1f} points at {ang[-1]:g} deg",
            ))
        m = models.index(model)
        jq = l_hats.index(min(l_hats))
        r09 = ratio[m, :, jc, -1]
        r_q = ratio[m, :, jq, -1]
        gap_q = np.abs(r09 - r_q)       # to the minimum (l = min(l_hats)), in z_ELS units
        gap_e = np.abs(1.0 - r09)       # to the ELS
        finite = bool(np.all(np.isfinite(gap_q)) and np.all(np.isfinite(gap_e)))
        much_less = finite and bool(np.all(r09 < 0.5))
        little = finite and bool(np.all(gap_q <= LITTLE_DIFFERENT * gap_e))
        claims.append(Claim(
            id=f"fig04.slight_nonlinearity{tag}",
            statement=pre + f"the response for l = {l_compare:g} is little different from the "
                            f"minimum at l = {min(l_hats):g} and much less than that of the ELS",
            paper=f"z({l_compare:g}) close to z({min(l_hats):g}), much less than z(ELS)",
            ours=(f"at {ang[-1]:g} deg z/z_ELS = " + ", ".join(
                f"{mo} {100 * r09[k]:.1f} % (l={l_compare:g}) vs "
                f"{100 * r_q[k]:.1f} % (l={min(l_hats):g})" for k, mo in enumerate(motions))
                + "; |z(l) - z(l_min)| / |z(l) - z_ELS| = " + ", ".join(
                f"{mo} {gap_q[k] / gap_e[k]:.2f}" for k, mo in enumerate(motions))),
            verdict="reproduced" if (much_less and little) else "not reproduced",
            explanation=(f"at the largest angle, both motions: much less than the ELS if "
                         f"z(l={l_compare:g}) < 50 % of z(ELS); little different from "
                         f"l = {min(l_hats):g} if |z({l_compare:g}) - z({min(l_hats):g})| <= "
                         f"{LITTLE_DIFFERENT:g} |z({l_compare:g}) - z(ELS)|; "
                         + ("both hold" if much_less and little else
                            ("'much less' fails; " if not much_less else "")
                            + ("'little different' fails" if not little else ""))),
            protocol=f"{ang.size}-point grid",
        ))

    from matplotlib.figure import Figure

    with style_context():
        fig = Figure(figsize=(7.6, 8.6), layout="constrained")
        axes = fig.subplots(3, 2)
        for k, motion in enumerate(motions):
            sym = r"$\rho$" if motion == "roll" else r"$\varphi$"
            for m, model in enumerate(models):
                ax = axes[m, k]
                for j, l in enumerate(l_hats):
                    ax.plot(ang, z[m, k, j], color=f"C{j}", label=f"l = {l:g}")
                ax.set_title(f"({'abcdef'[2 * m + k]}) {motion}, "
                             + ("paper's reduced model" if model == "paper"
                                else "full 8-isolator raft"))
                ax.set_xlabel(f"{'rolling' if motion == 'roll' else 'pitching'} angle {sym} [deg]")
                ax.set_ylabel("z [l_c]")
                ax.legend(fontsize=7)
            ax = axes[2, k]
            for j, l in enumerate(l_hats):
                if l == 1.0:
                    continue
                ax.plot(ang, 100 * ratio[0, k, j], color=f"C{j}", label=f"l = {l:g}, paper")
                ax.plot(ang, 100 * ratio[1, k, j], color=f"C{j}", ls="--", label=f"l = {l:g}, full")
            tgt = 100 * targets[motion]
            ax.axhline(tgt, color="k", lw=0.7, ls=":")
            a = reach[("paper", motion)]
            note = (f"dotted: {tgt:.0f} % (paper); l={l_compare:g} at {a:.1f} deg"
                    + (" (> 90)" if a >= 90 else ""))
            ax.text(0.98, 0.97, note, transform=ax.transAxes, ha="right", va="top", fontsize=7)
            if a < ang[-1]:
                ax.plot([a], [tgt], "ko", ms=4)
            ax.set_ylim(0, 210)
            ax.set_title(f"({'ef'[k]}) {motion}: z(l) / z(ELS)")
            ax.set_xlabel(f"{'rolling' if motion == 'roll' else 'pitching'} angle {sym} [deg]")
            ax.set_ylabel("ratio to ELS [%]")
            # beyond 30 deg every ratio is below ~110 %: the legend sits above the curves
            ax.legend(fontsize=6, ncol=2, loc="upper right", bbox_to_anchor=(1.0, 0.92))
        fig.suptitle(f"Fig. 4: z response for several compression factors, G = {G:g}",
                     fontsize=10)
    return FigureResult(
        number=4, title="Static z response under roll and pitch for several l_hat",
        caption=CAPTIONS[4], figure=fig, data=ds, claims=claims,
        metadata={"parameters": {"angles_deg": [float(ang[0]), float(ang[-1]), int(ang.size)],
                                 "G": G, "l_hats": list(l_hats), "H_z": H_z, "D_r": D_r,
                                 "l_compare": l_compare},
                  "ratio_target_angles_deg": {f"{md}/{mo}": reach[(md, mo)]
                                              for md in models for mo in motions},
                  "models": MODEL_LABEL},
        elapsed_s=time.perf_counter() - t0,
    )


def fig05(angles=None, G=10.0, H_z=(0.0, 0.5, 1.0), l_hslds=0.667, D_r=0.5) -> FigureResult:
    """Paper Fig. 5: rolling response (x, z) for several installation heights H_z.

    Parameters
    ----------
    angles : array_like, optional
        Rolling angles [deg]; default 0-89 deg.
    G : float
        Dimensionless load (paper: 10).
    H_z : sequence of float
        Installation height ratios (not listed in the paper; default 0, 0.5, 1 as PHYSICS.md
        §3 infers for the dynamic figures); must contain 0.
    l_hslds : float
        HSLDS compression factor (0.667).

    Notes
    -----
    Paper Eq. (5), (7), (9). ELS: ``z = 4 F_z`` whatever ``H_z``, ``x = 4 F_x (1 + a_z^2)``
    (Eq. 7), smallest at ``H_z = 0``. A third column shows ``x(H_z) - x(0)``, the effect the
    x curves are too close to show.
    """
    t0 = time.perf_counter()
    ang = _angles(angles)
    G = float(_check_loads(G)[0])
    H = tuple(float(v) for v in H_z)
    for v in H:
        if not np.isfinite(v) or v < 0:
            raise ValueError(f"parameter 'H_z' contains {v!r}: every value must be >= 0")
    if 0.0 not in H:
        raise ValueError(f"parameter 'H_z' = {H!r}: must contain 0 (the claimed optimum)")
    paper_stiffness(l_hslds)
    models = ("paper", "full")
    systems = (float(l_hslds), 1.0)
    x = np.zeros((2, 2, len(H), ang.size))
    zz = np.zeros_like(x)
    for m, model in enumerate(models):
        for s, l in enumerate(systems):
            for h, hz in enumerate(H):
                r = swing_response("roll", ang, G, l, hz, D_r, model=model)
                if not np.all(r.converged):
                    raise RuntimeError(f"fig05: {r.message}")
                x[m, s, h] = r.q[:, 0]
                zz[m, s, h] = r.q[:, 2]
    ds = xr.Dataset(
        {"x": (("model", "l_hat", "H_z", "angle"), x, {"units": "l_c"}),
         "z": (("model", "l_hat", "H_z", "angle"), zz, {"units": "l_c"})},
        coords={"model": list(models), "l_hat": list(systems),
                "system": ("l_hat", ["HSLDS", "ELS"]), "H_z": list(H),
                "angle": ("angle", ang, {"units": "deg"})},
        attrs=_provenance(figure=5, G=G, H_z=H, l_hslds=l_hslds, D_r=D_r),
    )
    h0 = H.index(0.0)
    claims = []
    big_from = 0.5 * float(ang[-1])  # "large angles": the upper half of the range
    big = ang >= big_from
    for m, model in enumerate(models):
        tag = "" if model == "paper" else ".full"
        pre = "" if model == "paper" else "[full 8-isolator raft] "
        zE = zz[m, 1]
        dz = float(np.max(np.abs(zE - zE[h0])) / np.max(np.abs(zE)))
        claims.append(Claim(
            id=f"fig05.hz_no_effect_els_z{tag}",
            statement=pre + "H_z has no effect on the z response of the ELS",
            paper="no effect", ours=f"largest change {dz:.1e} of the full scale",
            verdict="reproduced" if dz <= 1e-12 else "not reproduced",
            explanation="z_ELS = n F_z (Eq. 7) does not contain a_z; tolerance 1e-12 (round-off)",
            protocol=f"H_z = {', '.join(f'{v:g}' for v in H)}",
        ))
        xE = x[m, 1]
        amin = np.argmin(xE[:, ang > 0], axis=0)
        ok = bool(np.all(amin == h0))
        claims.append(Claim(
            id=f"fig05.hz0_minimises_els_x{tag}",
            statement=pre + "H_z = 0 produces the minimum x response of the ELS",
            paper="minimum at H_z = 0",
            ours=("H_z = 0 gives the smallest x at every angle > 0" if ok else
                  "H_z = 0 is not the minimum at every angle"),
            verdict="reproduced" if ok else "not reproduced",
            explanation="x_ELS = n F_x (1 + a_z^2 / a_x^2) (Eq. 7) grows with a_z^2",
            protocol=f"H_z = {', '.join(f'{v:g}' for v in H)}, {ang.size} angles",
        ))
        spread_H = float(np.max(np.ptp(x[m, 0][:, big], axis=0) / np.max(np.abs(x[m, 0]))))
        spread_E = float(np.max(np.ptp(x[m, 1][:, big], axis=0) / np.max(np.abs(x[m, 1]))))
        zspread_H = float(np.max(np.ptp(zz[m, 0], axis=0)) / np.max(np.abs(zz[m, 0])))
        zspread_E = float(np.max(np.ptp(zz[m, 1], axis=0)) / np.max(np.abs(zz[m, 1])))
        x_holds = spread_H < spread_E
        if x_holds and zspread_H < 0.01:
            verdict = "reproduced"
            expl = ("holds for x at large angles and for z (HSLDS z spread < 1 % of full "
                    "scale)")
        elif x_holds and zspread_E <= 1e-12:
            verdict = "differs"
            expl = ("holds for x at large angles (the stiffened QZS rotation is small, so "
                    "a_z beta is small); not for z, as expected: the QZS split of Eq. 5 "
                    "depends on a_z F_x, while the ELS z = n F_z (Eq. 7) does not depend on "
                    f"H_z (checked: ELS z spread {zspread_E:.1e} <= 1e-12)")
        else:
            verdict = "not reproduced"
            expl = ("the HSLDS x spread over H_z is not smaller than the ELS's at large "
                    "angles" if not x_holds else
                    f"the ELS z changes with H_z ({zspread_E:.1e}), against Eq. (7)")
        expl += "; tolerance: HSLDS z spread < 1 % of full scale for 'little effect'"
        claims.append(Claim(
            id=f"fig05.hz_little_effect_hslds{tag}",
            statement=pre + "different installation positions have relatively little effect on "
                            "the displacement response of the HSLDS-FRVIS compared to the ELS",
            paper="H_z matters less for the HSLDS than for the ELS",
            ours=(f"x spread over H_z at angles >= {big_from:g} deg: HSLDS {100 * spread_H:.2f} %, ELS "
                  f"{100 * spread_E:.2f} % of full scale; z spread over H_z: HSLDS "
                  f"{100 * zspread_H:.1f} %, ELS {zspread_E:.1e} of full scale"),
            verdict=verdict,
            explanation=expl,
            protocol="spread = max over angles of (max - min over H_z) / max |response|",
        ))

    from matplotlib.figure import Figure

    with style_context():
        fig = Figure(figsize=(12.0, 6.2), layout="constrained")
        axes = fig.subplots(2, 4)
        for m, model in enumerate(models):
            mname = "paper's reduced model" if model == "paper" else "full 8-isolator raft"
            short = "paper model" if model == "paper" else "full raft"
            for s, l in enumerate(systems):
                ax = axes[m, s]
                for h, hz in enumerate(H):
                    ax.plot(ang, x[m, s, h], color=f"C{h}", label=f"x, H_z = {hz:g}")
                    ax.plot(ang, zz[m, s, h], color=f"C{h}", ls="--", label=f"z, H_z = {hz:g}")
                sname = f"HSLDS l={l:g}" if s == 0 else "ELS l=1"
                ax.set_title(f"({'abcdefgh'[4 * m + s]}) {sname}, {mname}", fontsize=9)
                ax.set_xlabel(r"rolling angle $\rho$ [deg]")
                ax.set_ylabel("x (solid), z (dashed) [l_c]")
                if s == 0 and m == 0:
                    ax.legend(fontsize=6)
            for col, (arr_, name) in enumerate(((x, "x"), (zz, "z")), start=2):
                ax = axes[m, col]
                for s in range(len(systems)):
                    for h, hz in enumerate(H):
                        if h == h0:
                            continue
                        ax.plot(ang, arr_[m, s, h] - arr_[m, s, h0], color=f"C{h}",
                                ls="-" if s == 0 else "--",
                                label=f"{'HSLDS' if s == 0 else 'ELS'}, H_z = {hz:g}")
                ax.axhline(0, color="k", lw=0.5)
                ax.set_title(f"({'abcdefgh'[4 * m + col]}) {name}(H_z) - {name}(0), {short}",
                             fontsize=9)
                ax.set_xlabel(r"rolling angle $\rho$ [deg]")
                ax.set_ylabel(f"{name} difference [l_c]")
                ax.legend(fontsize=6)
        fig.suptitle(f"Fig. 5: rolling response for several installation heights, G = {G:g}",
                     fontsize=10)
    return FigureResult(
        number=5, title="Static rolling response for several installation heights H_z",
        caption=CAPTIONS[5], figure=fig, data=ds, claims=claims,
        metadata={"parameters": {"angles_deg": [float(ang[0]), float(ang[-1]), int(ang.size)],
                                 "G": G, "H_z": list(H), "l_hslds": l_hslds, "D_r": D_r},
                  "models": MODEL_LABEL},
        elapsed_s=time.perf_counter() - t0,
    )
