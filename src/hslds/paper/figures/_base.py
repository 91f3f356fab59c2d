"""The contract every paper figure follows: compute -> Dataset, draw, claims.

A paper figure is three functions (:class:`PaperFigure`):

``compute(**parameters) -> xarray.Dataset``
    every number of the figure (curves, flags, onsets, natural frequencies, ...) with
    units on the variables and provenance (parameters, protocol, tolerances, solver
    counters) in the attributes. The only step that integrates or solves.
``draw(ds) -> matplotlib.figure.Figure``
    the figure, from the Dataset alone (:func:`hslds.plotting.style_context`).
``claims(ds) -> list[Claim]``
    the paper's statements and our consistency checks, each decided from the Dataset
    alone, so a verdict can be re-evaluated (and tested) from a stored ``figNN.nc``
    without integrating anything.

``figNN(**parameters) -> FigureResult`` runs the three. Nothing prints, nothing calls
``plt.show()``.

Two kinds of claims (docs/reproduce.md, "How verdicts are decided"):

``"paper claim"``
    a statement of the paper about its figure. Verdicts :data:`VERDICTS`. Only paper
    claims evaluated under the paper's own conditions (``paper_conditions``: from rest,
    the paper's reduced models with the cubic law) count in the report's tallies; the
    same statement evaluated under another protocol or model is shown beside it, not
    counted.
``"consistency check"``
    a check of our computation against something independent of it (a closed form, an
    identity of the model equations, a second integrator, the computed modes) or of the
    model's validity. Verdicts :data:`CHECK_VERDICTS`; never counted as a reproduction.

Every claim states its tolerance and the result that would make it fail.

References
----------
B. Li, C. Shuai, J. Ma, "Mechanical characteristics analysis of high dimensional vibration
isolation systems based on high-static-low-dynamic stiffness technology", Scientific
Reports 14 (2024) 8212 (cited as "paper Eq. N"); PHYSICS.md (the specification, cited as
"PHYSICS.md §N").
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

__all__ = ["Claim", "FigureResult", "PaperFigure", "VERDICTS", "CHECK_VERDICTS", "KINDS",
           "decoded_attrs"]

#: verdicts of a paper claim
VERDICTS = ("reproduced", "differs", "not reproduced")
#: verdicts of a consistency check ("not computed": the check's second method could not be
#: run for this figure, e.g. harmonic balance did not converge; the claim says why)
CHECK_VERDICTS = ("passed", "failed", "not computed")
#: the two kinds of claims
KINDS = ("paper claim", "consistency check")


@dataclass
class Claim:
    """One statement about a figure, checked in this run.

    Attributes
    ----------
    id : str
        Short stable identifier, e.g. ``"fig06.onset_l0.8"``.
    statement : str
        The paper's words (quoted or closely paraphrased), or what a consistency check
        checks.
    paper : str
        The paper's value or qualitative claim (for a check: the expected value).
    ours : str
        Our value, formatted with honest precision, computed in this run.
    verdict : str
        One of :data:`VERDICTS` (paper claim) or :data:`CHECK_VERDICTS` (check).
    explanation : str
        Why, citing PHYSICS.md where relevant.
    protocol : str
        How ours was obtained (protocol, grid, tolerances).
    difference : str
        ``ours - paper`` where numeric, else ``""``.
    kind : str
        ``"paper claim"`` or ``"consistency check"`` (:data:`KINDS`).
    tolerance : str
        The tolerance the verdict uses, in words with its number.
    fails_if : str
        The result that would make the claim fail (not reproduced / failed).
    model : str
        The model the verdict uses (reduced or full raft, cubic or exact law, time
        integration with which solver).
    setting : str
        The conditions in a few words (``"from rest"``, ``"sweep up"``, ``"reduced
        model, cubic law"``, ...): the report groups claims by it.
    paper_conditions : bool
        True when evaluated under the paper's own conditions; only those paper claims
        are counted.
    """

    id: str
    statement: str
    paper: str
    ours: str
    verdict: str
    explanation: str = ""
    protocol: str = ""
    difference: str = ""
    kind: str = "paper claim"
    tolerance: str = ""
    fails_if: str = ""
    model: str = ""
    setting: str = ""
    paper_conditions: bool = True

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"parameter 'kind' = {self.kind!r}: must be one of {KINDS}")
        allowed = VERDICTS if self.kind == "paper claim" else CHECK_VERDICTS
        if self.verdict not in allowed:
            raise ValueError(
                f"parameter 'verdict' = {self.verdict!r}: a {self.kind} takes one of {allowed}"
            )

    @property
    def counted(self) -> bool:
        """True for a paper claim under the paper's own conditions (the report's tallies)."""
        return self.kind == "paper claim" and bool(self.paper_conditions)


def decoded_attrs(ds) -> dict:
    """``ds.attrs`` with JSON-encoded values decoded (a Dataset read back from ``.nc``)."""
    out = {}
    for k, v in ds.attrs.items():
        if isinstance(v, str) and v[:1] in "[{":
            try:
                v = json.loads(v)
            except ValueError:
                pass
        out[k] = v
    return out


@dataclass
class FigureResult:
    """A regenerated paper figure: the matplotlib figure, its data, claims and metadata.

    ``data`` is an :class:`xarray.Dataset` with units in variable attributes and
    provenance (parameters, protocol, tolerances, solver counters) in ``data.attrs``;
    ``claims`` were decided from ``data`` alone.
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
        ds.attrs = {k: (json.dumps(v, default=str) if not isinstance(v, (str, int, float))
                        else v)
                    for k, v in {**ds.attrs, "hslds_version": __version__,
                                 "figure": self.number}.items()}
        _atomic(out / f"{self.stem}.png",
                lambda p: self.figure.savefig(p, dpi=150, format="png"))
        _atomic(out / f"{self.stem}.svg", lambda p: self.figure.savefig(p, format="svg"))
        _atomic(out / f"{self.stem}.nc", lambda p: ds.to_netcdf(p, engine="h5netcdf"))
        _atomic(out / f"{self.stem}.csv", lambda p: _csv(ds).to_csv(p))
        meta = {"number": self.number, "title": self.title, "caption": self.caption,
                "claims": [asdict(c) for c in self.claims], "metadata": self.metadata,
                "elapsed_s": self.elapsed_s}
        _atomic(out / f"{self.stem}.json",
                lambda p: p.write_text(json.dumps(meta, indent=2, default=str)))
        return paths


def _csv(ds):
    """The plotted data as one table: the variables on the Dataset's largest dims."""
    dims = max((v.dims for v in ds.data_vars.values()), key=len)
    keep = [n for n, v in ds.data_vars.items() if v.dims == dims]
    return ds[keep].to_dataframe()


@dataclass(frozen=True)
class PaperFigure:
    """One paper figure as compute -> Dataset, draw(ds), claims(ds) (module docstring)."""

    number: int
    caption: str
    compute: Callable
    draw: Callable
    claims: Callable
    title: Callable

    def from_dataset(self, ds, *, elapsed_s: float = float("nan")) -> FigureResult:
        """Draw and judge a Dataset made by :attr:`compute` (e.g. read back from ``.nc``)."""
        attrs = decoded_attrs(ds)
        return FigureResult(self.number, self.title(ds), self.caption, self.draw(ds), ds,
                            self.claims(ds), metadata=attrs, elapsed_s=elapsed_s)

    def __call__(self, **parameters) -> FigureResult:
        import time

        t0 = time.perf_counter()
        ds = self.compute(**parameters)
        res = self.from_dataset(ds)
        res.elapsed_s = time.perf_counter() - t0
        return res
