"""Pseudo-arclength continuation of harmonic-balance orbits, with stability and bifurcations.

One engine continues a branch in a scalar ``p``: the excitation frequency Omega, or any
parameter of the system or the excitation (a :class:`Family` builds the balance
equations at each value). Per accepted point it

1. corrects the predictor ``y + s t`` on the hyperplane normal to the tangent (Keller's
   pseudo-arclength), so that folds (turning points) pass without special treatment;
2. checks the number of harmonics: the point is re-solved with more harmonics and the
   transmissibility compared, more harmonics added until T changes by less than the
   tolerance (0.01 dB by default), fewer used again where they are not needed;
3. computes the Floquet exponents by Hill's method (:mod:`.hill`);
4. locates every change of the tangent's direction in p (fold) and of the number of
   unstable exponents (fold, period doubling, Neimark-Sacker, branch point) between
   the previous and the new point by a bracketing secant iteration on the branch;
5. lands exactly on every requested value of p (``at``) the branch crosses.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from .balance import HarmonicBasis, HarmonicProblem, n_samples_for, resize
from .hill import hill_exponents

__all__ = ["Family", "OmegaFamily", "ParameterFamily", "BranchPoint", "Bifurcation",
           "ContinuationSettings", "continue_branch", "solve_fixed"]


# ====================================================================== families
class Family:
    """Balance equations as a function of the continuation variable ``p``."""

    name = "p"

    def omega(self, p: float) -> float:  # pragma: no cover - interface
        raise NotImplementedError

    def problem(self, p: float) -> HarmonicProblem:  # pragma: no cover - interface
        raise NotImplementedError

    def residual(self, Z, p, basis):
        return self.problem(p).residual(Z, self.omega(p), basis)

    def residual_jacobian(self, Z, p, basis):
        """R (2H+1, 6), dR/dZ (n, n), dR/dp (n,)."""
        raise NotImplementedError  # pragma: no cover - interface

    def bordered_into(self, Z, p, basis, A):
        """R (2H+1, 6) and whether all is finite; ``A[:n, :n] = dR/dZ``, ``A[:n, n] =
        dR/dp`` written into A (the bordered matrix of the corrector)."""
        n = 6 * basis.size
        R, J, dR = self.residual_jacobian(Z, p, basis)
        A[:n, :n] = J
        A[:n, n] = dR
        return R, bool(np.all(np.isfinite(A[:n])))


class OmegaFamily(Family):
    """Continuation in the excitation frequency: ``p = Omega``."""

    name = "omega"

    def __init__(self, problem: HarmonicProblem):
        self._problem = problem

    def omega(self, p):
        return p

    def problem(self, p):
        return self._problem

    def residual_jacobian(self, Z, p, basis):
        return self._problem.residual_jacobian(Z, p, basis)

    def bordered_into(self, Z, p, basis, A):
        return self._problem.bordered_into(Z, p, basis, A)


class ParameterFamily(Family):
    """Continuation in a parameter at fixed Omega; ``make(p)`` builds the equations.

    ``dR/dp`` is a central difference of the residual (the parameter may enter the
    system anywhere: geometry, stiffness, damping, excitation).
    """

    def __init__(self, make, omega: float, name: str = "parameter", exact_dp=None):
        self._make = make
        self._omega = float(omega)
        self.name = name
        self._cache = {}
        self._exact_dp = exact_dp

    def omega(self, p):
        return self._omega

    def problem(self, p):
        key = float(p)
        pr = self._cache.get(key)
        if pr is None:
            if len(self._cache) > 8:
                self._cache.clear()
            pr = self._cache[key] = self._make(key)
        return pr

    def residual_jacobian(self, Z, p, basis):
        R, J, _ = self.problem(p).residual_jacobian(Z, self._omega, basis)
        if self._exact_dp is not None:
            dR = self._exact_dp(self, Z, p, basis)
        else:
            h = 1e-6 * max(1.0, abs(p))
            dR = ((self.residual(Z, p + h, basis) - self.residual(Z, p - h, basis))
                  / (2 * h)).reshape(-1)
        return R, J, dR

    def bordered_into(self, Z, p, basis, A):
        n = 6 * basis.size
        R, ok = self.problem(p).bordered_into(Z, self._omega, basis, A)
        if self._exact_dp is not None:
            A[:n, n] = self._exact_dp(self, Z, p, basis)
        else:
            h = 1e-6 * max(1.0, abs(p))
            A[:n, n] = ((self.residual(Z, p + h, basis) - self.residual(Z, p - h, basis))
                        / (2 * h)).reshape(-1)
        return R, ok and bool(np.all(np.isfinite(A[:n, n])))


def _lu_factor(A):
    """LU of the Fortran-ordered square A in place (LAPACK getrf, no wrapper checks):
    ``((lu, piv), ok)``, ok False for an exactly singular or non-finite factor."""
    lu, piv, info = _GETRF(A, overwrite_a=True)
    d = np.diagonal(lu)
    return (lu, piv), bool(info == 0 and np.all(np.isfinite(d)))


def _lu_solve(lu_piv, b):
    """Solution of ``A x = b`` from :func:`_lu_factor`'s factors (LAPACK getrs)."""
    x, _ = _GETRS(lu_piv[0], lu_piv[1], b)
    return x


_GETRF, _GETRS = scipy.linalg.lapack.get_lapack_funcs(("getrf", "getrs"),
                                                       (np.empty((1, 1)),))


# ====================================================================== records
@dataclass
class BranchPoint:
    """One solution on the branch (the reported one: the finer of the two expansions)."""

    p: float
    omega: float
    Z: np.ndarray  # (2H+1, 6)
    H: int
    db: np.ndarray  # (3,)
    harmonics_error_db: float
    exponents: np.ndarray | None
    multipliers: np.ndarray | None
    n_unstable: int
    max_real: float
    hill_edge: float
    iterations: int
    kind: str = "continuation"  # start, continuation, at, end, or a bifurcation kind
    tangent_p: float = math.nan
    arclength: float = math.nan

    @property
    def stable(self) -> bool:
        return self.exponents is not None and self.n_unstable == 0


