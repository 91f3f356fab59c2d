"""An optimisation problem as a TOML file (``hslds optimize OPT.toml``).

Format (see ``examples/optimize_paper_raft.toml``)::

    title = "..."
    system = "paper_raft.toml"        # the configuration the variables modify (a path
                                      # relative to this file); its [excitation], [limits]
                                      # and frequency unit are the problem's

    [variables]                       # name = { low, high[, type = "integer"][, path] }
    l_hat = { low = 0.7, high = 1.0 } # path: the configuration key the value goes to
    H_z = { low = 0.0, high = 1.5 }   # (default "layout.NAME" for a paper-raft layout)
    xi_step = { choices = [0.04, 0.06, 0.08], path = "layout.xi" }

    [search]                          # all optional
    budget = 1000
    seed = 0
    population = 40
    weights = [1.0, 1.0]              # the design the report details: DesignFront.best

    [[objectives]]                    # each a factory of hslds.design, by type
    type = "band-transmissibility"    # band = [low, high], unit = "Hz" | "rad/s" | "Omega"
    band = [1.25, 2.5]                # directions, statistic, points, method, protocols
    [[objectives]]
    type = "swing-deflection"         # rules, axes
    [[constraints]]
    type = "inclination-check"        # rules; the configuration's [limits]
    [[constraints]]
    type = "stroke"                   # any objective type with at_most = value (or
    at_most = 0.2                     # at_least) is a constraint

Types: ``band-transmissibility``, ``onset-frequency``, ``swing-deflection``,
``isolator-utilisation``, ``inclination-check``, ``stroke``, ``modes-outside``.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._validation import describe
from .objectives import (
    at_least,
    at_most,
    band_transmissibility,
    inclination_margin,
    isolator_utilisation,
    natural_frequencies_outside,
    onset_frequency,
    stroke,
    swing_deflection,
)
from .template import ConfigTemplate
from .variables import Choice, Integer, Real

__all__ = ["Problem", "load_problem", "FUNCTION_TYPES"]

FUNCTION_TYPES = ("band-transmissibility", "onset-frequency", "swing-deflection",
                  "isolator-utilisation", "inclination-check", "stroke", "modes-outside")
_TOP = ("title", "system", "variables", "search", "objectives", "constraints")
_SEARCH = ("budget", "seed", "population", "weights", "scheduler")


def _err(path, msg):
    return ValueError(f"problem key '{path}' {msg}")


@dataclass
class Problem:
    """What :func:`load_problem` read: the arguments of :func:`hslds.optimize_design`."""

    title: str
    source: str
    config_path: Path
    template: ConfigTemplate
    variables: dict
    objectives: dict
    constraints: dict
    budget: int = 1000
    seed: int = 0
    population: int | None = None
    weights: list | None = None
    scheduler: object = None
    config: object = None
    frequency_scale: float = 1.0
    frequency_unit: str = ""
    notes: list = field(default_factory=list)


class ConfigExcitation:
    """The excitation of a design's configuration (picklable ``excitation(**design)``)."""

    def __init__(self, template: ConfigTemplate):
        self.template = template
        self.__qualname__ = f"excitation of {template.source}"

    def __call__(self, **design):
        exc = self.template.config(design).excitation
        if exc is None:
            raise ValueError(f"{self.template.source}: the configuration has no [excitation]")
        return exc


def _frequency_factor(cfg, unit, path):
    """Multiplier from the given unit to the system's angular frequency."""
    system_is_si = cfg.unit_system == "SI"
    if unit is None:
        unit = "Hz" if system_is_si else "Omega"
    if unit not in ("Hz", "rad/s", "Omega"):
        raise _err(f"{path}.unit", f"= {unit!r}: must be 'Hz', 'rad/s' or 'Omega'")
    if not system_is_si:
        if unit != "Omega":
            raise _err(f"{path}.unit", f"= {unit!r}: a paper-unit system's frequencies are "
                                       "Omega")
        return 1.0, "Omega"
    if unit == "Hz":
        return 2 * math.pi, "Hz"
    if unit == "rad/s":
        return 1.0, "rad/s"
    if cfg.paper_units is None:
        raise _err(f"{path}.unit", "= 'Omega': needs [paper_units] in the configuration")
    return float(cfg.paper_units.omega_n), "Omega"


