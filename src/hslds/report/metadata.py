"""Provenance of a reproduction run: software versions, machine, date."""

from __future__ import annotations

import datetime as _dt
import os
import platform
from importlib import metadata as _md

__all__ = ["run_metadata", "package_versions"]

_PACKAGES = ("numpy", "numba", "scipy", "matplotlib", "xarray", "h5netcdf", "click", "tqdm")


def package_versions() -> dict:
    """Installed versions of the packages a reproduction depends on (``"absent"`` if missing)."""
    out = {}
    for name in _PACKAGES:
        try:
            out[name] = _md.version(name)
        except _md.PackageNotFoundError:
            out[name] = "absent"
    return out


def _cpu_model() -> str:
    # platform.processor() is often empty on Linux; /proc/cpuinfo names the CPU
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def run_metadata(**extra) -> dict:
    """The run's provenance: hslds and dependency versions, machine, date, command line.

    Parameters
    ----------
    **extra
        Further entries (e.g. ``jobs``, ``timings``, ``total_s``) merged into the result.

    Returns
    -------
    dict
        JSON-serialisable mapping; :func:`hslds.report.build_report` prints it.
    """
    from .. import __version__

    meta = {
        "hslds_version": __version__,
        "date": _dt.datetime.now(_dt.UTC).astimezone().isoformat(timespec="seconds"),
        "machine": f"{platform.node()} ({platform.platform()})",
        "cpu": _cpu_model(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "python_implementation": platform.python_implementation(),
        "versions": package_versions(),
    }
    meta.update(extra)
    return meta