@dataclass
class Bifurcation:
    """A located bifurcation of the branch.

    Attributes
    ----------
    kind : str
        ``"fold"`` (turning point, a real multiplier +1), ``"period-doubling"``
        (multiplier -1), ``"neimark-sacker"`` (a complex pair crosses the unit circle)
        or ``"branch point"`` (a real multiplier +1 that is not a turning point, e.g. a
        symmetry-breaking pitchfork).
    omega : float
        Excitation frequency of the bifurcation.
    parameter : float
        Value of the continuation variable (equals ``omega`` for a frequency sweep).
    index : int
        Index of the bifurcation's point in the branch.
    multiplier : complex
        The critical Floquet multiplier at the located point (NaN for a fold found on a
        branch without stability analysis).
    residual : float
        ``|test function|`` at the located point (tangent's p-component for folds, the
        critical exponent's real part otherwise): how well it was located.
    stable_before, stable_after : bool
        Stability of the branch on either side, in the branch's direction.
    """

    kind: str
    omega: float
    parameter: float
    index: int
    multiplier: complex
    residual: float
    stable_before: bool
    stable_after: bool
    db: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))

    def __repr__(self):
        return (f"Bifurcation({self.kind!r}, omega={self.omega:.6g}"
                + (f", parameter={self.parameter:.6g}" if self.parameter != self.omega else "")
                + ")")


@dataclass
class ContinuationSettings:
    """Numerical settings of :func:`continue_branch` (defaults suit the paper's raft)."""

    harmonics: int | str = "auto"
    tol_db: float = 0.01
    min_harmonics: int = 1
    max_harmonics: int = 60
    start_harmonics: int = 3
    newton_tol: float = 1e-10
    newton_max_iter: int = 12
    #: chord iterations of the corrector (it reuses one factorisation)
    corrector_max_iter: int = 24
    #: step control: the chord iteration's first contraction ratio aimed at
    target_contraction: float = 0.12
    chord: bool = False
    #: step control without chord iterations: the Newton iterations aimed at
    target_iterations: int = 4
    #: predictor of the corrector's first iterate: "tangent" (Euler) or "quadratic"
    #: (tangent plus the curvature of the last step; the same hyperplane, so the same
    #: point, in fewer Newton iterations)
    predictor: str = "quadratic"
    #: harmonic check at fixed p where the scaled tangent's p-component is at least this
    #: (on the tangent's normal hyperplane nearer folds)
    fixed_p_min_tangent: float = 0.1
    #: step control: the tangent's turn per step aimed at, as a fraction of max_angle_deg
    #: (None: no angle target, rejections only)
    target_angle: float | None = 0.8
    max_step: float | None = None  # largest |dp| per step (default range/40)
    initial_step: float | None = None
    min_step: float = 1e-9
    max_points: int = 5000
    max_angle_deg: float = 12.0
    max_db_step: float = 1.5
    stability: bool = True
    #: "monodromy" (variational equations along the HB orbit, :mod:`.floquet`) or
    #: "hill" (Hill's method, :mod:`.hill`)
    stability_method: str = "monodromy"
    #: re-check the stability with more harmonics where a multiplier is this close to
    #: the unit circle (| |mu| - 1 |)
    stability_check_band: float = 0.05
    hill_min_harmonics: int = 4
    hill_factor: float = 2.0
    locate: bool = True
    locate_tol: float = 1e-9
    #: re-locate bifurcations with more harmonics until they move by less than this
    refine_bifurcations: bool = True
    locate_rtol: float = 2e-5
    samples_per_period: int | None = None


@dataclass
class _State:
    """Continuation state: the H-harmonic solution, its tangent and Jacobian LU."""

    Z: np.ndarray
    p: float
    H: int
    t: np.ndarray  # scaled unit tangent (n + 1,)
    iterations: int = 0
    lu: tuple | None = None  # (LU of the bordered Jacobian at this point, its last row)
    floquet: tuple | None = None  # (multipliers, exponents) of this orbit, once computed
    db: np.ndarray | None = None  # its transmissibility (3,), once computed


DEBUG = False


class _Failed(Exception):
    pass


