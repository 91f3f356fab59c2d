"""TOML configuration files: a user's raft, its isolators, excitation, limits and analysis grid.

:func:`load_config` reads a file (or TOML text), checks every key and value first (a
:class:`ValueError` names the key path, e.g. ``isolators[3].law.z.type``, the value and
what is allowed), and only then builds the :class:`~hslds.model.system.System`.

Format (all lengths, forces ... in the units named by ``units``)::

    title = "..."                     # optional
    units = "SI"                      # or "paper" (the paper's dimensionless units)

    [body]                            # mass and inertia about the centre of gravity
    mass = 20000.0                    # [kg]
    inertia = [[..], [..], [..]]      # 3x3 tensor of paper Eq. (2) [kg m^2], or:
    moments = [Ixx, Iyy, Izz]         # [kg m^2]
    products = [Ixy, Ixz, Iyz]        # optional, Ixy = integral of x y dm (Eq. 2 signs)

    [isolator_models.NAME]            # optional shared settings, used by model = "NAME"
    law.x = { type = "linear", k = 1.0e6 }
    ...

    [[isolators]]                     # one table per isolator ...
    position = [x, y, z]              # upper end relative to the centre of gravity [m]
    euler_deg = [0, 30, 0]            # or orientation = 3x3 T_i (rows: isolator axes)
    law.x = { type = "linear", k = 1.0e6 }
    law.y = { type = "linear", k = 1.0e6 }
    law.z = { type = "hslds", k_z = 3.5e6, l_hat = 0.8, length = 0.06 }
    damping = [c_x, c_y, c_z]         # [N s/m], or one number for all three axes

    [layout]                          # ... or the paper's 8-isolator raft instead
    type = "paper-raft"
    l_hat = 0.8                       # plus H_z, D_r, xi, stiffness_ratio; SI also
                                      # k_z, l_c, b_c, h_c (standard_system_si)

    [excitation]                      # optional; harmonic, F cos(omega t)
    force = [Fx, Fy, Fz]              # [N]; moment = [Mx, My, Mz] [N m];
    point = [sx, sy, sz]              # point of application (adds M = s x F) [m]

    [limits]                          # optional, for hslds.inclination_check
    rated_load = 24500.0              # [N] per isolator
    allowed_deflection = [0.01, 0.01, 0.01]   # [m] per local axis, +-
    allowed_force = [2e4, 2e4, 4e4]   # [N] per local axis (total force)

    [axes]                            # optional: the ship's axes (default the paper's)
    forward = "+x"                    # body axis pointing to the bow (fore-aft)
    up = "+z"                         # body axis pointing up; roll turns about forward,
                                      # pitch about forward x up (starboard)

    [paper_units]                     # optional (SI): k_z, l_c, n_isolators
    [analysis.frequency]              # optional: start, stop, num, spacing, unit

Physics checks, before any analysis: what no real raft can be is an error naming the key
(principal moments violating ``I1 + I2 >= I3``, two isolators of one name); what is
formally valid but implausible is a warning in :attr:`Config.warnings`
(:func:`plausibility_warnings`: the mass, natural frequencies and static deflection
against the bands of resiliently mounted machinery in SI, the rated loads against
``m g``, the isolators' reach against the radius of gyration, the excitation point and
amplitude against the body's size).

See ``docs/model.md`` for the complete reference and ``examples/*.toml``.
"""

from __future__ import annotations

import difflib
import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._validation import describe
from .model import (
    CubicLaw,
    Excitation,
    Isolator,
    LinearLaw,
    PaperUnits,
    PolynomialLaw,
    RigidBody,
    SnubberLaw,
    System,
    ThreeSpringLaw,
    hslds_law,
    orientation_from_euler,
)
from .model.axes import AXIS_NAMES, PAPER_AXES, ShipAxes
from .model.body import check_principal_moments
from .model.limits import IsolatorLimits
from .model.system import UnitLabels
from .paper.raft import (
    eccentric_excitation,
    standard_system,
    standard_system_si,
    vertical_excitation,
)

__all__ = ["load_config", "Config", "IsolatorLimits", "AnalysisSettings", "LAW_TYPES"]

UNIT_SYSTEMS = ("SI", "paper")

#: law type -> (required keys, optional keys with defaults); "length" defaults only in
#: paper units (there the length unit is l_c = 1)
LAW_TYPES = {
    "linear": (("k",), {}),
    "cubic": (("k1", "k3"), {}),
    "polynomial": (("coefficients",), {}),
    "hslds": (("k_z", "l_hat"), {"stiffness_ratio": 1.0, "length": None}),
    "three-spring": (("k_v", "l_hat"), {"stiffness_ratio": 1.0, "length": None}),
    "snubber": (("k1", "gap", "k_snubber"), {"k3": 0.0}),
}

EXCITATION_TYPES = ("harmonic", "unbalance", "paper-vertical", "paper-eccentric")
LIMIT_KEYS = ("rated_load", "allowed_deflection", "allowed_stroke", "allowed_force")
_ORIENTATION_KEYS = ("orientation", "euler_deg", "euler_sequence")
_ISOLATOR_SETTINGS = ("law", "damping", "limits") + _ORIENTATION_KEYS


