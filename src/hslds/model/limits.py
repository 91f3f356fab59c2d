"""Isolator limits: rated load, allowed deflection, stroke and force; the motion checks.

:class:`IsolatorLimits` is the one description of what an isolator may do, used by the
configuration files (``[limits]``), the inclination check, the static stroke check and the
motion checks of static and dynamic results. :func:`per_isolator` is the one broadcaster
of a limit given as a scalar, per axis (3,), per isolator (N,) or per isolator axis (N, 3)
to the full array. :func:`motion_checks` is the one place where deflections and rotations
are compared with the hardware (stroke, allowed deflection) and with the model's range of
validity (small rotations, the cubic expansion of the HSLDS law).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import describe

__all__ = ["IsolatorLimits", "per_isolator", "MotionCheck", "motion_checks", "validity_ranges",
           "SMALL_ROTATION_LIMIT", "VALIDITY_TOLERANCE"]


def per_isolator(name: str, value, n: int, *, per_axis: bool = True):
    """Broadcast a limit to every isolator: (N, 3) per isolator axis, or (N,).

    Parameters
    ----------
    name : str
        Parameter name for error messages (``"stroke"``, ``"limits.deflection"``).
    value : None, float or array_like
        ``per_axis=True``: a scalar (every axis), (3,) per local axis, or (N, 3).
        ``per_axis=False``: a scalar or (N,).
        ``inf`` means unlimited; ``None`` is returned as ``None``.
    n : int
        Number of isolators N.

    Returns
    -------
    ndarray (N, 3) or (N,), a new array, or None

    Raises
    ------
    ValueError
        A wrong shape, or an entry that is NaN or <= 0, naming ``name`` and the value.
        (With N = 3 and ``per_axis``, a (3,) array is read per axis, as everywhere.)
    """
    if value is None:
        return None
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"parameter '{name}' = {describe(value)}: must be a number or an "
                         "array of numbers") from None
    if per_axis:
        if a.ndim == 0:
            a = np.full((n, 3), float(a))
        elif a.shape == (3,):
            a = np.tile(a, (n, 1))
        elif a.shape != (n, 3):
            raise ValueError(f"parameter '{name}' has shape {a.shape}: must be a scalar, (3,) "
                             f"per axis or ({n}, 3) per isolator axis")
    else:
        if a.ndim == 0:
            a = np.full(n, float(a))
        elif a.shape != (n,):
            raise ValueError(f"parameter '{name}' has shape {a.shape}: must be a scalar or "
                             f"({n},) per isolator")
    if np.any(np.isnan(a)) or np.any(a <= 0):
        raise ValueError(f"parameter '{name}' = {np.array2string(a, precision=4, threshold=12)}"
                         ": every entry must be > 0 (use inf for an unlimited axis)")
    return a


class IsolatorLimits:
    """What each isolator may do: rated load, allowed deflection, stroke and force.

    Parameters
    ----------
    allowed_deflection : float, array (3,) or (N, 3), optional
        Allowed ``|u|`` from the rated-load position along each local axis [m]: the
        quasi-static limit the inclination check compares with.
    allowed_force : float, array (3,) or (N, 3), optional
        Allowed magnitude of the total isolator force (rated load included on z) along
        each local axis [N].
    allowed_stroke : float, array (3,) or (N, 3), optional
        Travel to the end stops along each local axis [m]; >= the allowed deflection
        (equal to it when not given).
    rated_load : float or array (N,), optional
        Static load each isolator is rated for, along its own z axis [N] (paper units:
        ``8 k_z l_c``). The model's ``q = 0`` is this rated position.
    deflection, force : optional
        Old names of ``allowed_deflection`` and ``allowed_force`` (as in
        ``IsolatorLimits(deflection=..., force=...)``).

    At least one of deflection, stroke and force must be given; every entry must be > 0
    (``inf``: unlimited). The values are kept as given; :meth:`broadcast` gives the full
    per-isolator arrays.
    """

    __slots__ = ("allowed_deflection", "allowed_force", "allowed_stroke", "rated_load")

    def __init__(self, allowed_deflection=None, allowed_force=None, *, allowed_stroke=None,
                 rated_load=None, deflection=None, force=None):
        for old, new, value, alias in (
                ("deflection", "allowed_deflection", allowed_deflection, deflection),
                ("force", "allowed_force", allowed_force, force)):
            if value is not None and alias is not None:
                raise ValueError(f"parameters '{old}' and '{new}' are the same limit: give one")
        allowed_deflection = deflection if allowed_deflection is None else allowed_deflection
        allowed_force = force if allowed_force is None else allowed_force
        if allowed_deflection is None and allowed_force is None and allowed_stroke is None:
            raise ValueError("parameter 'limits': give an allowed deflection, stroke and/or "
                             "force")
        values = {}
        for name, v in (("deflection", allowed_deflection), ("force", allowed_force),
                        ("stroke", allowed_stroke), ("rated_load", rated_load)):
            if v is None:
                values[name] = None
                continue
            try:
                a = np.array(v, dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"parameter 'limits.{name}' = {describe(v)}: must be a number "
                                 "or an array of numbers") from None
            if np.any(np.isnan(a)) or np.any(a <= 0):
                raise ValueError(f"parameter 'limits.{name}' = {describe(v)}: every entry must "
                                 "be > 0")
            a.setflags(write=False)
            values[name] = a
        d, s = values["deflection"], values["stroke"]
        if d is not None and s is not None:
            try:
                short = np.any(s < d)
            except ValueError:  # shapes that do not broadcast: checked per isolator later
                short = False
            if short:
                raise ValueError(f"parameter 'limits.stroke' = {describe(allowed_stroke)}: "
                                 f"must be >= the allowed deflection {describe(allowed_deflection)}"
                                 " on every axis")
        object.__setattr__(self, "allowed_deflection", d)
        object.__setattr__(self, "allowed_force", values["force"])
        object.__setattr__(self, "allowed_stroke", s)
        object.__setattr__(self, "rated_load", values["rated_load"])

    def __setattr__(self, name, value):
        raise AttributeError("IsolatorLimits is immutable")

    def __reduce__(self):
        # pickled (process pools, Dask workers) and rebuilt through __init__, since the
        # default slot restore would call the refused __setattr__
        return (_rebuild_limits, (self.allowed_deflection, self.allowed_force,
                                  self.allowed_stroke, self.rated_load))

    # old names (hslds.analysis.inclination.IsolatorLimits)
    @property
    def deflection(self):
        """The allowed deflection (old name of :attr:`allowed_deflection`)."""
        return self.allowed_deflection

    @property
    def force(self):
        """The allowed force (old name of :attr:`allowed_force`)."""
        return self.allowed_force

    @property
    def stroke(self):
        """Travel to the end stops: :attr:`allowed_stroke`, else the allowed deflection."""
        return self.allowed_stroke if self.allowed_stroke is not None else self.allowed_deflection

    def broadcast(self, n: int) -> IsolatorLimits:
        """The same limits as full arrays for N isolators: deflection, stroke, force
        (N, 3) with ``inf`` where unlimited, the rated load (N,) or None."""
        d = per_isolator("limits.deflection", self.allowed_deflection, n)
        s = per_isolator("limits.stroke", self.allowed_stroke, n)
        f = per_isolator("limits.force", self.allowed_force, n)
        if s is None:
            s = d.copy() if d is not None else np.full((n, 3), np.inf)
        elif d is not None and np.any(s < d):
            i, a = np.argwhere(s < d)[0]
            raise ValueError(f"parameter 'limits.stroke' of isolator {i + 1} axis {'xyz'[a]} "
                             f"= {s[i, a]:.4g}: must be >= the allowed deflection {d[i, a]:.4g}")
        d = np.full((n, 3), np.inf) if d is None else d
        f = np.full((n, 3), np.inf) if f is None else f
        r = per_isolator("limits.rated_load", self.rated_load, n, per_axis=False)
        return IsolatorLimits(allowed_deflection=d, allowed_force=f, allowed_stroke=s,
                              rated_load=r)

    def arrays(self, n: int):
        """``(allowed deflection, allowed force)``, each (N, 3), ``inf`` where unlimited."""
        full = self.broadcast(n)
        return np.array(full.allowed_deflection), np.array(full.allowed_force)

    def __repr__(self):
        parts = [f"{k}={np.array2string(getattr(self, k), precision=4, threshold=12)}"
                 for k in self.__slots__ if getattr(self, k) is not None]
        return "IsolatorLimits(" + ", ".join(parts) + ")"

    def _repr_html_(self):
        sized = [v.shape[0] for v in (self.rated_load, self.allowed_deflection,
                                      self.allowed_stroke, self.allowed_force)
                 if v is not None and (v.ndim == 2 or (v.ndim == 1 and v is self.rated_load))]
        n = sized[0] if sized else 1
        full = self.broadcast(n)
        rated = full.rated_load if full.rated_load is not None else np.full(n, np.nan)
        rows = "".join(
            f"<tr><td>{i + 1}</td><td>{rated[i]:.4g}</td>"
            f"<td>{np.array2string(full.allowed_deflection[i], precision=4)}</td>"
            f"<td>{np.array2string(full.allowed_stroke[i], precision=4)}</td>"
            f"<td>{np.array2string(full.allowed_force[i], precision=4)}</td></tr>"
            for i in range(n))
        return ("<table><caption>Isolator limits</caption><tr><th>isolator</th>"
                "<th>rated load</th><th>allowed deflection (x, y, z)</th>"
                "<th>allowed stroke</th><th>allowed force</th></tr>" + rows + "</table>")


# ---------------------------------------------------------------- motion against hardware and model
#: rotations beyond this [rad] leave the small-rotation kinematics of paper Eq. (1)
SMALL_ROTATION_LIMIT = 0.1
#: the cubic HSLDS law is valid while it is within this fraction of the exact
#: three-spring force (:meth:`hslds.model.laws.HSLDSLaw.validity_deflection`)
VALIDITY_TOLERANCE = 0.05


@dataclass(frozen=True, eq=False)
class MotionCheck:
    """Isolator deflections and body rotations against the hardware and the model.

    Attributes
    ----------
    findings : tuple of str
        Per point: ``"beyond stroke"`` (a deflection beyond the stroke or the allowed
        deflection), ``"beyond validity"`` (a rotation beyond the small-rotation
        kinematics, or a deflection of a cubic HSLDS axis beyond the range where it
        matches the exact three-spring law), or ``""`` (nothing found).
    warnings : tuple of str
        One line per kind of finding, with the worst isolator, axis, value and limit and
        the points concerned.
    stroke_utilisation, deflection_utilisation, validity_utilisation : ndarray (P,)
        Largest ``|u| / stroke``, ``|u| / allowed deflection`` and ``max(|u| / valid
        range, |rotation| / SMALL_ROTATION_LIMIT)`` per point (NaN where not known).
    """

    findings: tuple
    warnings: tuple
    stroke_utilisation: np.ndarray
    deflection_utilisation: np.ndarray
    validity_utilisation: np.ndarray

    def status(self, point: int, solver_status: str) -> str:
        """The status of point ``point``: the solver's, or the finding when it comes
        first in :data:`hslds.results.STATUS_PRECEDENCE`."""
        from ..results import worst_status

        finding = self.findings[point]
        return worst_status(solver_status, finding) if finding else solver_status

    def statuses(self, solver_statuses) -> tuple:
        """:meth:`status` for every point."""
        if not any(self.findings):  # the common case, without a call per point
            return tuple(solver_statuses)
        return tuple(self.status(k, s) for k, s in enumerate(solver_statuses))


def validity_ranges(system, tolerance: float = VALIDITY_TOLERANCE) -> np.ndarray:
    """Per isolator axis, the ``|u|`` up to which its law is valid, (N, 3) [m]: the range
    where a cubic HSLDS law is within ``tolerance`` of the exact three-spring law
    (:meth:`~hslds.model.laws.HSLDSLaw.validity_deflection`); ``inf`` for every other law
    (exact by definition)."""
    from .laws import HSLDSLaw

    out = np.full((system.n_isolators, 3), np.inf)
    for i, iso in enumerate(system.isolators):
        for a, law in enumerate(iso.laws):
            if isinstance(law, HSLDSLaw):
                out[i, a] = law.validity_deflection(tolerance)
    return out


def _ratio(u, limit):
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.isfinite(limit), np.abs(u) / limit, 0.0)


CHECKS = ("stroke", "deflection", "model")


def motion_checks(system, deflections, rotations=None, limits=None, *, labels=None,
                  names=None, tolerance: float = VALIDITY_TOLERANCE,
                  rotation_limit: float = SMALL_ROTATION_LIMIT, checks=CHECKS) -> MotionCheck:
    """Compare isolator deflections with the hardware's limits and the model's validity.

    Parameters
    ----------
    system : System
    deflections : array (P, N, 3)
        Per point, each isolator's deflection (static) or peak deflection (dynamic) in
        its own axes [m].
    rotations : array (P, 3), optional
        Per point, the body rotations (static) or their peaks (dynamic) [rad].
    limits : IsolatorLimits, optional
        Stroke and allowed deflection (``[limits]`` of a configuration).
    labels : sequence of str, optional
        A name per point for the warnings (``"Omega 0.52"``, ``"case 'heel +15'"``).
    names : sequence of str, optional
        Isolator names for the warnings (default 1, 2, ...).
    tolerance : float
        Relative difference between the cubic and the exact HSLDS law that ends its
        range of validity (default 5 %).
    rotation_limit : float
        Largest rotation of the small-rotation kinematics [rad] (default 0.1).
    checks : sequence of {"stroke", "deflection", "model"}
        What to compare: the stroke, the allowed deflection (within the stroke), the
        model's range (default all; e.g. only ``("deflection",)`` where a solver has
        applied the stroke and the model's range itself).

    Returns
    -------
    MotionCheck

    Notes
    -----
    The model (paper Eq. 1, PHYSICS.md §1) linearises the kinematics (``u = u_c + theta
    x r``) and expands the three-spring mechanism to cubic order: both hold only for
    small motion. The limits are hardware: a deflection beyond the allowed deflection or
    the stroke is reported as ``"beyond stroke"`` (the status vocabulary's one word for
    both), beyond the model's range as ``"beyond validity"``.
    """
    for c in checks:
        if c not in CHECKS:
            raise ValueError(f"parameter 'checks' contains {c!r}: must be among {CHECKS}")
    u = np.asarray(deflections, dtype=float)
    n = system.n_isolators
    if u.ndim != 3 or u.shape[1:] != (n, 3):
        raise ValueError(f"parameter 'deflections' has shape {u.shape}: must be (P, {n}, 3)")
    P = u.shape[0]
    rot = None if rotations is None else np.asarray(rotations, dtype=float).reshape(P, 3)
    labels = [f"point {k + 1}" for k in range(P)] if labels is None else list(labels)
    names = [str(i + 1) for i in range(n)] if names is None else list(names)
    length = system.units.length
    finite = np.isfinite(u).all(axis=(1, 2))
    nan = np.full(P, np.nan)
    findings = [""] * P
    warnings = []

    def report(what, ratio, limit, status):
        """Points where ratio > 1: their status and one warning line."""
        over = finite & (ratio.max(axis=(1, 2)) > 1.0)
        if not np.any(over):
            return
        k = int(np.flatnonzero(over)[np.argmax(ratio.max(axis=(1, 2))[over])])
        i, a = np.unravel_index(int(np.argmax(ratio[k])), ratio[k].shape)
        pts = [labels[j] for j in np.flatnonzero(over)]
        shown = ", ".join(pts[:4]) + (", ..." if len(pts) > 4 else "")
        warnings.append(f"{what}: isolator {names[i]!r} {'xyz'[a]} deflection "
                        f"{u[k, i, a]:.4g} {length} against {limit[i, a]:.4g} {length} "
                        f"({100 * ratio[k, i, a]:.0f} %) at {labels[k]}; {len(pts)} of {P} "
                        f"points ({shown})")
        for j in np.flatnonzero(over):
            if not findings[j] or status == "beyond stroke":
                findings[j] = status

    stroke_u = deflection_u = nan
    if limits is not None:
        full = limits.broadcast(n)
        stroke = full.allowed_stroke
        allowed = full.allowed_deflection
        r_stroke = _ratio(u, stroke[None])
        r_allowed = _ratio(u, allowed[None])
        stroke_u = np.where(finite, r_stroke.max(axis=(1, 2)), np.nan)
        deflection_u = np.where(finite, r_allowed.max(axis=(1, 2)), np.nan)
        if "stroke" in checks:
            report("beyond the stroke", r_stroke, stroke, "beyond stroke")
        if "deflection" in checks:
            within = r_stroke <= 1.0
            report("beyond the allowed deflection (within the stroke)",
                   np.where(within, r_allowed, 0.0), allowed, "beyond stroke")
    validity_u = nan
    if "model" in checks:
        valid = validity_ranges(system, tolerance)
        r_valid = _ratio(u, valid[None])
        report(f"beyond the cubic HSLDS law's range (it differs from the exact three-spring "
               f"law by more than {100 * tolerance:g} %)", r_valid, valid, "beyond validity")
        validity_u = np.where(finite, r_valid.max(axis=(1, 2)), np.nan)
    if rot is not None and "model" in checks:
        big = np.abs(rot).max(axis=1)
        turned = np.isfinite(big) & (big > rotation_limit)
        validity_u = np.fmax(validity_u, big / rotation_limit)
        if np.any(turned):
            k = int(np.flatnonzero(turned)[np.argmax(big[turned])])
            pts = [labels[j] for j in np.flatnonzero(turned)]
            shown = ", ".join(pts[:4]) + (", ..." if len(pts) > 4 else "")
            warnings.append(f"rotation {big[k]:.3g} rad beyond {rotation_limit:g} rad, the "
                            f"small-rotation kinematics of paper Eq. 1, at {labels[k]}; "
                            f"{len(pts)} of {P} points ({shown})")
            for j in np.flatnonzero(turned):
                findings[j] = findings[j] or "beyond validity"
    return MotionCheck(tuple(findings), tuple(warnings), stroke_u, deflection_u, validity_u)


def _rebuild_limits(deflection, force, stroke, rated_load) -> IsolatorLimits:
    return IsolatorLimits(allowed_deflection=deflection, allowed_force=force,
                          allowed_stroke=stroke, rated_load=rated_load)
