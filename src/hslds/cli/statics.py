"""``hslds modes``, ``hslds statics``, ``hslds check``: the static analyses of a config."""

from __future__ import annotations

import math
from pathlib import Path

import click

from ._app import CliError, compile_phase, main, user_errors, warn
from .render import (
    check_writable,
    config_argument,
    emit,
    format_from,
    frequency_columns,
    output_options,
    render,
)

STANDARD_GRAVITY = 9.80665  # [m/s^2], for the weight of an SI body without [limits]


def summary_warnings(cfg, result, fmt) -> dict:
    """The warnings of the config and the result for a CSV or JSON summary (a table's
    reader sees them on stderr)."""
    if fmt == "table":
        return {}
    return {"warnings": list(cfg.warnings) + list(result.warnings)}


def read_config(path: Path):
    """The configuration, its warnings printed; a bad file is one line, exit 2."""
    import hslds

    with user_errors(path):
        cfg = hslds.load_config(path)
    warn(cfg.warnings)
    return cfg


@main.command(short_help="Natural frequencies and modal energy table.")
@config_argument
@output_options
def modes(config, fmt, out):
    """Natural frequencies, mode shapes' dominant DOF and modal energy table.

    Linearised at rest (paper Eq. 1-2): a QZS isolator shows its zero-stiffness direction
    as a near-zero frequency.
    """
    import hslds

    from ..model import DOF_NAMES

    cfg = read_config(config)
    check_writable(out)
    with user_errors(config):
        result = hslds.modes(cfg.system)
    freq_cols = frequency_columns(cfg)
    columns = ["mode"] + [name for name, _ in freq_cols] + [
        "dominant", "unstable"] + [f"energy_{d} [%]" for d in DOF_NAMES]
    rows = []
    for j in range(len(result.frequencies)):
        f = float(result.frequencies[j])
        row = [j + 1] + [float(fn(f)) for _, fn in freq_cols]
        row += [result.dominant[j], bool(result.unstable[j])]
        # + 0.0 turns a rounded -0.0 into 0.0
        row += [round(100 * float(result.energy[d, j]), 2) + 0.0 for d in range(6)]
        rows.append(tuple(row))
    fmt = format_from(fmt, out)
    info = {"config": str(config), "title": cfg.title, "units": cfg.unit_system,
            "status": result.status, **summary_warnings(cfg, result, fmt)}
    warn(result.warnings)
    emit(render(columns, rows, fmt, title=f"Modes of {config} (linearised at rest; a "
                "negative frequency is an unstable direction's divergence rate)",
                info=info), out)


def _parse_load(ctx, param, value):
    if value is None:
        return None
    try:
        load_ = [float(v) for v in value.replace(",", " ").split()]
    except ValueError:
        load_ = []
    if len(load_) != 6:
        raise click.BadParameter(f"{value!r}: must be 6 numbers Fx,Fy,Fz,Mx,My,Mz (forces and "
                                 "moments at the centre of gravity)", ctx=ctx, param=param)
    return load_


def weight_of(cfg, weight):
    """The weight carried at rated load: --weight, else the config's rated loads summed,
    else (SI) m g; paper units need one of the first two (the paper's G)."""
    import numpy as np

    if weight is not None:
        if not (math.isfinite(weight) and weight > 0):
            raise CliError(f"parameter '--weight' = {weight!r}: must be a finite number > 0")
        return weight
    if cfg.limits is not None and cfg.limits.rated_load is not None:
        return float(np.sum(cfg.limits.rated_load))
    if cfg.unit_system == "SI":
        return float(cfg.system.body.mass) * STANDARD_GRAVITY
    raise CliError("parameter '--weight' is missing: a paper-units config without [limits] "
                   "rated_load needs the dimensionless weight G (--weight G)")


def load_vector(load, units) -> str:
    """The load with its components named, in body axes."""
    parts = [f"F{a} = {v:.6g}" for a, v in zip("xyz", load[:3], strict=True)]
    parts += [f"M{a} = {v:.6g}" for a, v in zip("xyz", load[3:], strict=True)]
    return (", ".join(parts[:3]) + f" [{units.force}]; " + ", ".join(parts[3:])
            + f" [{units.moment}]")


def warn_undeclared_axes(cfg):
    """A config of one's own raft without [axes]: say which axes roll and pitch use."""
    if not cfg.axes_declared and cfg.layout is None:
        warn([f"{cfg.source}: no [axes] table: roll and pitch use the paper's axes (y "
              "fore-aft, x athwartship, z up); declare forward and up if your raft's are "
              "different (e.g. [axes] forward = \"+x\", up = \"+z\")"])


@main.command(short_help="Static equilibrium under a load or ship inclination.")
@config_argument
@click.option("--roll", type=float, default=None, metavar="DEG",
              help="Ship roll (heel) angle [deg], about the ship's fore-aft axis (the "
              "config's [axes] forward; the paper raft's y); positive heels to starboard. "
              "The load is the change of the weight vector in the inclined frame.")