# ---------------------------------------------------------------- result objects
@dataclass(frozen=True, eq=False)
class AnalysisSettings:
    """Analysis settings of a configuration: the frequency grid.

    Attributes
    ----------
    omega : ndarray (F,)
        Angular excitation frequencies in the system's units: [rad/s] for SI
        configurations, the paper's ``Omega`` for paper-unit ones.
    spec : dict
        The grid as written in the file (``start``, ``stop``, ``num``, ``spacing``,
        ``unit``, or ``values``).
    """

    omega: np.ndarray
    spec: dict = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class Config:
    """A loaded configuration: the system and everything else the file describes.

    Attributes
    ----------
    system : System
    excitation : Excitation or None
    units : PaperUnits or None
        Scales to the paper's units (SI configurations only; ``None`` for paper units).
    unit_system : {"SI", "paper"}
    limits : IsolatorLimits or None
    analysis : AnalysisSettings or None
    title : str
    source : str
        The file path, or ``"<text>"``.
    layout : dict or None
        The ``[layout]`` parameters when the paper's raft was used.
    units_note : str
        How :attr:`units` was obtained (given, from the layout, or derived).
    isolator_names : tuple of str
    warnings : tuple of str
        What in the file is formally valid but implausible (empty when nothing is).
    axes_declared : bool
        Whether the file has an ``[axes]`` table (else the system has the paper's axes:
        y forward, z up); the axes themselves are ``system.axes``.
    """

    system: System
    excitation: Excitation | None
    units: PaperUnits | None
    unit_system: str
    limits: IsolatorLimits | None
    analysis: AnalysisSettings | None
    title: str = ""
    source: str = "<text>"
    layout: dict | None = None
    units_note: str = ""
    isolator_names: tuple = ()
    warnings: tuple = ()
    axes_declared: bool = False

    @property
    def omega(self) -> np.ndarray:
        """The analysis frequency grid [rad/s or Omega]; ValueError if none was given."""
        if self.analysis is None:
            raise ValueError(
                f"config {self.source}: has no [analysis.frequency] table, so no frequency "
                "grid; add one or pass frequencies explicitly"
            )
        return self.analysis.omega

    def __repr__(self):
        return (f"Config(title={self.title!r}, units={self.unit_system!r}, "
                f"system={self.system!r}, excitation={self.excitation!r})")


# ---------------------------------------------------------------- key checking helpers
def _err(path: str, msg: str) -> ValueError:
    return ValueError(f"config key '{path}' {msg}")


def _join(path: str, key) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else str(key)


def _check_keys(table, path: str, required=(), optional=()):
    """Unknown and missing keys of one table, before any value is read."""
    if not isinstance(table, dict):
        raise _err(path, f"= {describe(table)}: must be a table (TOML [section] or {{...}})")
    allowed = tuple(required) + tuple(optional)
    for key in table:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), allowed, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise _err(_join(path, key),
                       f"is not allowed{hint}: allowed keys here are "
                       + ", ".join(f"'{k}'" for k in allowed))
    for key in required:
        if key not in table:
            raise _err(_join(path, key), "is missing: the keys required here are "
                       + ", ".join(f"'{k}'" for k in required))


def _number(value, path: str, *, positive=False, nonneg=False, unit="") -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _err(path, f"= {describe(value)}: must be a number{unit}")
    v = float(value)
    if not math.isfinite(v):
        raise _err(path, f"= {v!r}: must be finite (no NaN or inf)")
    if positive and v <= 0:
        raise _err(path, f"= {v!r}: must be > 0{unit}")
    if nonneg and v < 0:
        raise _err(path, f"= {v!r}: must be >= 0{unit}")
    return v


def _vector(value, path: str, n: int | None = 3, *, nonneg=False, positive=False,
            scalar_ok=False, unit="") -> np.ndarray:
    if scalar_ok and not isinstance(value, list):
        v = _number(value, path, nonneg=nonneg, positive=positive, unit=unit)
        return np.full(n, v)
    what = f"a list of {n} numbers" if n else "a non-empty list of numbers"
    if scalar_ok:
        what = "a number or " + what
    if not isinstance(value, list) or (n is not None and len(value) != n) or len(value) == 0:
        raise _err(path, f"= {describe(value)}: must be {what}{unit}")
    return np.array([_number(x, _join(path, k), nonneg=nonneg, positive=positive, unit=unit)
                     for k, x in enumerate(value)])


def _matrix(value, path: str) -> np.ndarray:
    if not isinstance(value, list) or len(value) != 3 or not all(
            isinstance(r, list) and len(r) == 3 for r in value):
        raise _err(path, f"= {describe(value)}: must be a 3x3 matrix "
                         "(a list of three lists of three numbers)")
    return np.array([[_number(x, f"{path}[{i}][{j}]") for j, x in enumerate(r)]
                     for i, r in enumerate(value)])


def _string(value, path: str, choices=None) -> str:
    if not isinstance(value, str):
        raise _err(path, f"= {describe(value)}: must be a string")
    if choices is not None and value not in choices:
        raise _err(path, f"= {value!r}: must be one of " + ", ".join(f"'{c}'" for c in choices))
    return value


def _wrap(path: str, fn, *args, **kwargs):
    """Run a model constructor, re-raising its ValueError under the config key path."""
    try:
        return fn(*args, **kwargs)
    except ValueError as exc:
        raise _err(path, f"is invalid: {exc}") from None