# ====================================================================== engine
class _Engine:
    def __init__(self, family: Family, p_start: float, p_end: float,
                 settings: ContinuationSettings, at=(), progress=None, Z0=None):
        self.f = family
        self.s = settings
        self.p0, self.p1 = float(p_start), float(p_end)
        self.direction = 1.0 if self.p1 >= self.p0 else -1.0
        self.span = abs(self.p1 - self.p0)
        self.lo, self.hi = min(self.p0, self.p1), max(self.p0, self.p1)
        self.at = sorted(set(float(a) for a in at) | {self.p1})
        self.progress = progress
        self.Z0 = Z0
        self.fixed_H = settings.harmonics != "auto"
        self._bases = {}
        self.points: list[BranchPoint] = []
        self.bifurcations: list[Bifurcation] = []
        self.warnings: list[str] = []
        self.stats = {"newton_iterations": 0, "jacobians": 0, "hill_evaluations": 0, "floquet_evaluations": 0,
                      "factorizations": 0, "rejected_steps": 0, "harmonic_checks": 0, "locate_evaluations": 0}
        self.zeta = None  # amplitude scale of the arclength metric
        self.pscale = self.span if self.span > 0 else 1.0
        self.quiet_points = 0
        self.status = "converged"
        self.note = ""
        self.trace = []

    # ---------------------------------------------------------------- helpers
    def basis(self, H):
        b = self._bases.get(H)
        if b is None:
            b = self._bases[H] = HarmonicBasis(H, self.s.samples_per_period
                                               and max(self.s.samples_per_period,
                                                       n_samples_for(H)))
        return b

    def rj(self, Z, p, H):
        self.stats["jacobians"] += 1
        return self.f.residual_jacobian(Z, p, self.basis(H))

    def fnorm(self, p, H):
        F = self.f.problem(p).forcing(self.f.omega(p), H)
        return max(float(np.linalg.norm(F)), 1e-300)

    def scale_vec(self, n):
        w = np.full(n + 1, 1.0 / self.zeta)
        w[-1] = 1.0 / self.pscale
        return w

    # ---------------------------------------------------------------- Newton at fixed p
    def newton_fixed(self, Z, p, H, max_iter=None):
        """Newton on Z at fixed p; returns (Z, iterations) or raises _Failed."""
        max_iter = max_iter or self.s.newton_max_iter
        fn = self.fnorm(p, H)
        step_last = math.inf
        for it in range(1, max_iter + 1):
            R, J, _ = self.rj(Z, p, H)
            self.stats["newton_iterations"] += 1
            r = float(np.linalg.norm(R))
            if not np.isfinite(r):
                raise _Failed("non-finite residual")
            try:
                dz = np.linalg.solve(J, -R.reshape(-1))
            except np.linalg.LinAlgError:
                raise _Failed("singular Jacobian") from None
            # damped step: never let the residual grow by a large factor
            lam = 1.0
            for _ in range(8):
                Zn = Z + lam * dz.reshape(Z.shape)
                rn = float(np.linalg.norm(self.f.residual(Zn, p, self.basis(H))))
                if np.isfinite(rn) and (rn < r * (1 - 0.25 * lam) or r < 1e-12 * fn):
                    break
                lam *= 0.5
            Z = Zn
            zn = float(np.linalg.norm(Z))
            step = lam * float(np.linalg.norm(dz))
            if ((step <= self.s.newton_tol * max(zn, 1e-300) and rn <= 1e-9 * fn)
                    or rn <= 1e-13 * fn
                    or (rn <= 1e-10 * fn and step >= 0.5 * step_last)):
                return Z, it
            step_last = step
        raise _Failed(f"Newton did not converge in {max_iter} iterations")

    # ---------------------------------------------------------------- arclength corrector
    def _bordered(self, Z, p, H, row):
        """Residual and the LU of ``[[dR/dZ, dR/dp], [row]]`` at (Z, p)."""
        self.stats["jacobians"] += 1
        n = row.size - 1
        A = np.empty((n + 1, n + 1), order="F")
        R, ok = self.f.bordered_into(Z, p, self.basis(H), A)
        if not ok:
            raise _Failed("non-finite Jacobian")
        A[n] = row
        lu, ok = _lu_factor(A)
        if not ok:
            raise _Failed("singular extended Jacobian")
        self.stats["factorizations"] += 1
        return R, (lu, row)

    def corrector(self, st: _State, sigma: float, H=None, curvature=None):
        """Solve R = 0 on the hyperplane ``<row, y - (y_st + sigma t)> = 0`` (scaled).

        ``curvature`` (scaled, n + 1): the Newton iteration starts from
        ``y_st + sigma t + sigma^2 curvature`` (second-order predictor) instead of the
        tangent's point; the hyperplane, hence the solution, is the same.

        ``settings.chord``: chord iterations on the bordered Jacobian factorised at st
        (its ``lu``, whose last row, the hyperplane's normal, is st's own tangent or the
        one before it, within the step's turn), refactorised at the current iterate when
        the iteration contracts by less than half per step; otherwise Newton. Returns
        ``(Z, p, iterations, pack)``: the point, converged to the same tolerance either
        way, and the factorisation at it (Newton) or None (chord).
        ``self.last_contraction`` is the chord iteration's first contraction ratio (1
        after a refactorisation), which the step control reads.
        """
        H = st.H if H is None else H
        n = 6 * (2 * H + 1)
        w = self.scale_vec(n)
        t = st.t
        Zp = st.Z + sigma * (t[:-1] / w[:-1]).reshape(st.Z.shape)
        pp = st.p + sigma * t[-1] / w[-1]
        y_pred = np.concatenate([Zp.reshape(-1), [pp]])
        if curvature is not None and curvature.size == n + 1:
            y0 = y_pred + sigma * sigma * curvature / w
            Z, p = y0[:-1].reshape(st.Z.shape), float(y0[-1])
        else:
            Z, p = Zp.copy(), pp
        fn = self.fnorm(p, H)
        chord = self.s.chord
        if chord and st.lu is not None and st.lu[0][0].shape[0] == n + 1:
            lu, row = st.lu
            R = self.f.residual(Z, p, self.basis(H))
            stale = True
        else:
            R, (lu, row) = self._bordered(Z, p, H, t * w)
            stale = False
        d_first = None
        d_last = math.inf
        refreshes = 0
        self.last_contraction = 0.0
        for it in range(1, self.s.corrector_max_iter + 1):
            self.stats["newton_iterations"] += 1
            y = np.concatenate([Z.reshape(-1), [p]])
            rhs = -np.concatenate([R.reshape(-1), [float(np.dot(row, y - y_pred))]])
            if not np.all(np.isfinite(rhs)):
                raise _Failed("non-finite residual")
            r = float(np.linalg.norm(R))
            d = _lu_solve(lu, rhs)
            dn = float(np.linalg.norm(d * w))
            if stale and dn > 0.5 * d_last and refreshes < 3:
                # slow contraction: refactorise at the current iterate, same step
                R, (lu, row) = self._bordered(Z, p, H, row)
                refreshes += 1
                self.last_contraction = 1.0
                d = _lu_solve(lu, rhs)
                dn = float(np.linalg.norm(d * w))
            if d_first is None:
                d_first = dn
            elif it == 2 and refreshes == 0:
                self.last_contraction = dn / max(d_first, 1e-300)
            Z = Z + d[:-1].reshape(Z.shape)
            p = p + d[-1]
            done = dn <= self.s.newton_tol or (r <= 1e-10 * fn and dn >= 0.5 * d_last)
            if done and not chord:
                # the last step is below the tolerance: the point is converged when its
                # residual is, and the factorisation of the iterate it came from (within
                # newton_tol of it) serves its tangent; no Jacobian needed here
                Rn = self.f.residual(Z, p, self.basis(H))
                if np.linalg.norm(Rn) <= 1e-9 * fn:
                    return Z, p, it, (lu, row)
            if chord:
                R = self.f.residual(Z, p, self.basis(H))
                pack = None
                stale = True
            else:
                R, pack = self._bordered(Z, p, H, row)
                lu = pack[0]
            if done:
                # converged, or at the round-off floor of an ill-conditioned system (near
                # a branch point) with a residual at round-off level
                if np.linalg.norm(R) <= 1e-9 * fn:
                    return Z, p, it, pack
            d_last = dn
        raise _Failed(f"corrector did not converge in {self.s.corrector_max_iter} iterations")

    def tangent(self, Z, p, H, t_prev=None, pack=None):
        """Scaled unit tangent at (Z, p), oriented along t_prev (or towards p_end).

        Returns the tangent and the factorised bordered Jacobian ``(lu, row)`` at (Z, p)
        (row: t_prev scaled, or the p-direction at the start), which the next corrector
        reuses.
        """
        n = 6 * (2 * H + 1)
        w = self.scale_vec(n)
        if t_prev is None or t_prev.size != n + 1:
            # the p-direction as the fixing row; orientation towards p_end
            row = np.zeros(n + 1)
            row[n] = 1.0
            sign = self.direction
        else:
            row = t_prev * w
            sign = 1.0
        b = np.zeros(n + 1)
        b[n] = 1.0
        try:
            if pack is None:
                _, pack = self._bordered(Z, p, H, row)
            u = _lu_solve(pack[0], b)
            if not np.all(np.isfinite(u)):
                raise _Failed("non-finite tangent")
        except _Failed:
            # fixing row parallel to the null space: fall back on the SVD null vector
            _, J, dR = self.rj(Z, p, H)
            _, _, vt = np.linalg.svd(np.column_stack([J, dR]))
            u = vt[-1]
            pack = None
        t = u * w
        t = sign * t / np.linalg.norm(t)
        if t_prev is not None and t_prev.size == n + 1 and np.dot(t, t_prev) < 0:
            t = -t
        return t, pack

    def padded(self, st: _State, H_new: int) -> _State:
        """st with Z and tangent zero-padded (or truncated) to H_new harmonics."""
        tz = resize(st.t[:-1].reshape(st.Z.shape), H_new).reshape(-1)
        t = np.concatenate([tz, [st.t[-1]]])
        return _State(resize(st.Z, H_new), st.p, H_new, t / np.linalg.norm(t), st.iterations)

    def resolve(self, st: _State, H_new: int, fixed_p: bool = False) -> _State:
        """The state re-solved with H_new harmonics, with its tangent.

        On the hyperplane through st normal to its tangent (robust at folds, where the
        point at fixed p may not exist for the other expansion), or at fixed p.
        """
        sp = self.padded(st, H_new)
        if fixed_p:
            try:
                Z, it = self.newton_fixed(sp.Z, sp.p, H_new)
                t, lu = self.tangent(Z, sp.p, H_new, sp.t)
                return _State(Z, sp.p, H_new, t, it, lu)
            except _Failed:
                pass
        Z, p, it, pack = self.corrector(sp, 0.0)
        t, lu = self.tangent(Z, p, H_new, sp.t, pack)
        return _State(Z, p, H_new, t, it, lu)

    # ---------------------------------------------------------------- reported points
    def report(self, st: _State, kind: str, fixed_p: bool = False,
               check: bool = True, err: float | None = None) -> BranchPoint:
        """The reported point at st: T, its harmonic-truncation error, Hill exponents.

        The point is the continuation's own H-harmonic solution; T's error estimate is
        the change of T from H to H + dH harmonics (``check``). Hill's matrix is that of
        the same H-harmonic orbit, so that a fold (singular balance Jacobian) is exactly
        where a real exponent crosses zero.
        """
        p, H, Z = st.p, st.H, st.Z
        if err is None:
            err = math.nan
            if check and not self.fixed_H:
                err = self._finer(st, H + max(2, H // 4), fixed_p)
        om = self.f.omega(p)
        pr = self.f.problem(p)
        db = st.db if st.db is not None else pr.transmissibility_db(Z, om, H)
        exps = mult = None
        n_unst, max_re, edge = -1, math.nan, math.nan
        if self.s.stability and self.s.stability_method == "monodromy":
            try:
                if st.floquet is None:
                    st.floquet = pr.floquet(Z, om)
                    self.stats["floquet_evaluations"] += 1
                mult, exps = st.floquet
                n_unst = int(np.count_nonzero(np.abs(mult) > 1.0))
                max_re = float(np.max(exps.real))
                edge = 0.0
            except (np.linalg.LinAlgError, ValueError):
                exps = mult = None
        elif self.s.stability:
            # Hill's matrix with at least hill_min_harmonics harmonics (the orbit padded
            # with zeros): the perturbation needs its own sidebands even where the orbit
            # is nearly harmonic
            Hh = max(int(math.ceil(self.s.hill_factor * H)), self.s.hill_min_harmonics)
            _, J, _ = self.rj(resize(Z, Hh), p, Hh)
            try:
                hr = hill_exponents(J, pr.M, pr.C, om, self.basis(Hh))
                self.stats["hill_evaluations"] += 1
                exps, mult = hr.exponents, hr.multipliers
                n_unst, max_re = hr.n_unstable(), hr.max_real
                edge = float(np.max(hr.edge_weight))
            except (np.linalg.LinAlgError, ValueError):
                pass
        return BranchPoint(p, om, Z, H, db, err, exps, mult, n_unst, max_re, edge,
                           st.iterations, kind, float(st.t[-1]))

    def _finer(self, st: _State, H2: int, fixed_p: bool = False):
        """max |T(H2) - T(H)| [dB] of st, T(H2) from one Newton step at H2 harmonics.

        The step starts from st zero-padded to H2 harmonics. Away from folds it is taken
        at st's own p (``|dp/ds| >= fixed_p_min_tangent`` in the scaled metric), so that
        both T are at the same Omega: on the hyperplane normal to the tangent the H2
        point may sit at another p, and where T is steep in p that difference, not the
        truncation, dominated the estimate (eccentric QZS raft, Omega 0.348: 0.006 dB
        estimated for a 0.017 dB truncation error). Near a fold (where fixed p is
        singular) it is taken on the hyperplane through st normal to its tangent. The
        padded state's residual is the truncation residual, so the step's own error is
        second order in it: far below the change it estimates.
        """
        self.stats["harmonic_checks"] += 1
        sp = self.padded(st, H2)
        n = sp.Z.size
        w = self.scale_vec(n)
        d = None
        if abs(st.t[-1]) >= self.s.fixed_p_min_tangent:
            row = np.zeros(n + 1)
            row[n] = 1.0
            try:
                R, (lu, _) = self._bordered(sp.Z, sp.p, H2, row)
                d = _lu_solve(lu, -np.concatenate([R.reshape(-1), [0.0]]))
            except _Failed:
                d = None
        if d is None or not np.all(np.isfinite(d)):
            R, (lu, _) = self._bordered(sp.Z, sp.p, H2, sp.t * w)
            d = _lu_solve(lu, -np.concatenate([R.reshape(-1), [0.0]]))
        if not np.all(np.isfinite(d)):
            raise _Failed("non-finite harmonic check")
        Z2 = sp.Z + d[:-1].reshape(sp.Z.shape)
        p2 = sp.p + d[-1]
        if st.db is None:
            st.db = self.f.problem(st.p).transmissibility_db(st.Z, self.f.omega(st.p), st.H)
        d1 = st.db
        d2 = self.f.problem(p2).transmissibility_db(Z2, self.f.omega(p2), H2)
        ok = np.isfinite(d1) & np.isfinite(d2)
        err = float(np.max(np.abs(d2[ok] - d1[ok]))) if np.any(ok) else 0.0
        self._fine_estimate = (Z2, p2)
        return err

    def _stability_differs(self, st: _State) -> bool:
        """True when the orbit of the last harmonic check (H + dH) has another number
        of unstable multipliers than st: near a stability change the verdict, not only
        T, must be converged in the harmonics (monodromy only: cheap)."""
        if not (self.s.stability and self.s.stability_method == "monodromy"):
            return False
        Z2, p2 = self._fine_estimate
        try:
            if st.floquet is None:
                st.floquet = self.f.problem(st.p).floquet(st.Z, self.f.omega(st.p))
                self.stats["floquet_evaluations"] += 1
            mu1 = st.floquet[0]
            # the verdict can only change with a multiplier near the unit circle (the
            # T-converged orbits' multipliers agree with shooting to < 1 % here)
            if np.min(np.abs(np.abs(mu1) - 1.0)) > self.s.stability_check_band:
                return False
            mu2, _ = self.f.problem(p2).floquet(Z2, self.f.omega(p2))
            self.stats["floquet_evaluations"] += 1
        except (np.linalg.LinAlgError, ValueError):
            return False
        return (np.count_nonzero(np.abs(mu1) > 1.0) != np.count_nonzero(np.abs(mu2) > 1.0))

    def adapt_harmonics(self, st: _State, fixed_p: bool = False):
        """Raise H until T(H + dH) - T(H) is within tol_db; lower it where idle.

        Returns the state (possibly with another H) and T's change to H + dH [dB].
        """
        if self.fixed_H:
            return st, math.nan
        tol = self.s.tol_db
        while True:
            H = st.H
            dH = max(2, H // 4)
            err = self._finer(st, H + dH, fixed_p)
            if H + dH > self.s.max_harmonics or (err <= tol
                                                 and not self._stability_differs(st)):
                if err > tol:
                    self.warnings.append(
                        f"at {self.f.name} = {st.p:.5g}: T not converged to {tol:g} dB "
                        f"with {H + dH} harmonics (max_harmonics) (change {err:.3g} dB)")
                break
            st = self.resolve(st, H + dH, fixed_p)
            self.quiet_points = 0
        if err < tol / 8:
            self.quiet_points += 1
        else:
            self.quiet_points = 0
        if self.quiet_points >= 3 and st.H > self.s.min_harmonics and not fixed_p:
            H_low = max(self.s.min_harmonics, st.H - max(1, st.H // 5))
            try:
                low = self.resolve(st, H_low)
                err_low = self._finer(low, H_low + max(2, H_low // 4))
                if err_low <= tol / 2:
                    st, err = low, err_low
            except _Failed:
                pass
            self.quiet_points = 0
        return st, err

    # ---------------------------------------------------------------- locating
    def _eval_at(self, st, sigma):
        Z, p, it, pack = self.corrector(st, sigma)
        t, lu = self.tangent(Z, p, st.H, st.t, pack)
        return _State(Z, p, st.H, t, it, lu)

    def _secant(self, st, s_hi, g_lo, g_hi, gfun):
        """Root of g along the branch between sigma 0 (g_lo) and s_hi (g_hi): Illinois."""
        a, b, fa, fb = 0.0, s_hi, g_lo, g_hi
        best = None
        side = 0
        for _ in range(40):
            c = b - fb * (b - a) / (fb - fa) if fb != fa else 0.5 * (a + b)
            if not (min(a, b) < c < max(a, b)):
                c = 0.5 * (a + b)
            stc = self._eval_at(st, c)
            self.stats["locate_evaluations"] += 1
            fc, extra = gfun(stc)
            best = (stc, fc, extra)
            if fc == 0.0 or abs(b - a) <= self.s.locate_tol * max(abs(s_hi), 1e-300):
                break
            if np.sign(fc) == np.sign(fb):
                b, fb = c, fc
                if side == -1:
                    fa *= 0.5
                side = -1
            else:
                a, fa = c, fc
                if side == 1:
                    fb *= 0.5
                side = 1
            if abs(fc) <= self.s.locate_tol:
                break
        return best

    def _refine(self, st, g_st, gfun, span):
        """The root of gfun at st re-located with more harmonics until it settles.

        A bifurcation located on the H-harmonic branch moves when the orbit gets more
        harmonics (a multiplier near 1 is more sensitive to the truncation than T): it
        is re-located with ``H + max(2, H/4)`` harmonics, bracketed along the branch
        about the previous location, until its parameter changes by less than
        ``locate_rtol`` (relative), at most three times. Returns (state, |g|).
        """
        if self.fixed_H or not self.s.refine_bifurcations:
            return st, g_st
        p_last = st.p
        for _ in range(3):
            H2 = st.H + max(2, st.H // 4)
            if H2 > self.s.max_harmonics:
                break
            try:
                st2 = self.resolve(st, H2)
                g0, _ = gfun(st2)
                located = None
                delta = 0.02 * span
                for _ in range(5):
                    sb = self._eval_at(st2, delta)
                    gb, _ = gfun(sb)
                    if np.sign(gb) != np.sign(g0):
                        located = self._secant(st2, delta, g0, gb, gfun)
                        break
                    sa = self._eval_at(st2, -delta)
                    ga, _ = gfun(sa)
                    if np.sign(ga) != np.sign(g0):
                        located = self._secant(sa, self._sigma_between(sa, st2), ga, g0,
                                               gfun)
                        break
                    delta *= 4.0
            except _Failed:
                break
            if located is None:
                break
            st, g_st = located[0], located[1]
            self.stats["bifurcation_refinements"] = self.stats.get(
                "bifurcation_refinements", 0) + 1
            if abs(st.p - p_last) <= self.s.locate_rtol * max(abs(st.p), 1e-300):
                break
            p_last = st.p
        return st, g_st

    def _sorted_re(self, pt):
        return np.sort(pt.exponents.real)[::-1]

    def locate(self, st_prev, pt_prev, st_new, pt_new, sigma):
        """Bifurcations between two accepted points, located on the branch.

        A fold is a sign change of the tangent's p-component, located by a secant
        iteration on it; the interval is then split just before and after the fold so
        that the fold's own exponent (crossing zero there) is not counted twice. Any
        other change of the number of unstable Floquet exponents is located on the real
        part of the exponent that crosses (the (k+1)-th largest, k the smaller count)
        and classified by its multiplier. Returns a list of (point, kind, |test|, state).
        """
        if not self.s.locate:
            return []
        fold = (np.sign(st_prev.t[-1]) != np.sign(st_new.t[-1])) and st_prev.t[-1] != 0
        if not fold:
            return self._locate_crossing(st_prev, pt_prev, pt_new, sigma)
        def g_fold(s):
            return s.t[-1], None

        stf, gf, _ = self._secant(st_prev, sigma, st_prev.t[-1], st_new.t[-1], g_fold)
        stf_loc, gf_loc = self._refine(stf, gf, g_fold, sigma)
        ptf = self.report(stf_loc, "fold")
        found = [(ptf, "fold", abs(gf_loc), stf_loc)]
        if pt_prev.exponents is None or pt_new.exponents is None:
            return found
        sf = self._sigma_between(st_prev, stf)
        delta = 1e-3 * sigma
        try:
            st_m = self._eval_at(st_prev, max(sf - delta, 0.5 * sf))
            pt_m = self.report(st_m, "test", check=False)
            st_p = self._eval_at(stf, min(delta, 0.5 * max(sigma - sf, 0.0)))
            pt_p = self.report(st_p, "test", check=False)
        except _Failed:
            return found
        others = (self._locate_crossing(st_prev, pt_prev, pt_m,
                                        self._sigma_between(st_prev, st_m))
                  + self._locate_crossing(st_p, pt_p, pt_new,
                                          self._sigma_between(st_p, st_new)))
        if pt_m.n_unstable == pt_p.n_unstable:
            # the stability does not change across the fold: its own real multiplier +1
            # crossed beside it (the H-harmonic orbit's fold and multiplier-one point
            # differ by the truncation): that crossing is the fold's, not a branch point
            near = [f for f in others if f[1] == "branch point"]
            if near:
                own = min(near, key=lambda f: abs(f[0].p - ptf.p))
                others.remove(own)
                self.stats["fold_multiplier_offsets"] = max(
                    self.stats.get("fold_multiplier_offsets", 0.0), abs(own[0].p - ptf.p))
        return found + others

    def _sigma_between(self, st_a, st_b):
        """Distance of st_b along st_a's scaled tangent (st_b taken to st_a's H)."""
        w = self.scale_vec(st_a.Z.size)
        ya = np.concatenate([st_a.Z.reshape(-1), [st_a.p]])
        yb = np.concatenate([resize(st_b.Z, st_a.H).reshape(-1), [st_b.p]])
        return float(np.dot(st_a.t * w, yb - ya))

    def _locate_crossing(self, st_a, pt_a, pt_b, s_b):
        """A change of the unstable count between pt_a (at st_a) and pt_b, no fold between."""
        if pt_a.exponents is None or pt_b.exponents is None:
            return []
        a, b = pt_a.n_unstable, pt_b.n_unstable
        if a == b or s_b <= 0.0:
            return []
        k = min(a, b)
        r_a = float(self._sorted_re(pt_a)[k])
        r_b = float(self._sorted_re(pt_b)[k])
        if np.sign(r_a) == np.sign(r_b):
            return []

        def g(s, k=k):
            ptc = self.report(s, "test", check=False)
            if ptc.exponents is None:
                return 0.0, ptc
            return float(self._sorted_re(ptc)[k]), ptc

        stb, gb, _ = self._secant(st_a, s_b, r_a, r_b, g)
        stb, gb = self._refine(stb, gb, g, s_b)
        ptb = self.report(stb, "bifurcation")
        kind = self._classify(ptb)
        ptb.kind = kind
        return [(ptb, kind, abs(gb), stb)]

    @staticmethod
    def direction_of(st_prev, st_new):
        return 1.0 if st_new.p >= st_prev.p else -1.0

    def _classify(self, pt):
        """Kind of the crossing at pt from its exponent nearest the imaginary axis."""
        lam = pt.exponents
        j = int(np.argmin(np.abs(lam.real)))
        mu = pt.multipliers[j]
        ang = abs(math.atan2(mu.imag, mu.real))
        if ang < 1e-3 * math.pi or abs(lam[j].imag) < 1e-6 * pt.omega:
            return "branch point"
        if ang > (1 - 1e-3) * math.pi:
            return "period-doubling"
        return "neimark-sacker"

    # ---------------------------------------------------------------- main loop
    def start(self):
        H = self.s.start_harmonics if not self.fixed_H else int(self.s.harmonics)
        p = self.p0
        pr = self.f.problem(p)
        om = self.f.omega(p)
        Z = pr.linear_guess(om, H) if self.Z0 is None else resize(self.Z0, H)
        try:
            Z, it = self.newton_fixed(Z, p, H, max_iter=60)
        except _Failed:
            Z, it = self._homotopy_start(p, H)
        self.zeta = max(float(np.linalg.norm(Z)), 1e-12)
        t, lu = self.tangent(Z, p, H)
        st = _State(Z, p, H, t, it, lu)
        st, self._start_err = self.adapt_harmonics(st, fixed_p=True)
        return st

    def _homotopy_start(self, p, H):
        """Start by continuing the forcing amplitude from 1 % to 100 % at p."""
        pr = self.f.problem(p)
        om = self.f.omega(p)
        eps = 0.01
        sub = HarmonicProblem(pr.system, pr.excitation, pr.scale * eps, pr.static_force * eps)
        Z = sub.linear_guess(om, H)
        fam = ParameterFamily(
            lambda a: HarmonicProblem(pr.system, pr.excitation, pr.scale * a,
                                      pr.static_force * a), om, "amplitude")
        eng = _Engine(fam, eps, 1.0, ContinuationSettings(harmonics=H, stability=False,
                                                           locate=False), Z0=Z)
        pts, _, status = eng.run()
        if status not in ("converged",) or not pts or abs(pts[-1].p - 1.0) > 1e-12:
            raise _Failed("no starting solution (Newton and amplitude homotopy failed)")
        return pts[-1].Z, 0

    def run(self):
        t0 = time.perf_counter()
        try:
            self._run()
        except KeyboardInterrupt:
            self.status = "interrupted"
        finally:
            self.stats["elapsed_s"] = time.perf_counter() - t0
            self._stability_sides()
        return self.points, self.bifurcations, self.status

    def _stability_sides(self):
        """Stability just before and after each bifurcation, from its neighbours."""
        n = len(self.points)
        for b in self.bifurcations:
            i = b.index
            b.stable_before = bool(self.points[i - 1].stable) if i > 0 else b.stable_before
            b.stable_after = bool(self.points[i + 1].stable) if i + 1 < n else b.stable_after

    def _run(self):
        s = self.s
        try:
            st = self.start()
        except _Failed as e:
            self.status = "failed"
            self.note = f"no solution at the start {self.f.name} = {self.p0:g}: {e}"
            return self.points, self.bifurcations, self.status
        pt = self.report(st, "start", err=self._start_err)
        pt.arclength = 0.0
        self.points.append(pt)
        max_dp = s.max_step if s.max_step is not None else self.span / 40.0
        step = s.initial_step if s.initial_step is not None else max_dp / 4.0
        # arclength step in the scaled metric
        sig = step / self.pscale
        arclen = 0.0
        start_y = (st.Z.copy(), st.p)
        travelled_back = False
        curv = None  # second-order predictor term from the last two tangents
        while True:
            if len(self.points) >= s.max_points:
                self.status = "iteration limit"
                self.note = f"max_points = {s.max_points} reached"
                break
            try:
                Z, p, it, pack = self.corrector(st, sig, curvature=curv)
                theta = self.last_contraction
                t_new, lu_new = self.tangent(Z, p, st.H, st.t, pack)
                ok = True
            except _Failed as e:
                ok = False
                why = str(e)
            if ok:
                dp = abs(p - st.p)
                cosang = float(np.dot(t_new, st.t))
                if dp > max_dp * 1.25:
                    ok, why = False, "dp"
                elif cosang < math.cos(math.radians(s.max_angle_deg)):
                    ok, why = False, f"angle {cosang}"
            if not ok:
                self.stats["rejected_steps"] += 1
                if DEBUG:
                    self.trace.append((st.p, st.H, -1, why, 0, 0))
                sig *= 0.5
                if sig * self.pscale < s.min_step:
                    self.status = "stalled"
                    self.note = (f"step size fell below min_step = {s.min_step:g} at "
                                 f"{self.f.name} = {st.p:.6g}")
                    break
                continue
            st_new = _State(Z, p, st.H, t_new, it, lu_new)
            # the end of the range and requested points crossed in this step
            crossing = [a for a in self.at
                        if (st.p - a) * (p - a) < 0 or (p == a and st.p != a)]
            if crossing and self.points:
                crossing.sort(key=lambda a: abs(a - st.p))
            try:
                st_new, err_new = self.adapt_harmonics(st_new)
                pt_new = self.report(st_new, "continuation", err=err_new)
                pt_prev = self.points[-1]
                located = self.locate(st, pt_prev, st_new, pt_new, sig)
            except _Failed as e:
                self.warnings.append(f"step at {self.f.name} = {p:.6g} dropped: {e}")
                self.stats["rejected_steps"] += 1
                sig *= 0.5
                continue
            # at-points between st and st_new
            extra = []
            for a in crossing:
                frac = (a - st.p) / (p - st.p)
                Zg = st.Z + frac * (resize(st_new.Z, st.H) - st.Z) if st_new.H == st.H else \
                    resize(st.Z, st_new.H) + frac * (st_new.Z - resize(st.Z, st_new.H))
                Hc = st_new.H
                try:
                    Za, ita = self.newton_fixed(Zg, a, Hc)
                except _Failed as e:
                    self.warnings.append(f"no solution found at requested {self.f.name} = "
                                         f"{a:.6g} on this branch: {e}")
                    continue
                ta, lua = self.tangent(Za, a, Hc, st_new.t)
                sta = _State(Za, a, Hc, ta, ita, lua)
                quiet = self.quiet_points
                try:
                    sta, err_a = self.adapt_harmonics(sta, fixed_p=True)
                except _Failed:
                    err_a = None
                self.quiet_points = quiet
                pa = self.report(sta, "end" if a == self.p1 else "at", fixed_p=True,
                                 err=err_a)
                extra.append((frac, pa, None))
            for ptb, kind, resid, stb in located:
                frac = (stb.p - st.p) / (p - st.p) if p != st.p else 0.5
                extra.append((frac, ptb, (kind, resid)))
            extra.sort(key=lambda x: x[0])
            prev_stable = pt_prev.stable
            for frac, q, bif in extra:
                q.arclength = arclen + frac * sig
                self.points.append(q)
                if bif is not None:
                    kind, resid = bif
                    after = self._after_stability(q, pt_new)
                    mu = complex("nan")
                    if q.multipliers is not None:
                        j = int(np.argmin(np.abs(np.log(np.abs(q.multipliers)))))
                        mu = complex(q.multipliers[j])
                    self.bifurcations.append(Bifurcation(
                        kind, q.omega, q.p, len(self.points) - 1, mu, resid, prev_stable,
                        after, q.db.copy()))
                    prev_stable = after
            arclen += sig
            sig_taken = sig
            pt_new.arclength = arclen
            # leaving the range through its end: the end point was landed on above
            if any(a == self.p1 for a in crossing) or (p - self.p1) * self.direction >= 0:
                if not any(q.kind == "end" for _, q, _ in extra):
                    self.status = "partial"
                    self.note = f"no solution found at the end {self.f.name} = {self.p1:g}"
                break
            self.points.append(pt_new)
            if self.progress is not None:
                self.progress(pt_new)
            if (p - self.lo) < -1e-12 * self.pscale or (p - self.hi) > 1e-12 * self.pscale:
                self.note = (f"the branch turned back and left the range at {self.f.name} = "
                             f"{p:.6g} before reaching {self.p1:g}")
                self.status = "completed"
                self.warnings.append(self.note)
                break
            # closed branch: back at the start, moving the same way
            scale = self.scale_vec(st_new.Z.size)
            if st_new.H == st.H and len(self.points) > 10:
                dz = np.concatenate([(resize(start_y[0], st_new.H) - st_new.Z).reshape(-1),
                                     [start_y[1] - st_new.p]]) * scale
                if np.linalg.norm(dz) < 0.5 * sig and travelled_back:
                    self.note = f"closed branch (isola): back at the start after {arclen:.3g}"
                    self.status = "converged"
                    break
                if np.linalg.norm(dz) > 2 * sig:
                    travelled_back = True
            # amplitude scale of the metric only grows: peaks resolve on their own scale
            self.zeta = max(self.zeta, float(np.linalg.norm(st_new.Z)))
            # step control: Newton effort, dB change, largest dp
            # the chord iteration's contraction grows with the step (its Jacobian is the
            # previous point's): aim at target_contraction
            if s.chord:
                factor = min(2.0, max(0.5, s.target_contraction / max(theta, 1e-3)))
            else:
                factor = min(2.0, max(0.5, 2.0 ** ((s.target_iterations - it) / 2.0)))
            if s.target_angle is not None:
                ang = math.degrees(math.acos(min(1.0, max(-1.0, cosang))))
                factor = min(factor, max(0.5, s.target_angle * s.max_angle_deg
                                         / max(ang, 1e-6)))
            ddb = np.nanmax(np.abs(pt_new.db - pt_prev.db)) if np.any(
                np.isfinite(pt_new.db)) else 0.0
            if ddb > s.max_db_step:
                factor = min(factor, max(0.3, s.max_db_step / ddb))
            sig = sig * factor
            sig_cap = 0.9 * max_dp / (self.pscale * max(abs(st_new.t[-1]), 1e-300))
            if DEBUG:
                self.trace.append((p, st_new.H, it, factor, ddb, sig < sig_cap))
            sig = min(sig, sig_cap)
            if s.predictor == "quadratic" and st_new.H == st.H and st.t.size == st_new.t.size:
                # y'' = dt/ds: the tangents' change over the step just taken
                curv = 0.5 * (st_new.t - st.t) / sig_taken
            else:
                curv = None
            st = st_new
        return self.points, self.bifurcations, self.status

    @staticmethod
    def _after_stability(q, pt_new):
        # stability just after the bifurcation: that of the next continuation point
        return bool(pt_new.stable)


def continue_branch(family: Family, p_start: float, p_end: float,
                    settings: ContinuationSettings | None = None, *, at=(), progress=None,
                    Z0=None):
    """Continue the branch from p_start to p_end; returns the engine with its records."""
    eng = _Engine(family, p_start, p_end, settings or ContinuationSettings(), at, progress, Z0)
    eng.run()
    return eng


def solve_fixed(family: Family, p: float, H: int, Z0=None):
    """Newton at fixed p from Z0 (default: the linearised response); returns (Z, its)."""
    eng = _Engine(family, p, p, ContinuationSettings(harmonics=H))
    pr = family.problem(p)
    Z = pr.linear_guess(family.omega(p), H) if Z0 is None else resize(Z0, H)
    return eng.newton_fixed(Z, p, H, max_iter=60)

