"""Periodic orbits by shooting: Newton on the period map, monodromy and Floquet multipliers.

``shooting(system, excitation, omega, y0)`` refines a periodic orbit of paper Eq. (1)
from any state ``y0 = (q, q')`` to round-off: Newton on ``Phi_T(y) - y = 0`` with the
Jacobian ``Phi_T'(y) - I``, whose first factor at the orbit is the monodromy matrix; its
eigenvalues are the Floquet multipliers. It is the independent reference of the
harmonic-balance stability (the monodromy along the HB orbit, or Hill's method).

The period map and its Jacobian are the compiled time integrator's flow
(:func:`hslds.solvers.timeint.flow` and :func:`~hslds.solvers.timeint.flow_jacobian`: the
Dormand-Prince engine of the steady state, the model kernel as right-hand side, the
Jacobian by differences of perturbed starts replaying the base trajectory's steps, in
parallel; forward differences for the Newton steps, central ones for the monodromy of
the converged orbit): no second force law and no Python in the integration loop.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .._validation import as_real_array, check_in_range, check_positive
from ..model import Excitation, System
from ..results import Result

__all__ = ["shooting", "ShootingResult"]


@dataclass(eq=False)
class ShootingResult(Result):
    """A periodic orbit refined by shooting, with its monodromy matrix.

    Attributes
    ----------
    state : ndarray (12,)
        ``(q, q')`` at ``t = 0`` (phase zero of the excitation ``Re(A e^{i Omega t})``)
        on the periodic orbit.
    omega : float
    period : float
        ``periods * 2 pi / Omega``.
    monodromy : ndarray (12, 12)
        ``d Phi_T / d y`` at :attr:`state`.
    multipliers : ndarray (12,) complex
        Floquet multipliers, sorted by decreasing modulus.
    stable : bool
        All multipliers inside the unit circle.
    residual : float
        ``|Phi_T(y) - y|`` at the final state (relative to ``|y|``).
    iterations : int
    """

    state: np.ndarray
    omega: float
    period: float
    monodromy: np.ndarray
    multipliers: np.ndarray
    residual: float
    iterations: int
    status: str
    message: str
    warnings: tuple = ()
    stats: dict = field(default_factory=dict)

    @property
    def stable(self) -> bool:
        return bool(np.max(np.abs(self.multipliers)) < 1.0)

    @property
    def exponents(self) -> np.ndarray:
        """Floquet exponents ``log(mu) / T`` (imaginary parts in the fundamental strip)."""
        return np.log(self.multipliers.astype(complex)) / self.period

    def to_xarray(self):
        import xarray as xr

        from ..results import contract_attrs

        return xr.Dataset(
            {"state": ("component", self.state),
             "monodromy": (("component", "component2"), self.monodromy),
             "multiplier_real": ("multiplier", self.multipliers.real),
             "multiplier_imag": ("multiplier", self.multipliers.imag)},
            attrs={"omega": self.omega, "period": self.period, "residual": self.residual,
                   **contract_attrs(self)})

    def plot(self, ax=None, **kw):
        """The Floquet multipliers in the complex plane with the unit circle."""
        from ..plotting import new_axes, style_context

        with style_context():
            _, ax = new_axes(ax)
            th = np.linspace(0, 2 * np.pi, 361)
            ax.plot(np.cos(th), np.sin(th), color="0.6", lw=0.8)
            ax.plot(self.multipliers.real, self.multipliers.imag, "x", **kw)
            ax.set_aspect("equal")
            ax.set_xlabel("Re μ")
            ax.set_ylabel("Im μ")
        return ax

    def _summary_rows(self):
        return [("omega", f"{self.omega:.6g}"),
                ("max |multiplier|", f"{np.max(np.abs(self.multipliers)):.6g}"),
                ("stable", str(self.stable))]


#: residual below which a Newton step's landing state gets the central-difference Jacobian
#: (its monodromy, when it is converged there)
CENTRAL_BELOW = 1e-5


def shooting(system: System, excitation: Excitation, omega: float, y0=None, *,
             periods: int = 1, tol: float = 1e-10, max_iter: int = 25, rtol: float = 1e-12,
             method: str = "DormandPrince", static_force=None) -> ShootingResult:
    """Refine a periodic orbit from ``y0`` by Newton shooting; monodromy and multipliers.

    Parameters
    ----------
    system : System
    excitation : Excitation
    omega : float
        Excitation frequency [rad/time unit].
    y0 : array_like (12,), optional
        Starting state ``(q, q')`` at ``t = 0`` (phase zero of ``Re(A e^{i Omega t})``),
        e.g. ``HarmonicBalanceResult.initial_state(i)``; default the linearised steady
        state.
    periods : int
        Number of excitation periods of the orbit (2 for a period-doubled orbit).
    tol : float
        Newton tolerance on ``|Phi_T(y) - y| / |y|``.
    max_iter : int
        Largest number of period maps before giving up (the start, the Newton iterates
        and the halved steps of the damping; plus at most two for the Jacobians that
        follow: after a damped step, and the monodromy of the last state).
    rtol : float
        Relative tolerance of the compiled Dormand-Prince flow (its error norm, see
        :func:`hslds.solvers.timeint.flow`).
    method : {"DormandPrince", "DormandPrince853", "Tsit5"}
        The flow's integrator.
    static_force : None
        Not supported: the compiled flow has no constant load term, so an orbit of
        :func:`hslds.harmonic_balance` with ``static_force=`` cannot be shot here (a
        ValueError says so rather than shooting the unloaded system).

    Returns
    -------
    ShootingResult
        ``status`` "converged", or "iteration limit" / "diverged" / "stalled" (the last
        state and its monodromy are still returned).

    Raises
    ------
    ValueError
        Bad input, before any integration.

    Notes
    -----
    Paper Eq. (1): ``M q'' + R(q, q') = F(t)``. The Newton step solves
    ``(Phi_T'(y) - I) dy = -(Phi_T(y) - y)``; it is halved (at most four times) while
    the residual does not decrease, so that a start away from the orbit still
    converges to it. Each state's period map and Jacobian come from one parallel call of
    the flow: forward differences (12 replays of the trajectory, error ~1e-7; the
    Newton iteration still contracts by ~1e-7 times the conditioning of ``Phi_T' -
    I``), or central ones where the step comes from a residual below
    ``CENTRAL_BELOW`` = 1e-5 and so should land on the orbit; halved steps cost one
    trajectory each. At the converged state ``Phi_T'(y)`` is the monodromy matrix
    (variational equations ``d(dy)/dt = [[0, I], [-M^-1 K(q), -M^-1 C]] dy`` with the
    laws' exact tangent stiffness ``K``), here by internal numerical differentiation of
    the compiled flow with central differences (24 replays, error ~1e-10 relative).
    """
    from .timeint import flow, flow_jacobian

    if static_force is not None:
        raise ValueError(f"parameter 'static_force' = {static_force!r}: shooting runs on the "
                         "compiled flow, which has no constant load; only None is allowed "
                         "(harmonic_balance takes a static force, shooting does not yet)")
    if not isinstance(system, System):
        raise ValueError(f"parameter 'system' = {system!r}: must be a hslds.System")
    if not isinstance(excitation, Excitation):
        raise ValueError(f"parameter 'excitation' = {excitation!r}: must be a "
                         "hslds.Excitation")
    omega = check_positive("omega", omega)
    if isinstance(periods, bool) or not isinstance(periods, (int, np.integer)) or periods < 1:
        raise ValueError(f"parameter 'periods' = {periods!r}: must be a positive integer")
    tol = check_positive("tol", tol)
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) \
            or max_iter < 1:
        raise ValueError(f"parameter 'max_iter' = {max_iter!r}: must be a positive integer")
    check_in_range("rtol", rtol, 1e-14, 1e-6)
    if method not in ("DormandPrince", "DormandPrince853", "Tsit5"):
        raise ValueError(f"parameter 'method' = {method!r}: must be 'DormandPrince', "
                         "'DormandPrince853' or 'Tsit5'")
    A = excitation.amplitude_at(omega).reshape(6)
    if y0 is None:
        Q = system.linearised().frequency_response(A, omega)[0]
        y = np.concatenate([Q.real, (1j * omega * Q).real])
    else:
        y = as_real_array("y0", y0, (12,)).copy()
    T = periods * 2 * math.pi / omega
    eye = np.eye(12)
    scale = 1e-12  # |y| floor of the relative residual
    counts = {"period_maps": 0, "jacobians": 0, "base_rhs_evaluations": 0}

    def end_of(x):
        """Phi_T(x) (one trajectory) and whether it is finite: a trial of the damping."""
        r = flow(system, excitation, omega, x, T, rtol=rtol, method=method)
        counts["period_maps"] += 1
        counts["base_rhs_evaluations"] += int(r.nfev.sum())
        return r.y[0], bool(r.success and np.all(np.isfinite(r.y[0])))

    def map_and_jacobian(x, central):
        """Phi_T(x) and Phi_T'(x) in one parallel call: forward differences (12 replays
        of x's trajectory) for a Newton step, central (24) for a monodromy."""
        _, jac, base = flow_jacobian(system, excitation, omega, x, T, rtol=rtol,
                                     central=central, method=method)
        counts["period_maps"] += 1
        counts["jacobians"] += 1
        counts["base_rhs_evaluations"] += int(base.nfev.sum())
        end = base.y[0]
        return end, jac[0], bool(base.success and np.all(np.isfinite(end))
                                 and np.all(np.isfinite(jac[0])))

    def residual_of(x, end):
        return float(np.linalg.norm(end - x) / max(np.linalg.norm(x), scale))

    t0 = time.perf_counter()
    status = "iteration limit"
    it = 0
    end, J, ok = map_and_jacobian(y, central=False)
    central = False
    res = residual_of(y, end) if ok else math.inf
    while True:
        if not ok:
            status = "diverged"
            break
        if res <= tol:
            status = "converged"
            break
        if counts["period_maps"] >= max_iter:
            break
        try:
            dy = np.linalg.solve(J - eye, -(end - y))
        except np.linalg.LinAlgError:
            status = "stalled"
            break
        it += 1
        # a residual this small: the full step should land on the orbit (Newton squares
        # it), so the Jacobian there is taken central, as the monodromy
        central = res < CENTRAL_BELOW
        y_try = y + dy
        end_t, J_t, ok_t = map_and_jacobian(y_try, central)
        res_t = residual_of(y_try, end_t) if ok_t else math.inf
        if not res_t < res:
            # damped Newton: halve while the residual does not decrease (at most four
            # times, one trajectory each), then the Jacobian at the state taken
            lam = 1.0
            while lam > 1.0 / 16 and counts["period_maps"] < max_iter:
                lam *= 0.5
                y_try = y + lam * dy
                end_t, ok_t = end_of(y_try)
                res_t = residual_of(y_try, end_t) if ok_t else math.inf
                if res_t < res:
                    break
            central = False
            if ok_t:
                end_t, J_t, ok_t = map_and_jacobian(y_try, central)
                res_t = residual_of(y_try, end_t) if ok_t else math.inf
        y, end, J, ok, res = y_try, end_t, J_t, ok_t, res_t
    mono = eye.copy()
    if ok:
        mono = J
        if not central:
            # the monodromy of the last state (the orbit, when converged): central
            _, mono_c, ok_c = map_and_jacobian(y, central=True)
            if ok_c:
                mono = mono_c
            elif status == "converged":
                status = "diverged"
    mult = np.linalg.eigvals(mono)
    mult = mult[np.argsort(-np.abs(mult))]
    msg = (f"shooting at Omega = {omega:.6g}: {status} after {it} Newton iteration(s) "
           f"({counts['period_maps']} period maps), residual {res:.2e}; max |multiplier| "
           f"{np.max(np.abs(mult)):.6f}")
    warns = () if status == "converged" else (msg,)
    return ShootingResult(y.copy(), omega, T, mono, mult, res, it, status, msg, warns,
                          {"newton_iterations": it, **counts,
                           "elapsed_s": time.perf_counter() - t0})