# ---------------------------------------------------------------- section parsers
def _parse_body(tab, path, unit_system, *, optional_for_paper=False):
    _check_keys(tab, path, (), ("mass", "inertia", "moments", "products"))
    if "inertia" in tab and ("moments" in tab or "products" in tab):
        raise _err(_join(path, "inertia"),
                   "is given together with 'moments'/'products': give one of the two forms")
    if "products" in tab and "moments" not in tab:
        raise _err(_join(path, "moments"), "is missing: 'products' needs 'moments'")
    if unit_system == "paper" and optional_for_paper:
        mass = 1.0
        if "mass" in tab:
            mass = _number(tab["mass"], _join(path, "mass"), positive=True)
            if mass != 1.0:
                raise _err(_join(path, "mass"), f"= {mass!r}: must be 1 for the paper's raft "
                                                "in paper units (they fix m = 1)")
    else:
        if "mass" not in tab:
            raise _err(_join(path, "mass"), "is missing: it is required here [kg]")
        mass = _number(tab["mass"], _join(path, "mass"), positive=True, unit=" [kg]")
    if "inertia" in tab:
        J = _matrix(tab["inertia"], _join(path, "inertia"))
        ipath = _join(path, "inertia")
    elif "moments" in tab:
        mom = _vector(tab["moments"], _join(path, "moments"), positive=True, unit=" [kg m^2]")
        prod = (_vector(tab["products"], _join(path, "products"), unit=" [kg m^2]")
                if "products" in tab else np.zeros(3))
        Ixy, Ixz, Iyz = prod
        J = np.array([[mom[0], -Ixy, -Ixz], [-Ixy, mom[1], -Iyz], [-Ixz, -Iyz, mom[2]]])
        ipath = _join(path, "moments")
    elif unit_system == "paper" and optional_for_paper:
        J = np.eye(3)
        ipath = path
    else:
        raise _err(_join(path, "inertia"),
                   "is missing: give 'inertia' (3x3) or 'moments' (and optional 'products')")
    _check_principal_moments(J, ipath)
    return mass, J, ipath


def _check_principal_moments(J, path):
    """No body has principal moments with I1 + I2 < I3: refused under the key path before
    anything is built (the check is the model's, :func:`hslds.model.body.
    check_principal_moments`)."""
    if not np.allclose(J, J.T, rtol=0, atol=1e-12 * max(np.max(np.abs(J)), 1e-300)):
        return  # RigidBody names the asymmetry
    if np.linalg.eigvalsh(0.5 * (J + J.T))[0] <= 0:
        return  # RigidBody names the indefinite tensor
    try:
        check_principal_moments(J)
    except ValueError as exc:
        raise _err(path, str(exc).removeprefix("parameter 'inertia' ")) from None


def _parse_law(tab, path, unit_system):
    if not isinstance(tab, dict):
        raise _err(path, f"= {describe(tab)}: must be a table with 'type' and the law's "
                         "parameters, e.g. {{ type = \"linear\", k = 1e6 }}")
    if "type" not in tab:
        raise _err(_join(path, "type"), "is missing: must be one of "
                   + ", ".join(f"'{t}'" for t in LAW_TYPES))
    kind = _string(tab["type"], _join(path, "type"), LAW_TYPES)
    required, optional = LAW_TYPES[kind]
    required = list(required)
    if "length" in optional and unit_system == "SI":
        # the length unit of the nonlinear term has no SI default
        if "length" not in tab:
            raise _err(_join(path, "length"),
                       f"is missing: in SI units the '{kind}' law needs its length unit [m] "
                       "(the paper's l_c; for a real mechanism h = L0 sqrt(1 - l_hat^2))")
        required.append("length")
    _check_keys(tab, path, ["type", *required], [k for k in optional if k not in required])

    def num(key, **kw):
        if key not in tab:
            return optional[key] if optional[key] is not None else 1.0
        return _number(tab[key], _join(path, key), **kw)

    if kind == "linear":
        law = _wrap(path, LinearLaw, num("k"))
        static = law.coefficients[0]
    elif kind == "cubic":
        law = _wrap(path, CubicLaw, num("k1"), num("k3"))
        static = law.coefficients[0]
    elif kind == "polynomial":
        c = _vector(tab["coefficients"], _join(path, "coefficients"), None)
        law = _wrap(_join(path, "coefficients"), PolynomialLaw, tuple(c))
        static = c[0]
    elif kind == "hslds":
        lp = _join(path, "l_hat")
        l_hat = num("l_hat")
        if not 0.0 < l_hat <= 1.0:
            raise _err(lp, f"= {l_hat!r}: must be in (0, 1] (2/3 is QZS, 1 the linear ELS)")
        k_z = num("k_z", positive=True)
        law = _wrap(path, hslds_law, l_hat, k_z, num("length", positive=True),
                    num("stiffness_ratio", nonneg=True))
        static = k_z
    elif kind == "three-spring":
        l_hat = num("l_hat")
        if not 0.0 < l_hat <= 1.0:
            raise _err(_join(path, "l_hat"), f"= {l_hat!r}: must be in (0, 1]")
        k_v = num("k_v", positive=True)
        law = _wrap(path, ThreeSpringLaw, k_v, l_hat, num("stiffness_ratio", nonneg=True),
                    num("length", positive=True))
        static = k_v
    else:  # snubber
        law = _wrap(path, SnubberLaw, num("k1"), num("k3"), num("gap", positive=True),
                    num("k_snubber", nonneg=True))
        static = law.k1
    return law, float(static)


def _parse_law_table(tab, path, unit_system):
    if not isinstance(tab, dict):
        raise _err(path, f"= {describe(tab)}: must be a table with one law per local axis "
                         "'x', 'y', 'z'")
    _check_keys(tab, path, ("x", "y", "z"))
    parsed = [_parse_law(tab[a], _join(path, a), unit_system) for a in "xyz"]
    return tuple(p[0] for p in parsed), np.array([p[1] for p in parsed])


def _parse_orientation(tab, path):
    """Orientation keys of an isolator (or model) table; None if absent."""
    if "orientation" in tab and ("euler_deg" in tab or "euler_sequence" in tab):
        raise _err(_join(path, "orientation"),
                   "is given together with 'euler_deg': give one of the two forms")
    if "euler_sequence" in tab and "euler_deg" not in tab:
        raise _err(_join(path, "euler_deg"), "is missing: 'euler_sequence' needs 'euler_deg'")
    if "orientation" in tab:
        T = _matrix(tab["orientation"], _join(path, "orientation"))
        from .model.isolator import _check_rotation

        return _wrap(_join(path, "orientation"), _check_rotation, T)
    if "euler_deg" in tab:
        ang = _vector(tab["euler_deg"], _join(path, "euler_deg"), unit=" [deg]")
        seq = _string(tab.get("euler_sequence", "xyz"), _join(path, "euler_sequence"))
        return _wrap(_join(path, "euler_sequence"), orientation_from_euler, ang, seq)
    return None