@click.option("--pitch", type=float, default=None, metavar="DEG",
              help="Ship pitch (trim) angle [deg], about the athwartship axis (forward x up; "
              "the paper raft's x); positive puts the bow down.")
@click.option("--weight", type=float, default=None, metavar="W",
              help="Weight carried at rated load, for --roll/--pitch [N, or the paper's G]. "
              "Default: the config's rated loads summed, else m g.")
@click.option("--load", callback=_parse_load, default=None, metavar="FX,FY,FZ,MX,MY,MZ",
              help="Constant load at the centre of gravity, in the config's units.")
@output_options
def statics(config, roll, pitch, weight, load, fmt, out):
    """Static equilibrium of the raft under a constant load or a ship inclination.

    The load is --load, or the change of the weight vector when the ship heels by --roll
    and trims by --pitch (paper Eq. 9-10, exact weight direction). Roll turns about the
    fore-aft axis and pitch about the athwartship axis as the config's [axes] declares
    them (forward, up; without [axes], the paper's: y forward, z up). Reports the load
    vector in body axes, the displacement, each isolator's deflection and force, whether
    the solver converged and whether the equilibrium is stable.
    """
    import numpy as np

    import hslds

    from ..analysis.swing import gravity_load
    from ..model import DOF_NAMES
    from ..model.limits import motion_checks

    cfg = read_config(config)
    check_writable(out)
    system = cfg.system
    inclination = {}
    if load is not None and (roll is not None or pitch is not None):
        raise CliError("parameters '--load' and '--roll'/'--pitch': give one or the other")
    if load is None and (roll is not None or pitch is not None):
        G = weight_of(cfg, weight)
        warn_undeclared_axes(cfg)
        with user_errors(config):
            load = gravity_load(G, roll or 0.0, pitch or 0.0, axes=system.axes)[0]
        inclination = {"roll_deg": roll or 0.0, "pitch_deg": pitch or 0.0, "weight": G,
                       "load_model": "exact weight direction, roll then pitch",
                       "axes": system.axes.describe()}
    if load is None:
        raise CliError("parameter '--load' is missing: give --load FX,FY,FZ,MX,MY,MZ or "
                       "--roll/--pitch DEG")
    kwargs = {}
    if cfg.limits is not None:
        kwargs["stroke"] = cfg.limits.stroke  # "no equilibrium within the stroke"
    compile_phase(("statics",), quiet=False)
    with user_errors(config):
        result = hslds.static_equilibrium(system, load, **kwargs)
    un = system.units  # the labels the system's numbers are in (SI or the paper's)
    length, force, moment, angle = un.length, un.force, un.moment, un.angle
    q = np.asarray(result.q, dtype=float)
    names = list(cfg.isolator_names)
    defl = np.asarray(result.deflections, dtype=float)
    f_loc = np.asarray(result.local_forces, dtype=float)
    names += [str(i + 1) for i in range(len(names), defl.shape[0])]
    # the solver applied the stroke and the model's range; the allowed deflection (within
    # the stroke) is the configuration's hardware limit on top
    status, warnings = result.status, tuple(result.warnings)
    if cfg.limits is not None:
        hardware = motion_checks(system, defl[None], None, cfg.limits, names=names,
                                 labels=["the equilibrium"], checks=("deflection",))
        status = hardware.status(0, status)
        warnings += hardware.warnings
    fmt = format_from(fmt, out)
    load = np.asarray(load, dtype=float)
    info = {"config": str(config), "status": status,
            "converged": bool(result.converged), "stability": result.stability,
            "message": result.message,
            "residual_norm": float(np.max(np.abs(result.residual))),
            "tolerance": result.tolerance,
            "load": load.tolist() if fmt == "json" else load_vector(load, un),
            "load_axes": "body axes x, y, z (Fx, Fy, Fz, Mx, My, Mz)",
            "load_units": f"{force} (forces), {moment} (moments)", **inclination}
    if fmt != "table":
        info["warnings"] = list(cfg.warnings) + list(warnings)
    warn(warnings)
    units_q = [length] * 3 + [angle] * 3
    rows = [(f"q.{d}", float(v), u) for d, v, u in zip(DOF_NAMES, q, units_q, strict=True)]
    for i, name in enumerate(names):
        rows += [(f"isolator[{name}].deflection_{a}", float(v), length)
                 for a, v in zip("xyz", defl[i], strict=True)]
        rows += [(f"isolator[{name}].force_{a}", float(v), force)
                 for a, v in zip("xyz", f_loc[i], strict=True)]
    if fmt == "table":
        iso_cols = ["isolator"] + [f"u_{a} [{length}]" for a in "xyz"] + [
            f"f_{a} [{force}]" for a in "xyz"]
        iso_rows = [(name, *defl[i], *f_loc[i]) for i, name in enumerate(names)]
        text = "\n\n".join([
            render(["dof", "value", "unit"], rows[:6], "table",
                   title=f"Static equilibrium of {config}", info=info),
            render(iso_cols, iso_rows, "table",
                   title="Isolator deflections and forces (force law only, isolator axes)")])
    else:
        text = render(["quantity", "value", "unit"], rows, fmt, info=info)
    emit(text, out)
    if not result.converged:
        raise CliError(f"{config}: no static equilibrium accepted: status "
                       f"{result.status!r}; {' '.join(result.message.split())}", exit_code=1)
    if status == "beyond stroke":
        raise CliError(f"{config}: the equilibrium deflects an isolator beyond its allowed "
                       "deflection ([limits] allowed_deflection; see the warning)", exit_code=1)



