"""``hslds transmissibility``: the steady-state force transmissibility of a config."""

from __future__ import annotations

import math
import sys

import click

from ._app import (  # noqa: F401 - compile_phase: hslds frf imports it from here
    CliError,
    Interrupted,
    compile_phase,
    main,
    show_progress,
    user_errors,
    warn,
)
from .render import (
    check_writable,
    config_argument,
    emit,
    format_from,
    frequency_columns,
    output_options,
    render,
)
from .statics import read_config

#: the engine's accuracy target for T at a periodic steady state [dB]
_DB_ACCURACY = 0.01


def _db_decimals(spread_db: float, periodic: bool) -> int:
    """Decimals of T [dB] worth printing given its window-to-window spread.

    ``_DB_ACCURACY`` (2 decimals) when the spread is below it; otherwise the place of
    the spread's leading digit (0.5 dB: 1 decimal, 3 dB: 0, 20 dB: -1, i.e. tens). A
    non-periodic point without a finite spread gets whole dB.
    """
    if not math.isfinite(spread_db):
        return 2 if periodic else 0
    if spread_db <= _DB_ACCURACY:
        return 2
    return min(2, -math.floor(math.log10(spread_db)))


def transmissibility_rows(result, freq_cols, statuses=None) -> list:
    """Rows of ``hslds transmissibility``: T rounded to what its spread supports.

    At a periodic point T is given to 0.01 dB (the engine's accuracy target); where the
    response is not periodic (or the RMS windows still drift) T changes between windows
    by ``spread`` (the largest over the directions) and is rounded to the spread's leading
    digit, with that step in the ``T resolution [dB]`` column -- never more digits than
    the result supports. ``statuses`` (default the result's) fill the status column.
    """
    import numpy as np

    w = np.asarray(result.omega, dtype=float)
    db = np.asarray(result.db, dtype=float)
    spread = np.asarray(result.spread_db, dtype=float)
    periodic = np.asarray(result.periodic, dtype=bool)
    rows = []
    for n in range(w.size):
        row = [float(fn(w[n])) for _, fn in freq_cols]
        finite = spread[n][np.isfinite(spread[n])]
        worst = float(finite.max()) if finite.size else float("nan")
        # one step per row, from the row's worst spread (the one spread column)
        d = _db_decimals(worst, bool(periodic[n]))
        row += [round(float(v), d) if math.isfinite(v) else float("nan") for v in db[n]]
        row.append(round(worst, 2) if math.isfinite(worst) else float("nan"))
        row.append(10.0 ** -d)
        row += [int(result.period[n]), str((result.statuses if statuses is None
                                            else statuses)[n])]
        rows.append(tuple(row))
    return rows


def _complex(v) -> str:
    """An amplitude: real when its imaginary part is zero (a cosine), else complex."""
    return f"{v.real:.6g}" if v.imag == 0 else f"{v.real:.6g}{v.imag:+.6g}j"


#: the library's settings as the options of this command, in its warnings
_OPTION_NAMES = {"samples_per_period": "--samples-per-period", "band_factor": "--band-factor",
                 "max_windows": "--max-windows", "tol_db": "--tol-db"}


#: what the library's messages point to in Python, as this command's user reaches it
_CLI_TERMS = {"db_worst / db_best hold the envelope": (
    "each start's branch is --protocol rest, sweep-up or sweep-down (hslds frf finds "
    "every periodic state)")}


def _as_options(text: str) -> str:
    for name, option in _OPTION_NAMES.items():
        text = text.replace(name, option)
    for term, cli in _CLI_TERMS.items():
        text = text.replace(term, cli)
    return text


def point_statuses(result, cfg):
    """Per point, the library's status (which has checked the model's range and the
    sampling) made stricter by the configuration's hardware limits, and the warnings:
    the library's (its settings named as this command's options) and the limits'."""
    from ..model.limits import motion_checks

    statuses = [str(s) for s in result.statuses]
    warnings = [_as_options(w) for w in result.warnings]
    if cfg.limits is not None:
        labels = ([f"Omega {w:.4g}" for w in result.omega] if cfg.unit_system == "paper"
                  else [f"f {w / (2 * math.pi):.4g} Hz" for w in result.omega])
        hardware = motion_checks(cfg.system, result.peak_deflection, None, cfg.limits,
                                 labels=labels, names=cfg.isolator_names,
                                 checks=("stroke", "deflection"))
        statuses = list(hardware.statuses(statuses))
        warnings += [f"peak deflection {w}" for w in hardware.warnings]
    return statuses, warnings


@main.command(short_help="Force transmissibility T_x, T_y, T_z [dB].")
@config_argument
@click.option("--protocol", type=click.Choice(("rest", "sweep-up", "sweep-down", "linear")),
              default="rest", show_default=True,
              help="Initial state at each frequency: from rest (the paper's), carried along "
              "an upward / downward sweep (jumps, hysteresis), or the linearised steady "
              "state.")
@click.option("--tol-db", type=float, default=None, metavar="DB",
              help="Accuracy target of T [dB] (default 0.01): transient length and window "
              "comparison.")
@click.option("--samples-per-period", type=int, default=None, metavar="N",
              help="Least samples per excitation period (even; default 16): raise it when "
              "the even/odd sampling check flags a point.")
@click.option("--band-factor", type=float, default=None, metavar="F",
              help="The samples also resolve F times the highest natural frequency "
              "(default 4).")