def _parse_limits(tab, path):
    _check_keys(tab, path, (), LIMIT_KEYS)
    out = {}
    if "rated_load" in tab:
        out["rated_load"] = _number(tab["rated_load"], _join(path, "rated_load"), positive=True)
    for key in ("allowed_deflection", "allowed_stroke", "allowed_force"):
        if key in tab:
            out[key] = _vector(tab[key], _join(path, key), positive=True, scalar_ok=True)
    if "allowed_stroke" in out and "allowed_deflection" in out and np.any(
            out["allowed_stroke"] < out["allowed_deflection"]):
        raise _err(_join(path, "allowed_stroke"),
                   f"= {out['allowed_stroke'].tolist()}: must be >= allowed_deflection "
                   f"{out['allowed_deflection'].tolist()} on every axis")
    return out


def _parse_isolator_settings(tab, path, unit_system):
    """law, damping, orientation, limits of an isolator or model table (partial)."""
    out = {"_path": path}
    if "law" in tab:
        out["law"] = _parse_law_table(tab["law"], _join(path, "law"), unit_system)
    if "damping" in tab:
        out["damping"] = _vector(tab["damping"], _join(path, "damping"), nonneg=True,
                                 scalar_ok=True)
    T = _parse_orientation(tab, path)
    if T is not None:
        out["orientation"] = T
    if "limits" in tab:
        out["limits"] = _parse_limits(tab["limits"], _join(path, "limits"))
    return out


def _parse_isolators(doc, unit_system):
    models = {}
    mtab = doc.get("isolator_models", {})
    if not isinstance(mtab, dict):
        raise _err("isolator_models", f"= {describe(mtab)}: must be a table of named tables")
    for name, m in mtab.items():
        mp = _join("isolator_models", name)
        _check_keys(m, mp, (), _ISOLATOR_SETTINGS)
        models[name] = _parse_isolator_settings(m, mp, unit_system)
    lst = doc["isolators"]
    if not isinstance(lst, list) or len(lst) == 0 or not all(isinstance(t, dict) for t in lst):
        raise _err("isolators", f"= {describe(lst)}: must be a non-empty array of tables "
                                "([[isolators]] entries)")
    parsed = []
    for i, tab in enumerate(lst):
        path = _join("isolators", i)
        _check_keys(tab, path, ("position",), ("name", "model") + _ISOLATOR_SETTINGS)
        pos = _vector(tab["position"], _join(path, "position"), unit=" [m]")
        name = _string(tab["name"], _join(path, "name")) if "name" in tab else f"{i + 1}"
        own = _parse_isolator_settings(tab, path, unit_system)
        base = {}
        if "model" in tab:
            mname = _string(tab["model"], _join(path, "model"))
            if mname not in models:
                raise _err(_join(path, "model"),
                           f"= {mname!r}: must name a table under [isolator_models]; defined: "
                           + (", ".join(f"'{k}'" for k in models) or "none"))
            base = models[mname]
        merged = {**base, **{k: v for k, v in own.items() if k != "_path"}}
        if "limits" in base and "limits" in own:
            merged["limits"] = {**base["limits"], **own["limits"]}
        if "law" not in merged:
            raise _err(_join(path, "law"), "is missing: give 'law' here or in the model")
        for other in parsed:
            if other["name"] == name:
                raise _err(_join(path, "name"), f"= {name!r}: {other['path']} has that name "
                           "already (default names are the positions in the list, 1, 2, ...); "
                           "isolator names must be unique")
        parsed.append({"position": pos, "name": name, "path": path, **merged})
    unused = set(models) - {t.get("model") for t in lst}
    if unused:
        raise _err(_join("isolator_models", sorted(unused)[0]),
                   "is defined but no isolator uses it (model = \"...\"): remove it or use it")
    return parsed


def _parse_layout(tab, doc, unit_system):
    path = "layout"
    geom = ("l_hat", "H_z", "D_r", "xi", "stiffness_ratio")
    si_keys = ("k_z", "l_c", "b_c", "h_c")
    if unit_system == "SI":
        _check_keys(tab, path, ("type", "l_hat") + si_keys, geom[1:])
    else:
        _check_keys(tab, path, ("type", "l_hat"), geom[1:])
    _string(tab["type"], _join(path, "type"), ("paper-raft",))
    p = {"l_hat": _number(tab["l_hat"], _join(path, "l_hat")),
         "H_z": _number(tab.get("H_z", 1.0), _join(path, "H_z"), nonneg=True),
         "D_r": _number(tab.get("D_r", 0.5), _join(path, "D_r"), nonneg=True),
         "xi": _number(tab.get("xi", 0.06), _join(path, "xi"), nonneg=True),
         "stiffness_ratio": _number(tab.get("stiffness_ratio", 1.0),
                                    _join(path, "stiffness_ratio"), nonneg=True)}
    if not 0.0 < p["l_hat"] <= 1.0:
        raise _err(_join(path, "l_hat"),
                   f"= {p['l_hat']!r}: must be in (0, 1] (2/3 is QZS, 1 the linear ELS)")
    if p["D_r"] > 1.0:
        raise _err(_join(path, "D_r"), f"= {p['D_r']!r}: must be in [0, 1]")
    if unit_system == "SI":
        for k in si_keys:
            p[k] = _number(tab[k], _join(path, k), positive=(k != "h_c"), nonneg=True,
                           unit=" [N/m]" if k == "k_z" else " [m]")
    if "isolator_models" in doc:
        raise _err("isolator_models", "is not allowed with [layout]: the paper's raft "
                                      "defines its own isolators")
    return p


