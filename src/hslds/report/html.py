"""Write the self-contained HTML reproduction report from a run's FigureResults.

Everything printed comes from the objects passed in (the FigureResults of this run and the
run's metadata); the report computes nothing and copies no number from elsewhere.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
import os
from collections import Counter
from pathlib import Path

from ..paper.figures._base import VERDICTS

__all__ = ["build_report", "verdict_counts", "REPORT_NAME"]

REPORT_NAME = "report.html"
PAPER = ("B. Li, C. Shuai, J. Ma, \u201cMechanical characteristics analysis of high dimensional "
         "vibration isolation systems based on high-static-low-dynamic stiffness technology\u201d, "
         "Scientific Reports 14 (2024) 8212")

_BADGE_CLASS = {"reproduced": "ok", "differs": "differs", "not reproduced": "bad"}

_CSS = """
:root { --ok:#1a7f37; --differs:#b35900; --bad:#c62828; --ink:#1f2328; --muted:#57606a;
        --line:#d0d7de; --soft:#f6f8fa; }
* { box-sizing: border-box; }
body { font: 14px/1.45 -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; color: var(--ink);
       margin: 0 auto; max-width: 1240px; padding: 16px 24px 48px; }
h1 { font-size: 22px; margin: 8px 0 4px; }
h2 { font-size: 18px; margin: 28px 0 8px; border-bottom: 1px solid var(--line); padding-bottom: 4px; }
h3 { font-size: 15px; margin: 12px 0 6px; }
p.sub { color: var(--muted); margin: 0 0 12px; }
table { border-collapse: collapse; width: 100%; margin: 6px 0 12px; font-size: 13px; }
th, td { border: 1px solid var(--line); padding: 4px 7px; text-align: left; vertical-align: top; }
th { background: var(--soft); font-weight: 600; }
table.summary, table.claims { table-layout: fixed; }
td { overflow-wrap: anywhere; }
td.num { font-variant-numeric: tabular-nums; }
.badge { display: inline-block; padding: 1px 8px; border-radius: 10px; color: #fff;
         font-size: 12px; font-weight: 600; white-space: nowrap; }
.badge.ok { background: var(--ok); } .badge.differs { background: var(--differs); }
.badge.bad { background: var(--bad); } .badge.none { background: var(--muted); }
.counts .badge { margin-right: 6px; font-size: 13px; padding: 2px 10px; }
section.figure { border-top: 2px solid var(--line); margin-top: 26px; padding-top: 6px; }
.pair { display: grid; grid-template-columns: minmax(0, 3fr) minmax(0, 2fr); gap: 18px;
        align-items: start; }
.pair.wide { grid-template-columns: minmax(0, 1fr); }
.pair img { width: 100%; height: auto; border: 1px solid var(--line); background: #fff; }
.paper { background: var(--soft); border-left: 4px solid var(--line); padding: 8px 12px; }
.paper .label { color: var(--muted); font-size: 12px; text-transform: uppercase;
                letter-spacing: .04em; margin: 6px 0 2px; }
.paper blockquote { margin: 0 0 6px; }
.paper ul { margin: 0; padding-left: 18px; }
.explanation { color: var(--muted); font-size: 12.5px; }
.error { color: var(--bad); white-space: pre-wrap; font-family: monospace; font-size: 12px; }
details { margin: 4px 0 10px; } summary { cursor: pointer; color: var(--muted); }
dl.meta { display: grid; grid-template-columns: max-content 1fr; gap: 2px 14px; margin: 6px 0; }
dl.meta dt { color: var(--muted); } dl.meta dd { margin: 0; word-break: break-word; }
code { font-size: 12.5px; }
"""

# Each figure image reports whether it decoded (naturalWidth > 0): a headless browser can
# then check from the DOM that every figure rendered.
_SCRIPT = """
function hsldsMark(img) {
  img.setAttribute('data-natural-width', String(img.naturalWidth));
  img.setAttribute('data-loaded', img.naturalWidth > 0 ? 'yes' : 'empty');
}
window.addEventListener('load', function () {
  var imgs = document.querySelectorAll('img.figure'), ok = 0;
  imgs.forEach(function (img) {
    if (img.complete && !img.hasAttribute('data-loaded')) { hsldsMark(img); }
    if (img.getAttribute('data-loaded') === 'yes') { ok += 1; }
  });
  document.body.setAttribute('data-figures-rendered', ok + '/' + imgs.length);
});
"""


def _e(value) -> str:
    return html.escape("" if value is None else str(value), quote=True)


def _badge(verdict: str) -> str:
    cls = _BADGE_CLASS.get(verdict, "none")
    return f'<span class="badge {cls}">{_e(verdict)}</span>'


def _seconds(value) -> str:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return "\u2014"
    return "\u2014" if math.isnan(v) else f"{v:.2f}"


def verdict_counts(results) -> Counter:
    """Number of claims per verdict over ``results`` (every verdict key present)."""
    counts = Counter({v: 0 for v in VERDICTS})
    for res in results:
        counts.update(c.verdict for c in res.claims)
    return counts


def _png_bytes(result, out_dir: Path) -> bytes | None:
    """The figure as PNG: drawn from the live matplotlib figure, else the file of this run."""
    fig = getattr(result, "figure", None)
    if fig is not None:
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=150)
        return buf.getvalue()
    path = out_dir / f"fig{result.number:02d}.png"
    return path.read_bytes() if path.exists() else None


def _png_size(png: bytes) -> tuple[int, int]:
    """(width, height) from a PNG's IHDR chunk, (0, 0) if it is not a PNG."""
    if len(png) < 24 or png[:8] != b"\x89PNG\r\n\x1a\n":
        return 0, 0
    return int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")


def _short(value, limit: int = 240) -> str:
    if isinstance(value, str):
        text = value
    else:
        try:
            text = json.dumps(value, default=str)
        except (TypeError, ValueError):
            text = repr(value)
    return text if len(text) <= limit else text[: limit - 1] + "\u2026"


def _meta_list(items) -> str:
    rows = "".join(f"<dt>{_e(k)}</dt><dd>{_e(_short(v))}</dd>" for k, v in items)
    return f'<dl class="meta">{rows}</dl>'


def _counts_html(counts: Counter) -> str:
    return '<p class="counts">' + "".join(
        f'{_badge(v)}<b>{counts[v]}</b>&nbsp;&nbsp;' for v in VERDICTS) + "</p>"


def _summary_table(results) -> str:
    rows = []
    for res in results:
        for c in res.claims:
            rows.append(
                f'<tr><td><a href="#{res.stem}">Fig. {res.number}</a></td>'
                f"<td>{_e(c.statement)}</td><td class=num>{_e(c.paper)}</td>"
                f"<td class=num>{_e(c.ours)}</td><td class=num>{_e(c.difference)}</td>"
                f"<td>{_badge(c.verdict)}</td></tr>")
        if not res.claims:
            rows.append(f'<tr><td><a href="#{res.stem}">Fig. {res.number}</a></td>'
                        '<td colspan=5><i>no claims stated for this figure</i></td></tr>')
    return ("<table class=summary><colgroup><col style='width:6%'><col style='width:34%'>"
            "<col style='width:16%'><col style='width:28%'><col style='width:7%'>"
            "<col style='width:9%'></colgroup>"
            "<thead><tr><th>Figure</th><th>Paper's statement</th>"
            "<th>Paper</th><th>Ours</th><th>Difference</th><th>Verdict</th></tr></thead>"
            f"<tbody>{''.join(rows)}</tbody></table>")


def _claims_table(claims) -> str:
    if not claims:
        return "<p><i>This figure states no checkable claim.</i></p>"
    rows = "".join(
        f"<tr><td>{_e(c.statement)}<div class=explanation><code>{_e(c.id)}</code></div></td>"
        f"<td class=num>{_e(c.paper)}</td><td class=num>{_e(c.ours)}</td>"
        f"<td class=num>{_e(c.difference)}</td><td>{_e(c.protocol)}</td>"
        f"<td>{_badge(c.verdict)}<div class=explanation>{_e(c.explanation)}</div></td></tr>"
        for c in claims)
    return ("<table class=claims><colgroup><col style='width:24%'><col style='width:11%'>"
            "<col style='width:19%'><col style='width:7%'><col style='width:17%'>"
            "<col style='width:22%'></colgroup>"
            "<thead><tr><th>Statement</th><th>Paper</th><th>Ours</th>"
            "<th>Difference</th><th>Protocol</th><th>Verdict and explanation</th></tr></thead>"
            f"<tbody>{rows}</tbody></table>")


def _figure_section(res, out_dir: Path, timing: dict) -> str:
    png = _png_bytes(res, out_dir)
    width, height = _png_size(png or b"")
    # a wide figure (panels in a row) gets the full width, the paper's text below it
    wide = height > 0 and width / height > 1.9
    if png:
        src = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
        img = (f'<img class="figure" id="img-{res.stem}" alt="Reproduced Fig. {res.number}" '
               f'src="{src}" onload="hsldsMark(this)" '
               "onerror=\"this.setAttribute('data-loaded','error')\">")
    else:
        img = f'<p class=error>No image for Fig. {res.number} was produced in this run.</p>'
    # one statement may be checked under several protocols: list it once
    statements = "".join(f"<li>{_e(t)}</li>" for t in dict.fromkeys(c.statement
                                                                     for c in res.claims))
    counts = Counter(c.verdict for c in res.claims)
    tally = " ".join(f"{_badge(v)} {counts[v]}" for v in VERDICTS if counts[v])
    compute = timing.get("compute_s", getattr(res, "elapsed_s", float("nan")))
    meta = _meta_list(sorted((getattr(res, "metadata", None) or {}).items()))
    return f"""
<section class="figure" id="{res.stem}">
<h2>Fig. {res.number}. {_e(res.title)}</h2>
<div class="pair{' wide' if wide else ''}">
  <div>{img}</div>
  <div class="paper">
    <div class="label">Paper's caption</div>
    <blockquote>{_e(res.caption)}</blockquote>
    <div class="label">Paper's statements checked</div>
    {f"<ul>{statements}</ul>" if statements else "<p><i>none</i></p>"}
    <div class="label">Verdicts</div>
    <p>{tally or "<i>no claims</i>"}</p>
    <div class="label">Computed in</div>
    <p>{_seconds(compute)} s (files written in {_seconds(timing.get("save_s"))} s)</p>
  </div>
</div>
<h3>Claims: the paper's numbers beside ours</h3>
{_claims_table(res.claims)}
<details><summary>Parameters, protocol and solver metadata of this figure</summary>{meta}
</details>
</section>"""


def _timings_table(results, timings: dict, failures: dict) -> str:
    rows = []
    for res in results:
        t = timings.get(res.number, {})
        rows.append(f"<tr><td><a href='#{res.stem}'>Fig. {res.number}</a></td>"
                    f"<td class=num>{_seconds(t.get('compute_s', res.elapsed_s))}</td>"
                    f"<td class=num>{_seconds(t.get('save_s'))}</td><td>{_e(t.get('worker', ''))}"
                    "</td></tr>")
    for number, msg in sorted(failures.items()):
        rows.append(f"<tr><td>Fig. {number}</td><td colspan=3 class=error>{_e(msg)}</td></tr>")
    return ("<table><thead><tr><th>Figure</th><th>Compute [s]</th><th>Write files [s]</th>"
            f"<th>Worker</th></tr></thead><tbody>{''.join(rows)}</tbody></table>")


def _normalise_keys(mapping) -> dict:
    out = {}
    for k, v in (mapping or {}).items():
        try:
            out[int(k)] = v
        except (TypeError, ValueError):
            continue
    return out


def build_report(out_dir, results, run_metadata: dict) -> Path:
    """Write ``report.html`` into ``out_dir`` and return its path.

    Parameters
    ----------
    out_dir : path-like
        Directory of the run; ``figNN.png`` files there are embedded when a result carries
        no live matplotlib figure (results computed in worker processes).
    results : sequence of FigureResult
        The figures of this run (``number``, ``title``, ``caption``, ``claims``,
        ``metadata``, ``elapsed_s``; ``figure`` optional).
    run_metadata : dict
        Provenance from :func:`hslds.report.run_metadata`, plus optionally ``timings``
        (figure number -> ``{"compute_s", "save_s", "worker"}``), ``total_s``,
        ``failures`` (figure number -> message) and ``command``.

    Returns
    -------
    pathlib.Path
        The report written (atomically: a temporary file renamed into place).

    Notes
    -----
    One self-contained file: PNGs as base64 data URIs, inline CSS and a few lines of
    inline script marking each image ``data-loaded="yes"`` once decoded. Verdicts are the
    ones the figure functions assigned (``hslds.paper.figures.VERDICTS``).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results = sorted(results, key=lambda r: r.number)
    meta = dict(run_metadata or {})
    timings = _normalise_keys(meta.pop("timings", {}))
    failures = _normalise_keys(meta.pop("failures", {}))
    total = meta.pop("total_s", float("nan"))
    versions = meta.pop("versions", {})
    counts = verdict_counts(results)
    n_claims = sum(counts.values())

    fail_html = ""
    if failures:
        items = "".join(f"<li>Fig. {n}: <span class=error>{_e(m)}</span></li>"
                        for n, m in sorted(failures.items()))
        fail_html = f"<h3>Figures that failed in this run</h3><ul>{items}</ul>"

    sections = "".join(_figure_section(r, out, timings.get(r.number, {})) for r in results)
    figs = ", ".join(str(r.number) for r in results) or "none"
    head_meta = [("hslds", meta.pop("hslds_version", "?")), ("date", meta.pop("date", "?")),
                 ("machine", meta.pop("machine", "?")), ("CPU", meta.pop("cpu", "?")),
                 ("cores", meta.pop("cpu_count", "?")), ("python", meta.pop("python", "?"))]
    head_meta += [(k, v) for k, v in versions.items()]
    head_meta += sorted(meta.items())
    head_meta.append(("total wall time [s]", _seconds(total)))

    doc = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>hslds reproduction report</title>
<style>{_CSS}</style>
<script>{_SCRIPT}</script>
</head>
<body>
<h1>hslds reproduction of the seed paper</h1>
<p class="sub">{_e(PAPER)}. Figures reproduced in this run: {_e(figs)};
{n_claims} claims checked; total wall time {_seconds(total)} s.</p>
<h2 id="summary">Summary of verdicts</h2>
{_counts_html(counts)}
{fail_html}
{_summary_table(results)}
{sections}
<h2 id="run">Run metadata</h2>
{_meta_list(head_meta)}
<h3>Per-figure timings</h3>
{_timings_table(results, timings, failures)}
</body></html>
"""
    path = out / REPORT_NAME
    tmp = path.with_name(f".{path.name}.{os.getpid()}.part")
    tmp.write_text(doc, encoding="utf-8")
    tmp.replace(path)
    return path