@click.option("--max-windows", type=int, default=None, metavar="N",
              help="Most RMS windows per point (default 16): raise it for points whose "
              "windows still drift.")
@click.option("--quiet", "-q", is_flag=True, help="No progress bar, no compilation notice.")
@output_options
def transmissibility(config, protocol, tol_db, samples_per_period, band_factor, max_windows,
                     quiet, fmt, out):
    """Force transmissibility T_x, T_y, T_z [dB] over the config's frequency grid.

    Steady state of the time integration at every frequency (paper Eq. 11-13). T is
    given to 0.01 dB at periodic points; where the response is not periodic it is flagged
    (status, spread) and rounded to its spread's leading digit (column "T resolution"),
    never given false precision. Ctrl-C writes the points computed so far, marked
    partial (exit status 130).
    """
    import numpy as np

    import hslds

    from ..analysis.forced_response import TransmissibilityInterrupted
    from ..results import Interrupted as LibraryInterrupted
    from ..results import summarise_statuses
    from ..solvers.timeint import SteadyStateSettings

    cfg = read_config(config)
    if cfg.excitation is None:
        raise CliError(f"{config}: the config has no [excitation], which this command needs")
    if cfg.analysis is None:
        raise CliError(f"{config}: the config has no [analysis.frequency] table: this command "
                       "needs a frequency grid (start, stop, num, spacing, unit)")
    check_writable(out)
    options = {k: v for k, v in (("tol_db", tol_db), ("samples_per_period", samples_per_period),
                                 ("band_factor", band_factor), ("max_windows", max_windows))
               if v is not None}
    with user_errors(config):
        SteadyStateSettings(**options)  # every option checked before any work
    omega = cfg.analysis.omega
    fmt = format_from(fmt, out)
    compile_phase(("dynamics",), quiet)
    kwargs = {"protocol": protocol, **options}
    bar = None
    if show_progress(quiet):
        from tqdm import tqdm

        bar = tqdm(total=len(omega), unit="pt", desc="transmissibility", file=sys.stderr,
                   dynamic_ncols=True)

        def progress(done, total):  # the engine reports after each compiled chunk
            bar.total = total
            bar.n = done
            bar.refresh()

        kwargs["progress"] = progress
    interrupted = False
    try:
        with user_errors(config):
            result = hslds.transmissibility(cfg.system, cfg.excitation, omega, **kwargs)
    except (LibraryInterrupted, TransmissibilityInterrupted) as exc:
        result, interrupted = exc.partial, True
    finally:
        if bar is not None:
            bar.close()
    freq_cols = frequency_columns(cfg)
    columns = [name for name, _ in freq_cols] + [
        "T_x [dB]", "T_y [dB]", "T_z [dB]", "spread [dB]", "T resolution [dB]", "period",
        "status"]
    w = np.asarray(result.omega, dtype=float)
    statuses, warnings = point_statuses(result, cfg)
    rows = transmissibility_rows(result, freq_cols, statuses)
    not_run = statuses.count("not run")
    counters = dict(result.counters)
    amp = cfg.excitation.amplitude
    un = cfg.system.units
    power = cfg.excitation.frequency_power
    info = {"config": str(config), "protocol": result.protocol,
            "excitation": (", ".join(f"F{a} = {_complex(v)}" for a, v in zip("xyz", amp[:3],
                                                                            strict=True))
                           + f" [{un.force}]; " + ", ".join(
                               f"M{a} = {_complex(v)}" for a, v in zip("xyz", amp[3:],
                                                                       strict=True))
                           + f" [{un.moment}], body axes, times cos(omega t)"
                           + (f" x omega^{power:g}" if power else "")),
            "points": int(w.size), "converged_points": int(np.sum(result.converged)),
            "non_periodic_points": int(np.sum(~np.asarray(result.periodic, dtype=bool))
                                       ) - not_run,
            "failed_points": int(np.sum(result.failed)) - not_run,
            "message": _as_options(result.message),
            "elapsed_s": round(float(counters.get("elapsed_s", float("nan"))), 3),
            "solver_steps": counters.get("steps"),
            "settings": ", ".join(f"{k} {getattr(result.settings, k)}" for k in (
                "tol_db", "samples_per_period", "band_factor", "min_windows", "max_windows"))}
    info = {"status": summarise_statuses(statuses, interrupted=interrupted), **info}
    if fmt != "table" or interrupted:
        info["warnings"] = list(cfg.warnings) + warnings
    if not interrupted:  # an interruption says one line; its warnings are in the output
        warn(warnings)
    if interrupted:
        info = {"partial": True, "points_not_run": not_run, **info}
    emit(render(columns, rows, fmt, title=f"Force transmissibility of {config} (spread: "
                "change of T between RMS windows; large where the response is not "
                "periodic)", info=info), out)
    if interrupted:
        where = f"written to {out}" if out is not None else "printed above"
        raise Interrupted(f"hslds transmissibility: interrupted; {w.size - not_run} of "
                          f"{w.size} points computed, {where} (marked partial; the other "
                          "points have status 'not run')")
    if info["failed_points"]:
        raise CliError(f"{config}: the integration failed at {info['failed_points']} of "
                       f"{w.size} frequencies (T is NaN there; see the status column)",
                       exit_code=1)
    beyond = statuses.count("beyond stroke")
    if beyond:
        raise CliError(f"{config}: at {beyond} of {w.size} frequencies an isolator's peak "
                       "deflection exceeds its stroke or allowed deflection ([limits]; see the "
                       "warnings and the status column)", exit_code=1)