def _parse_axes(tab):
    path = "axes"
    _check_keys(tab, path, ("forward", "up"))
    for key in ("forward", "up"):
        _string(tab[key], _join(path, key), AXIS_NAMES)
    try:
        return ShipAxes(tab["forward"], tab["up"])
    except ValueError as exc:
        key = "up" if "'axes.up'" in str(exc) else "forward"
        raise _err(_join(path, key), f"= {tab[key]!r}: " + str(exc).split(": ", 1)[-1]
                   ) from None


def _parse_excitation(tab, unit_system):
    path = "excitation"
    if not isinstance(tab, dict):
        raise _err(path, f"= {describe(tab)}: must be a table")
    kind = _string(tab.get("type", "harmonic"), _join(path, "type"), EXCITATION_TYPES)
    if kind == "harmonic":
        _check_keys(tab, path, (), ("type", "force", "moment", "point"))
        if "force" not in tab and "moment" not in tab:
            raise _err(_join(path, "force"), "is missing: give 'force' and/or 'moment'")
        F = _vector(tab.get("force", [0.0, 0.0, 0.0]), _join(path, "force"))
        M = _vector(tab.get("moment", [0.0, 0.0, 0.0]), _join(path, "moment"))
        s = None
        if "point" in tab:
            s = _vector(tab["point"], _join(path, "point"))
            M = M + np.cross(s, F)
        return _wrap(path, Excitation, force=F, moment=M), s
    if kind == "unbalance":
        _check_keys(tab, path, ("type", "unbalance", "axis"), ("point", "phase_deg"))
        me = _number(tab["unbalance"], _join(path, "unbalance"), positive=True,
                     unit=" [kg m]")
        axis = _string(tab["axis"], _join(path, "axis"), ("x", "y", "z"))
        s = _vector(tab.get("point", [0.0, 0.0, 0.0]), _join(path, "point"))
        ph = _number(tab.get("phase_deg", 0.0), _join(path, "phase_deg"))
        return _wrap(path, Excitation.rotating_unbalance, me, axis, s, ph), s
    if unit_system != "paper":
        raise _err(_join(path, "type"), f"= {kind!r}: the paper's excitations need "
                                        "units = \"paper\"")
    if kind == "paper-vertical":
        _check_keys(tab, path, ("type",), ("f_z",))
        return _wrap(path, vertical_excitation,
                     _number(tab.get("f_z", 0.01), _join(path, "f_z"), positive=True)), None
    _check_keys(tab, path, ("type",), ("f_x", "f_y", "f_z", "eccentricity"))
    kw = {k: _number(tab[k], _join(path, k)) for k in ("f_x", "f_y", "f_z") if k in tab}
    if "eccentricity" in tab:
        kw["eccentricity"] = _vector(tab["eccentricity"], _join(path, "eccentricity"))
    return _wrap(path, eccentric_excitation, **kw), None


def _parse_analysis(tab, unit_system, units):
    path = "analysis"
    _check_keys(tab, path, ("frequency",))
    ft = tab["frequency"]
    fp = _join(path, "frequency")
    units_allowed = ("Hz", "rad/s", "Omega") if unit_system == "SI" else ("Omega",)
    if isinstance(ft, dict) and "values" in ft:
        _check_keys(ft, fp, ("values",), ("unit",))
        vals = _vector(ft["values"], _join(fp, "values"), None, positive=True)
        spec = {"values": vals.tolist()}
    else:
        _check_keys(ft, fp, ("start", "stop", "num"), ("spacing", "unit"))
        start = _number(ft["start"], _join(fp, "start"), positive=True)
        stop = _number(ft["stop"], _join(fp, "stop"), positive=True)
        if stop <= start:
            raise _err(_join(fp, "stop"), f"= {stop!r}: must be > start = {start!r}")
        num = ft["num"]
        if isinstance(num, bool) or not isinstance(num, int) or not 1 <= num <= 1_000_000:
            raise _err(_join(fp, "num"),
                       f"= {describe(num)}: must be an integer from 1 to 1000000")
        spacing = _string(ft.get("spacing", "linear"), _join(fp, "spacing"),
                          ("linear", "log"))
        vals = (np.geomspace(start, stop, num) if spacing == "log"
                else np.linspace(start, stop, num))
        spec = {"start": start, "stop": stop, "num": num, "spacing": spacing}
    unit = _string(ft.get("unit", "Hz" if unit_system == "SI" else "Omega"),
                   _join(fp, "unit"), units_allowed)
    spec["unit"] = unit
    if unit == "Hz":
        omega = 2 * np.pi * vals
    elif unit == "rad/s" or unit_system == "paper":
        omega = vals
    else:  # Omega in an SI configuration
        if units is None:
            raise _err(_join(fp, "unit"), "= 'Omega': needs paper units ([paper_units])")
        omega = vals * units.omega_n
    return AnalysisSettings(np.asarray(omega, dtype=float), spec)


def _limits_arrays(parsed_global, per_isolator, n):
    """Combine [limits] with per-isolator overrides into IsolatorLimits (or None)."""
    if parsed_global is None and not any(per_isolator):
        return None
    g = parsed_global or {}
    rl = np.empty(n)
    de = np.empty((n, 3))
    st = np.empty((n, 3))
    fo = np.empty((n, 3))
    for i in range(n):
        own, path = per_isolator[i] if per_isolator[i] else ({}, _join("isolators", i))
        d = {**g, **own}
        for key in ("rated_load", "allowed_deflection", "allowed_force"):
            if key not in d:
                where = _join(path, f"limits.{key}") if per_isolator[i] else f"limits.{key}"
                raise _err(where, "is missing: give it in [limits]"
                           + (" or in this isolator's limits" if per_isolator[i] else ""))
        rl[i] = d["rated_load"]
        de[i] = d["allowed_deflection"]
        st[i] = d.get("allowed_stroke", d["allowed_deflection"])
        fo[i] = d["allowed_force"]
        if np.any(st[i] < de[i]):
            raise _err(_join(path, "limits.allowed_stroke"),
                       f"= {st[i].tolist()}: must be >= allowed_deflection {de[i].tolist()}")
    return IsolatorLimits(allowed_deflection=de, allowed_force=fo, allowed_stroke=st,
                          rated_load=rl)