@main.command(short_help="Classification-rule inclination check (pass/fail).")
@config_argument
@click.option("--rules", "rules", multiple=True, metavar="NAME",
              help="Rule set to check (repeatable): LR (default), LR-emergency, DNV, "
              "DNV-emergency.")
@click.option("--isolators", is_flag=True,
              help="Table format: add each isolator's smallest margin and its case.")
@output_options
def check(config, rules, isolators, fmt, out):
    """Classification-rule inclination check: every isolator's margins, pass or fail.

    Each rule case (static heel, dynamic roll, static trim, dynamic pitch, combined; both
    sides) is solved quasi-statically with the exact weight direction; the deflection
    and the total force of every isolator are compared with the config's [limits]. Heel
    turns about the fore-aft axis, trim about the athwartship axis, as the config's
    [axes] declares them (without [axes], the paper's: y forward, z up).
    Exit status 0 if every case passes, 1 if any fails, 2 for a bad config or option.
    """
    import numpy as np

    import hslds

    cfg = read_config(config)
    if cfg.limits is None:
        raise CliError(f"{config}: the config has no [limits] table (rated_load, "
                       "allowed_deflection, allowed_force), which this command needs")
    check_writable(out)
    warn_undeclared_axes(cfg)
    kwargs = {"rules": list(rules)} if rules else {}
    compile_phase(("statics",), quiet=False)
    with user_errors(config):
        result = hslds.inclination_check(cfg.system, cfg.limits, **kwargs)
    from ..analysis.swing import gravity_load

    fmt = format_from(fmt, out)
    # each case's load, as the check applied it (the weight's change, at the centre of
    # gravity, in body axes): the same function, weight and axes as inclination_check
    loads = np.array([gravity_load(result.rated_load, case.heel, case.trim,
                                   axes=result.axes)[0] for _, case in result.cases])
    force = result.units.force
    du = np.asarray(result.deflection_utilisation).max(axis=(1, 2))
    fu = np.asarray(result.force_utilisation).max(axis=(1, 2))
    worst = np.argmax(np.asarray(result.utilisation), axis=1) + 1
    columns = ["rules", "case", "heel [deg]", "trim [deg]", "kind", "status",
               "deflection utilisation [%]", "force utilisation [%]", "worst isolator",
               "passed"] + [f"F{a} [{force}]" for a in "xyz"]
    rows = [(key, case.name, case.heel, case.trim, case.kind, str(result.statuses[k]),
             round(100 * float(du[k]), 1), round(100 * float(fu[k]), 1), int(worst[k]),
             bool(result.passed_case[k])) + tuple(float(v) + 0.0 for v in loads[k, :3])
            for k, (key, case) in enumerate(result.cases)]
    load_axes = ("body axes x, y, z; the change of the weight vector at the centre of "
                 "gravity, moments zero")
    info = {"config": str(config), "passed": bool(result.passed), "message": result.message,
            "weight": float(result.rated_load), "axes": result.axes.describe(),
            "load_axes": load_axes,
            "sources": "; ".join(f"{r.key}: {r.source}" for r in result.rules),
            **summary_warnings(cfg, result, fmt)}
    warn(result.warnings)
    if fmt == "table":
        text = (f"Inclination check of {config}\n{info['sources']}\n{info['axes']}\n"
                + result.table())
        if isolators:
            text += "\n\n" + result.isolator_table()
        text += "\n\n" + render(
            ["rules", "case"] + [f"F{a} [{force}]" for a in "xyz"],
            [(key, case.name, *(float(v) + 0.0 for v in loads[k, :3]))
             for k, (key, case) in enumerate(result.cases)], "table",
            title=f"Loads of the cases ({load_axes})")
    else:
        text = render(columns, rows, fmt, info=info)
    emit(text, out)
    if not result.passed:
        summary = " ".join(result.message.split()).split("; no accepted")[0]
        raise CliError(f"{config}: inclination check failed: {summary}", exit_code=1)
