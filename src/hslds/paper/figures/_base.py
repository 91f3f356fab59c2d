"""The contract every paper-figure function follows, and how results are written.

A figure function ``figNN(**parameters) -> FigureResult`` computes its data, draws the
figure with :func:`hslds.plotting.style_context` and states the paper's claims about it
as :class:`Claim` objects holding the paper's number, ours (computed in this call), the
difference and a verdict. It never prints and never calls ``plt.show()``.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

__all__ = ["Claim", "FigureResult", "VERDICTS"]

VERDICTS = ("reproduced", "differs", "not reproduced")


@dataclass
class Claim:
    """One statement of the paper about a figure, checked in this run.

    Attributes
    ----------
    id : str
        Short stable identifier, e.g. ``"fig06.onset_l0.8"``.
    statement : str
        The paper's words (quoted or closely paraphrased).
    paper : str
        The paper's value or qualitative claim, e.g. ``"30.3 %"``.
    ours : str
        Our value, formatted with honest precision, computed in this run.
    verdict : str
        One of :data:`VERDICTS`.
    explanation : str
        Why it differs, citing PHYSICS.md where relevant; the tolerance used.
    protocol : str
        How ours was obtained (protocol, grid, tolerances).
    difference : str
        ``ours - paper`` where numeric, else ``""``.
    """

    id: str
    statement: str
    paper: str
    ours: str
    verdict: str
    explanation: str = ""
    protocol: str = ""
    difference: str = ""

    def __post_init__(self):
        if self.verdict not in VERDICTS:
            raise ValueError(
                f"parameter 'verdict' = {self.verdict!r}: must be one of {VERDICTS}"
            )


@dataclass
class FigureResult:
    """A regenerated paper figure: the matplotlib figure, its data, claims and metadata.

    ``data`` is an :class:`xarray.Dataset` with units in variable attributes and
    provenance (parameters, protocol, tolerances, solver counters) in ``data.attrs``.
    """

    number: int
    title: str
    caption: str
    figure: object
    data: object
    claims: list = field(default_factory=list)
    metadata: dict = field(default_factory=dict)
    elapsed_s: float = float("nan")

    @property
    def stem(self) -> str:
        return f"fig{self.number:02d}"

    def save(self, out_dir) -> dict:
        """Write ``figNN.png``, ``.svg``, ``.csv``, ``.nc`` and ``.json`` (claims) into out_dir.

        Each file is written to a temporary name and renamed, so an interrupted run never
        leaves a half-written file under the final name. Returns the paths written.
        """
        from ... import __version__

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = {}

        def _atomic(path: Path, write):
            tmp = path.with_name(path.name + ".part")
            write(tmp)
            tmp.replace(path)
            paths[path.suffix.lstrip(".")] = path

        ds = self.data.copy()
        ds.attrs = {k: (json.dumps(v) if not isinstance(v, (str, int, float)) else v)
                    for k, v in {**ds.attrs, "hslds_version": __version__,
                                 "figure": self.number}.items()}
        _atomic(out / f"{self.stem}.png",
                lambda p: self.figure.savefig(p, dpi=150, format="png"))
        _atomic(out / f"{self.stem}.svg", lambda p: self.figure.savefig(p, format="svg"))
        _atomic(out / f"{self.stem}.nc", lambda p: ds.to_netcdf(p, engine="h5netcdf"))
        _atomic(out / f"{self.stem}.csv", lambda p: ds.to_dataframe().to_csv(p))
        meta = {"number": self.number, "title": self.title, "caption": self.caption,
                "claims": [asdict(c) for c in self.claims], "metadata": self.metadata,
                "elapsed_s": self.elapsed_s}
        _atomic(out / f"{self.stem}.json",
                lambda p: p.write_text(json.dumps(meta, indent=2, default=str)))
        return paths