# ---------------------------------------------------------------- entry point
def _read(path_or_text):
    if isinstance(path_or_text, os.PathLike):
        p = Path(path_or_text)
    elif isinstance(path_or_text, str):
        text = path_or_text
        looks_like_path = "\n" not in text and ("=" not in text or text.endswith(".toml"))
        if not looks_like_path:
            return text, "<text>"
        p = Path(text)
    else:
        raise ValueError(f"parameter 'path_or_text' = {describe(path_or_text)}: must be a "
                         "path to a TOML file or TOML text")
    if not p.is_file():
        raise ValueError(f"parameter 'path_or_text' = {str(p)!r}: no such file")
    return p.read_text(encoding="utf-8"), str(p)


def load_config(path_or_text) -> Config:
    """Load and validate a TOML configuration (file path or TOML text).

    Parameters
    ----------
    path_or_text : str, path-like or dict
        A path to a ``.toml`` file, the TOML text itself, or the parsed document.

    Returns
    -------
    Config
        The :class:`~hslds.model.system.System` and the file's excitation, units,
        limits and analysis grid.

    Raises
    ------
    ValueError
        For a TOML syntax error, or any unknown, missing or invalid key: the message
        names the key path (``isolators[3].law.z.type``), the value and what is
        allowed. Everything is checked before the system is built.

    Notes
    -----
    The model is paper Eq. (1)-(2) (:class:`~hslds.model.system.System`); the
    ``paper-raft`` layout is Table 1 with PHYSICS.md §1 conventions
    (:func:`~hslds.paper.raft.standard_system`, ``standard_system_si``).
    """
    if isinstance(path_or_text, dict):  # an already parsed document (hslds study files)
        doc, source = path_or_text, "<dict>"
    else:
        text, source = _read(path_or_text)
        try:
            doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"config {source}: is not valid TOML: {exc}") from None
    try:
        return _build(doc, source)
    except ValueError as exc:
        if source not in ("<text>", "<dict>"):
            raise ValueError(f"{source}: {exc}") from None
        raise


def _build(doc, source) -> Config:
    top = ("title", "units", "body", "isolators", "isolator_models", "layout", "excitation",
           "limits", "paper_units", "analysis", "axes")
    _check_keys(doc, "", ("units",), top[:1] + top[2:])
    unit_system = _string(doc["units"], "units", UNIT_SYSTEMS)
    title = _string(doc["title"], "title") if "title" in doc else ""
    if ("isolators" in doc) == ("layout" in doc):
        raise _err("isolators", "and 'layout': exactly one must be given (an explicit "
                                "[[isolators]] list or a [layout] of the paper's raft)")
    if "paper_units" in doc and unit_system != "SI":
        raise _err("paper_units", "is only allowed with units = \"SI\"")

    # ---- parse and check everything first; nothing is built until all of it passed
    layout = iso_specs = None
    if "layout" in doc:
        layout = _parse_layout(doc["layout"], doc, unit_system)
        body_tab = doc.get("body", {}) if unit_system == "paper" else doc.get("body")
        if body_tab is None:
            raise _err("body", "is missing: the SI paper-raft layout needs [body] mass and "
                               "inertia")
        mass, J, ipath = _parse_body(body_tab, "body", unit_system, optional_for_paper=True)
        n_iso = 8
        per_iso = [None] * n_iso
        names = tuple(str(i) for i in range(1, 9))
    else:
        if "body" not in doc:
            raise _err("body", "is missing: it is required (mass and inertia)")
        mass, J, ipath = _parse_body(doc["body"], "body", unit_system)
        iso_specs = _parse_isolators(doc, unit_system)
        n_iso = len(iso_specs)
        per_iso = [(s["limits"], s["path"]) if "limits" in s else None for s in iso_specs]
        names = tuple(s["name"] for s in iso_specs)
    axes = _parse_axes(doc["axes"]) if "axes" in doc else PAPER_AXES
    excitation, point = (_parse_excitation(doc["excitation"], unit_system)
                         if "excitation" in doc else (None, None))
    glim = _parse_limits(doc["limits"], "limits") if "limits" in doc else None
    limits = _limits_arrays(glim, per_iso, n_iso)
    pu = None
    if "paper_units" in doc:
        if layout is not None:
            raise _err("paper_units", "is not allowed with the SI paper-raft layout: its "
                                      "units follow from layout.k_z and layout.l_c")
        pt = doc["paper_units"]
        _check_keys(pt, "paper_units", ("k_z", "l_c"), ("n_isolators",))
        pu = {"k_z": _number(pt["k_z"], "paper_units.k_z", positive=True, unit=" [N/m]"),
              "l_c": _number(pt["l_c"], "paper_units.l_c", positive=True, unit=" [m]"),
              "n_isolators": n_iso}
        if "n_isolators" in pt:
            n = pt["n_isolators"]
            if isinstance(n, bool) or not isinstance(n, int) or n < 1:
                raise _err("paper_units.n_isolators",
                           f"= {describe(n)}: must be a positive integer")
            pu["n_isolators"] = n
    units, units_note = _units(unit_system, mass, layout, pu, iso_specs)
    analysis = (_parse_analysis(doc["analysis"], unit_system, units)
                if "analysis" in doc else None)

    # ---- build
    body = _wrap(ipath, RigidBody, mass, J)
    if layout is not None:
        if unit_system == "SI":
            system, _ = _wrap("layout", standard_system_si, mass, J, layout["k_z"],
                              layout["l_c"], layout["b_c"], layout["h_c"],
                              layout["l_hat"], layout["H_z"], layout["D_r"], layout["xi"],
                              stiffness_ratio=layout["stiffness_ratio"])
            if axes != system.axes:
                system = System(system.body, system.isolators, units=system.units, axes=axes)
        else:
            std = _wrap("layout", standard_system, layout["l_hat"], layout["H_z"],
                        layout["D_r"], layout["xi"],
                        stiffness_ratio=layout["stiffness_ratio"])
            system = (std if np.array_equal(J, np.eye(3)) and axes == std.axes
                      else System(body, std.isolators, units=std.units, axes=axes))
    else:
        isolators = [
            _wrap(spec["path"], Isolator, spec["position"],
                  damping=spec.get("damping", np.zeros(3)),
                  orientation=spec.get("orientation"), laws=spec["law"][0])
            for spec in iso_specs
        ]
        labels = (UnitLabels.si() if unit_system == "SI"
                  else UnitLabels.paper(len(isolators)))
        system = _wrap("isolators", System, body, isolators, units=labels, axes=axes)
    if layout is not None:
        k_static = (layout["k_z"] if unit_system == "SI" else 1.0 / 8) * np.ones((8, 3))
    else:
        k_static = np.array([spec["law"][1] for spec in iso_specs])
    warnings = plausibility_warnings(
        system, static_stiffness=k_static, excitation=excitation, point=point, limits=limits,
        omega=analysis.omega if analysis is not None else None, si=unit_system == "SI",
        inertia_key=ipath)
    return Config(system=system, excitation=excitation, units=units, unit_system=unit_system,
                  limits=limits, analysis=analysis, title=title, source=source,
                  layout=layout, units_note=units_note, isolator_names=names,
                  axes_declared="axes" in doc, warnings=warnings)


