"""Plotting helpers: hslds's packaged matplotlib style, applied only inside hslds calls."""

from __future__ import annotations

import contextlib
from pathlib import Path

__all__ = ["style_context", "STYLE_PATH", "new_axes"]

STYLE_PATH = Path(__file__).with_name("hslds.mplstyle")


@contextlib.contextmanager
def style_context():
    """Apply the hslds style for the duration of a ``with`` block (nothing global)."""
    import matplotlib.pyplot as plt

    with plt.style.context(str(STYLE_PATH)):
        yield


def new_axes(ax=None, **subplot_kw):
    """Return ``(fig, ax)``: the given axes and its figure, or a new figure (no pyplot state)."""
    if ax is not None:
        return ax.figure, ax
    from matplotlib.figure import Figure

    fig = Figure(figsize=subplot_kw.pop("figsize", (6.4, 4.2)), layout="constrained")
    return fig, fig.add_subplot(**subplot_kw)