def _function(tab, path, cfg, template, kind, exc):
    if not isinstance(tab, dict) or "type" not in tab:
        raise _err(path, f"= {describe(tab)}: must be a table with a 'type' from "
                         f"{FUNCTION_TYPES}")
    t = tab["type"]
    if t not in FUNCTION_TYPES:
        raise _err(f"{path}.type", f"= {t!r}: must be one of {FUNCTION_TYPES}")
    kw = {k: v for k, v in tab.items() if k not in ("type", "name", "at_most", "at_least",
                                                    "unit")}
    common = {"make_system": template}
    limits = cfg.limits
    rules = kw.pop("rules", "LR")
    allowed = {
        "band-transmissibility": ("band", "directions", "statistic", "points", "method",
                                  "protocols"),
        "onset-frequency": ("direction", "grid", "level_db", "method", "protocol"),
        "swing-deflection": ("axes",),
        "isolator-utilisation": (),
        "inclination-check": (),
        "stroke": ("band", "points", "axes", "method", "protocols"),
        "modes-outside": ("band", "margin"),
    }[t]
    extra = sorted(set(kw) - set(allowed))
    if extra:
        raise _err(f"{path}.{extra[0]}", f"is not a setting of '{t}': allowed {list(allowed)}"
                                         " (and name, rules, unit, at_most, at_least)")
    factor, unit = _frequency_factor(cfg, tab.get("unit"), path)
    for key in ("band", "grid"):
        if key in kw:
            v = kw[key]
            if not isinstance(v, list) or not all(isinstance(x, (int, float)) for x in v):
                raise _err(f"{path}.{key}", f"= {describe(v)}: must be a list of numbers")
            kw[key] = [float(x) * factor for x in v]
    if t in ("swing-deflection", "isolator-utilisation", "inclination-check", "stroke") \
            and (limits is None or limits.rated_load is None):
        raise _err(path, f"({t}) needs the configuration's [limits] with rated_load")
    if t == "band-transmissibility":
        if "band" not in kw:
            raise _err(f"{path}.band", "is missing: the operating band [low, high]")
        if exc is None:
            raise _err(path, "(band-transmissibility) needs the configuration's [excitation]")
        f = band_transmissibility(kw.pop("band"), excitation=exc, **common, **kw)
    elif t == "onset-frequency":
        if exc is None:
            raise _err(path, "(onset-frequency) needs the configuration's [excitation]")
        f = onset_frequency(excitation=exc, **common, **kw)
    elif t == "swing-deflection":
        f = swing_deflection(rules, limits=limits, **common, **kw)
    elif t == "isolator-utilisation":
        f = isolator_utilisation(limits, rules, **common)
    elif t == "inclination-check":
        f = inclination_margin(limits, rules, **common)
    elif t == "stroke":
        if "band" not in kw:
            raise _err(f"{path}.band", "is missing: the operating band [low, high]")
        W = float(np.sum(limits.broadcast(cfg.system.n_isolators).rated_load))
        f = stroke(kw.pop("band"), excitation=exc, rules=rules, rated_load=W, **common, **kw)
    else:
        if "band" not in kw:
            raise _err(f"{path}.band", "is missing: the band [low, high]")
        f = natural_frequencies_outside(kw.pop("band"), **common, **kw)
    if "at_most" in tab and "at_least" in tab:
        raise _err(path, "has both at_most and at_least: give one")
    for key, wrap in (("at_most", at_most), ("at_least", at_least)):
        if key in tab:
            v = tab[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise _err(f"{path}.{key}", f"= {describe(v)}: must be a number")
            f = wrap(f, float(v))
    if kind == "constraint" and t not in ("inclination-check", "modes-outside") and not (
            "at_most" in tab or "at_least" in tab):
        raise _err(path, f"({t}) as a constraint needs at_most = value or at_least = value")
    name = tab.get("name", getattr(f, "name", t))
    return str(name), f


def _variables(tab, cfg_doc):
    if not isinstance(tab, dict) or not tab:
        raise _err("variables", "must be a table of name = { low, high } entries")
    paper = isinstance(cfg_doc.get("layout"), dict) and cfg_doc["layout"].get("type") == \
        "paper-raft"
    out, paths = {}, {}
    for name, spec in tab.items():
        p = f"variables.{name}"
        if not isinstance(spec, dict):
            raise _err(p, f"= {describe(spec)}: must be {{ low = ..., high = ... }}, "
                          "{ low, high, type = \"integer\" } or { choices = [...] }")
        extra = sorted(set(spec) - {"low", "high", "type", "choices", "path"})
        if extra:
            raise _err(f"{p}.{extra[0]}", "is not allowed: low, high, type, choices, path")
        try:
            if "choices" in spec:
                var = Choice(tuple(spec["choices"]))
            elif spec.get("type", "real") == "integer":
                var = Integer(spec["low"], spec["high"])
            elif spec.get("type", "real") == "real":
                var = Real(spec["low"], spec["high"])
            else:
                raise ValueError(f"type {spec['type']!r}: must be 'real' or 'integer'")
        except KeyError as exc:
            raise _err(p, f"is missing {exc.args[0]!r}") from None
        except ValueError as exc:
            raise _err(p, str(exc)) from None
        out[name] = var
        if "path" in spec:
            paths[name] = spec["path"]
        elif paper:
            paths[name] = f"layout.{name}"
        else:
            raise _err(f"{p}.path", "is missing: the configuration key this variable sets "
                                    "(e.g. 'isolator_models.NAME.law.z.l_hat')")
    return out, paths


def load_problem(path) -> Problem:
    """Read an optimisation problem file; a ValueError names the key, the value and what
    is allowed, before any evaluation."""
    from ..config import load_config

    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except OSError as exc:
        raise ValueError(f"{path}: cannot be read ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML ({exc})") from None
    extra = sorted(set(doc) - set(_TOP))
    if extra:
        raise _err(extra[0], f"is unknown: allowed {list(_TOP)}")
    if "system" not in doc or not isinstance(doc["system"], str):
        raise _err("system", "is missing: the configuration file the variables modify")
    cfg_path = (path.parent / doc["system"]).resolve()
    if not cfg_path.is_file():
        raise _err("system", f"= {doc['system']!r}: no such file ({cfg_path})")
    cfg = load_config(cfg_path)
    cfg_doc = tomllib.loads(cfg_path.read_text())
    variables, paths = _variables(doc.get("variables"), cfg_doc)
    template = ConfigTemplate(cfg_doc, paths, source=str(cfg_path))
    # every variable must reach the configuration: a design at the box's centre builds
    centre = {k: (v.values[0] if isinstance(v, Choice) else
                  v.low if isinstance(v, Integer) else 0.5 * (v.low + v.high))
              for k, v in variables.items()}
    try:
        template(**centre)
    except ValueError as exc:
        raise ValueError(f"{path}: the design {centre} does not give a valid configuration: "
                         f"{exc}") from None
    search = doc.get("search", {})
    if not isinstance(search, dict):
        raise _err("search", "must be a table")
    bad = sorted(set(search) - set(_SEARCH))
    if bad:
        raise _err(f"search.{bad[0]}", f"is unknown: allowed {list(_SEARCH)}")
    objs, cons = {}, {}
    # one excitation object for every function: the analyses they share (a band's time
    # integrations for a transmissibility objective and a stroke constraint) are keyed by it
    exc = ConfigExcitation(template) if cfg.excitation is not None else None
    for kind, key, target in (("objective", "objectives", objs),
                              ("constraint", "constraints", cons)):
        entries = doc.get(key, [])
        if not isinstance(entries, list):
            raise _err(key, "must be an array of tables ([[objectives]])")
        for k, tab in enumerate(entries):
            name, f = _function(tab, f"{key}[{k}]", cfg, template, kind, exc)
            base, n = name, 2
            while name in objs or name in cons:
                name, n = f"{base} ({n})", n + 1
            target[name] = f
    if not objs:
        raise _err("objectives", "is missing: give at least one [[objectives]] table")
    weights = search.get("weights")
    if weights is not None:
        if not isinstance(weights, list) or len(weights) != len(objs):
            raise _err("search.weights", f"= {describe(weights)}: must be {len(objs)} numbers")
        weights = [float(w) for w in weights]
    scale, unit = (1.0 / (2 * np.pi), "Hz") if cfg.unit_system == "SI" else (1.0, "Omega")
    return Problem(title=str(doc.get("title", path.stem)), source=str(path),
                   config_path=cfg_path, template=template, variables=variables,
                   objectives=objs, constraints=cons,
                   budget=search.get("budget", 1000), seed=search.get("seed", 0),
                   population=search.get("population"), weights=weights,
                   scheduler=search.get("scheduler"), config=cfg, frequency_scale=scale,
                   frequency_unit=unit)