STANDARD_GRAVITY = 9.80665  # [m/s^2]

#: bands outside which a value is implausible for machinery on resilient mounts (SI)
PLAUSIBLE = {
    "mass": (0.01, 1.0e7),                 # [kg]
    "frequency": (0.05, 200.0),            # [Hz], the highest natural frequency
    "static_deflection": (1.0e-4, 0.5),    # [m], m g / vertical static stiffness
    "rated_load_ratio": 0.05,              # |sum of rated loads / m g - 1|
    "gyration_ratio": 20.0,                # isolator reach against radius of gyration
    "point_ratio": 3.0,                    # excitation point against the body's extent
}


def plausibility_warnings(system, *, static_stiffness=None, excitation=None, point=None,
                          limits=None, omega=None, si=None, inertia_key="body.inertia"):
    """What is formally valid but physically implausible about a raft: warnings.

    Parameters
    ----------
    system : System
    static_stiffness : array (N, 3), optional
        Static (rated-point, secant) stiffness of each isolator axis [N/m]; default the
        tangent stiffness at rest (zero for QZS, so the static checks are skipped there).
    excitation : Excitation, optional
    point : array (3,), optional
        Point of application of the excitation [m].
    limits : IsolatorLimits, optional
        Its rated loads are compared with the weight (SI).
    omega : array, optional
        The analysis frequencies [rad/s] (for an unbalance, whose force grows as omega^2).
    si : bool, optional
        SI units (default from ``system.units``): enables the checks of magnitudes
        (mass, Hz, m g); the others hold in any consistent units.

    Returns
    -------
    tuple of str
        Each names the configuration key concerned, the value, and what was expected.

    Notes
    -----
    Checks (:data:`PLAUSIBLE`): the mass; the highest natural frequency of the system
    linearised at rest (positions typed in millimetres put rotational modes at kHz);
    the static deflection under the weight (a mass typed in tonnes gives micrometres);
    the rated loads against ``m g``; the isolators' reach against the body's radius of
    gyration; the excitation point against the body's extent; the static response to
    the excitation amplitude against the body's extent and the small rotations of Eq. 1.
    """
    import numpy as np

    si = system.units.is_si if si is None else si
    out = []
    m = float(system.body.mass)
    J = system.body.inertia
    r = system.positions
    reach = float(np.max(np.linalg.norm(r, axis=1)))
    gyration = float(np.sqrt(np.max(np.linalg.eigvalsh(J)) / m))
    extent = max(reach, gyration)
    B, T = system.arrays[0], system.arrays[1]
    if static_stiffness is None:
        k_static = np.array([[law.linear_stiffness for law in iso.laws]
                             for iso in system.isolators])
    else:
        k_static = np.asarray(static_stiffness, dtype=float)
    up = system.axes.up_vector
    if si:
        lo, hi = PLAUSIBLE["mass"]
        if not lo <= m <= hi:
            out.append(f"config key 'body.mass' = {m:.6g} kg is implausible for machinery on "
                       f"isolators ({lo:g} kg to {hi:g} kg): is it in kg?")
    if reach > PLAUSIBLE["gyration_ratio"] * gyration or (
            gyration > PLAUSIBLE["gyration_ratio"] * reach):
        out.append(f"config keys 'isolators[*].position' reach {reach:.4g} from the centre "
                   f"of gravity but the body's radius of gyration (from '{inertia_key}' and "
                   f"the mass) is {gyration:.4g}: positions and inertia disagree by more "
                   f"than {PLAUSIBLE['gyration_ratio']:g}x; are they in the same units (m, "
                   "kg m^2)?")
    try:
        f = system.linearised().frequencies
    except (ValueError, np.linalg.LinAlgError):
        f = None
    if f is not None and np.all(np.isfinite(f)):
        top = float(np.max(np.abs(f)))
        if si:
            lo, hi = PLAUSIBLE["frequency"]
            hz = top / (2 * np.pi)
            if not lo <= hz <= hi:
                out.append(f"the highest natural frequency is {hz:.4g} Hz, outside {lo:g} to "
                           f"{hi:g} Hz for resiliently mounted machinery: check the units of "
                           "'body.mass', 'body.inertia' / 'body.moments' (kg, kg m^2), the "
                           "positions (m, not mm) and the stiffnesses (N/m)")
        elif not 1e-3 <= top <= 1e3:
            out.append(f"the highest natural frequency is Omega = {top:.4g} (paper units: "
                       "the paper's raft has Omega about 1): check the stiffnesses and inertia")
    K6 = np.einsum("naj,na,nak->jk", B, k_static, B)
    K3 = np.einsum("nab,na,nac->bc", T, k_static, T)
    k_up = float(up @ K3 @ up)
    if si and k_up > 0:
        sag = m * STANDARD_GRAVITY / k_up
        lo, hi = PLAUSIBLE["static_deflection"]
        if not lo <= sag <= hi:
            out.append(f"the static deflection under the weight, m g / k = {sag:.4g} m (k the "
                       f"vertical static stiffness of all isolators, {k_up:.4g} N/m), is "
                       f"outside {1e3 * lo:g} mm to {hi:g} m for resilient mounts: is "
                       "'body.mass' in kg (not t) and the stiffness in N/m?")
    if si and limits is not None and limits.rated_load is not None:
        rated = np.broadcast_to(np.asarray(limits.rated_load, dtype=float),
                                (system.n_isolators,))
        # each rated load acts along its isolator's own z axis; its share along "up"
        carried = float(np.sum(rated * (T[:, 2, :] @ up)))
        weight = m * STANDARD_GRAVITY
        ratio = carried / weight
        if abs(ratio - 1.0) > PLAUSIBLE["rated_load_ratio"]:
            out.append(f"config key 'limits.rated_load': the isolators' rated loads carry "
                       f"{carried:.6g} N vertically but the weight m g is {weight:.6g} N "
                       f"(ratio {ratio:.4g}); the rated position q = 0 is then not the "
                       "equilibrium under the weight: check 'body.mass' (kg) and "
                       "'limits.rated_load' (N per isolator)")
    if point is not None:
        dist = float(np.linalg.norm(point))
        if dist > PLAUSIBLE["point_ratio"] * extent:
            out.append(f"config key 'excitation.point' is {dist:.4g} from the centre of "
                       f"gravity, {dist / extent:.3g} times the body's extent ({extent:.4g}: "
                       "the isolators' reach or the radius of gyration): is it in the "
                       "configuration's length unit?")
    if excitation is not None:
        amp = np.abs(excitation.amplitude)
        if excitation.frequency_power > 0:
            amp = amp * (float(np.max(omega)) ** excitation.frequency_power
                         if omega is not None and len(omega) else 0.0)
        if np.any(amp > 0):
            q = np.linalg.lstsq(K6, amp, rcond=1e-12)[0] if np.any(K6) else None
            if q is not None and np.all(np.isfinite(q)):
                move = float(np.linalg.norm(q[:3]))
                turn = float(np.max(np.abs(q[3:])))
                if move > extent or turn > 1.0:
                    out.append(f"config key 'excitation': its amplitude ({_magnitudes(amp)}) "
                               f"would statically move the body by {move:.4g} and turn it by "
                               f"{turn:.3g} rad (static stiffness of the isolators), more "
                               f"than the body's size {extent:.4g}: is the force in the "
                               "configuration's unit (N)?")
            if si and np.max(amp[:3]) > 10 * m * STANDARD_GRAVITY:
                out.append(f"config key 'excitation.force': amplitude {np.max(amp[:3]):.4g} N "
                           f"is {np.max(amp[:3]) / (m * STANDARD_GRAVITY):.3g} times the "
                           "weight m g")
    return tuple(out)


