"""The ``hslds`` command group, its error handling and exit statuses."""

from __future__ import annotations

import signal
import sys
from contextlib import contextmanager

import click

EXIT_FAIL = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130


class CliError(click.ClickException):
    """A user error: printed as one line, exit status 2 unless told otherwise."""

    def __init__(self, message: str, exit_code: int = EXIT_USAGE):
        super().__init__(message)
        self.exit_code = exit_code
        self.ctx = click.get_current_context(silent=True)  # names the subcommand


class Interrupted(Exception):
    """The command was interrupted; ``line`` is the one line to print (exit 130)."""

    def __init__(self, line: str):
        super().__init__(line)
        self.line = line


def one_line(text) -> str:
    return " ".join(str(text).split())


def _sigterm_as_interrupt(signum, frame):
    raise KeyboardInterrupt


class _Group(click.Group):
    """Click group whose errors are one line on stderr (usage errors included), whose
    interruptions (Ctrl-C, SIGTERM) are one line and exit status 130, never a traceback."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        previous = None
        try:
            # SIGTERM ends a run like Ctrl-C: workers killed, temporaries removed
            previous = signal.signal(signal.SIGTERM, _sigterm_as_interrupt)
        except ValueError:  # not the main thread (e.g. an embedding): leave it alone
            pass
        try:
            rv = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except click.ClickException as exc:
            ctx = getattr(exc, "ctx", None)
            where = ctx.command_path if ctx is not None else (prog_name or "hslds")
            hint = " (see --help)" if isinstance(exc, click.UsageError) else ""
            click.echo(f"{where}: error: {one_line(exc.format_message())}{hint}", err=True)
            sys.exit(exc.exit_code)
        except Interrupted as exc:
            click.echo(exc.line, err=True)
            sys.exit(EXIT_INTERRUPTED)
        except (click.Abort, KeyboardInterrupt) as exc:
            interrupted = isinstance(exc, KeyboardInterrupt) or isinstance(
                exc.__cause__, KeyboardInterrupt)
            click.echo("hslds: interrupted" if interrupted else "hslds: aborted", err=True)
            sys.exit(EXIT_INTERRUPTED if interrupted else EXIT_FAIL)
        finally:
            if previous is not None:
                signal.signal(signal.SIGTERM, previous)
        sys.exit(rv if isinstance(rv, int) else 0)


def _version() -> str:
    from .. import __version__

    return __version__


@click.group(name="hslds", cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(_version(), "--version", prog_name="hslds")
def main():
    """hslds: floating-raft vibration isolation on nonlinear HSLDS / QZS isolators.

    \b
    Reproduce the seed paper (Li, Shuai & Ma, Sci. Rep. 14:8212, 2024):
      hslds reproduce --out out/
    Analyse your own raft, described in a TOML file (see examples/):
      hslds modes CONFIG.toml
      hslds statics CONFIG.toml --roll 22.5
      hslds check CONFIG.toml
      hslds transmissibility CONFIG.toml --format csv --out T.csv
    Compile the solvers once after installing (the first run does it otherwise):
      hslds warmup

    A bad option or config field ends with one line on stderr and exit status 2;
    warnings (implausible input, motion beyond the stroke or the model's validity) are
    lines on stderr starting with "warning:".
    """


def where(path, exc) -> str:
    """One line: the library's message, prefixed by the config file unless it names it."""
    msg = one_line(exc)
    return msg if str(path) in msg else f"{path}: {msg}"


@contextmanager
def user_errors(path):
    """A ValueError of the library (bad input, found before any work) becomes one line,
    exit status 2."""
    try:
        yield
    except ValueError as exc:
        raise CliError(where(path, exc)) from None


def warn(messages, prefix: str = "") -> None:
    """Each message as one line ``warning: ...`` on stderr."""
    for m in messages:
        click.echo(f"warning: {prefix}{one_line(m)}", err=True)


def show_progress(quiet: bool) -> bool:
    """Progress bars only for a human watching: not with --quiet, not into a pipe or file."""
    if quiet:
        return False
    try:
        return sys.stdout.isatty() and sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


def compile_phase(parts, quiet: bool) -> None:
    """Compile the solvers first when they are not yet, announced as a phase of its own
    (so that no progress bar's ETA includes it)."""
    from .. import warmup

    state = warmup.compiled_state(parts)
    if state.ready:
        return
    if not quiet:
        click.echo(f"compiling the solvers (one time, about {state.estimate_s:.0f} s)",
                   err=True)
    times = warmup.warm_up(parts)
    if not quiet:
        click.echo(f"solvers compiled in {sum(times.values()):.1f} s", err=True)