def _magnitudes(amp) -> str:
    return (f"|F| up to {float(np.max(amp[:3])):.4g}, |M| up to "
            f"{float(np.max(amp[3:])):.4g}")


def _units(unit_system, mass, layout, pu, iso_specs):
    """PaperUnits of an SI configuration and a note saying where they came from."""
    if unit_system != "SI":
        return None, "paper units: the configuration is dimensionless"
    if layout is not None:
        units = _wrap("layout", PaperUnits, mass, layout["k_z"], layout["l_c"], 8)
        return units, "from [layout] k_z and l_c (omega_n = sqrt(8 k_z / m))"
    if pu is not None:
        units = _wrap("paper_units", PaperUnits, mass, pu["k_z"], pu["l_c"],
                      pu["n_isolators"])
        return units, "given in [paper_units]"
    # derived: mean static vertical stiffness per isolator (the law's rated-point
    # stiffness projected on global z) and the half x-span of the isolators
    k_vert = float(np.mean([np.sum(s["law"][1] * s.get("orientation", np.eye(3))[:, 2] ** 2)
                            for s in iso_specs]))
    l_c = float(np.max(np.abs([s["position"][0] for s in iso_specs])))
    n = len(iso_specs)
    if k_vert > 0 and l_c > 0:
        return PaperUnits(mass, k_vert, l_c, n), (
            "derived (no [paper_units]): k_z = mean static vertical stiffness per isolator "
            f"= {k_vert:.6g} N/m, l_c = largest |x| of an isolator = {l_c:.6g} m, N = {n}")
    return None, ("none: no [paper_units], and no positive vertical static stiffness or "
                  "x-span to derive them from")
