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

from ..paper.figures._base import CHECK_VERDICTS, VERDICTS

__all__ = ["build_report", "verdict_counts", "check_counts", "other_counts", "REPORT_NAME",
           "GLOSSARY", "VERDICT_MEANING", "find_physics_md"]

REPORT_NAME = "report.html"
PHYSICS_NAME = "PHYSICS.md"
PAPER = ("B. Li, C. Shuai, J. Ma, \u201cMechanical characteristics analysis of high dimensional "
         "vibration isolation systems based on high-static-low-dynamic stiffness technology\u201d, "
         "Scientific Reports 14 (2024) 8212")

_BADGE_CLASS = {"reproduced": "ok", "differs": "differs", "not reproduced": "bad",
                "passed": "ok", "failed": "bad", "not computed": "none"}

#: what each verdict means (printed in the report)
VERDICT_MEANING = {
    "reproduced": "our value agrees with the paper's within the stated tolerance, or the "
                  "paper's qualitative statement holds on our data by the stated measure",
    "differs": "our value disagrees with the paper's but agrees, within a stated tolerance, "
               "with an independent expectation the explanation names (a closed form, the "
               "computed modes, PHYSICS.md); a known reason, checked in this run",
    "not reproduced": "neither holds, or our value is undetermined (NaN, no crossing, no "
                      "peak)",
    "passed": "a consistency check of our computation (closed form, identity of the model "
              "equations, tight reference integrator, computed modes, model validity) holds "
              "within its tolerance",
    "failed": "that check does not hold; the claim says where and by how much",
    "not computed": "the check's second method could not be run in this run (e.g. harmonic "
                    "balance did not converge for the figure's cases); the claim gives the "
                    "reason",
}

#: symbols and terms used in the figures and claims
GLOSSARY = {
    "HSLDS": "high-static-low-dynamic stiffness: an isolator stiff under its static load "
             "and soft for small motions about it",
    "QZS": "quasi-zero stiffness: the HSLDS limit with zero linear stiffness k_lz; here "
           "l_hat = 0.667 (k_lz = 0.0015), the paper's value (exactly 2/3 gives k_lz = 0)",
    "FRVIS": "floating raft vibration isolation system: machinery on a rigid raft on isolators",
    "HSLDS-FRVIS": "a floating raft on HSLDS isolators (the paper's system, 8 isolators)",
    "ELS": "equivalent linear system: the same raft with linear isolators (l_hat = 1)",
    "l_hat": "compression factor of the isolator's oblique springs (compressed / free "
             "length) at the rated load; k_lz = 1 - 2 (1 - l_hat)/l_hat, "
             "k_nz = (1 - l_hat^2)/l_hat^3",
    "k_lz, k_nz": "linear and cubic vertical stiffness of an isolator, in units of its static "
                  "stiffness k_z (and l_c)",
    "G": "the dimensionless weight G_a / (8 k_z l_c) carried at rated load (the paper's "
         "'load'; hslds's 'weight' in swing analyses, 'rated_load' of an isolator times 8)",
    "rho, phi": "the ship's roll and pitch angles [deg here; rad in the paper]",
    "x, y, z, alpha, beta, gamma": "the raft's displacements [l_c] and rotations about x, "
                                   "y, z [rad] at its centre of gravity",
    "l_c, b_c, h_c": "half length, half width and half height of the raft; lengths are in "
                     "units of l_c",
    "H_z": "installation height ratio |a_z| / h_c: how far below the centre of gravity the "
           "isolator tops sit (1 = at the raft's bottom)",
    "D_r": "distance ratio |a_y2| / b_c of the two middle isolator pairs (0.5 = equidistant)",
    "Omega": "dimensionless excitation frequency omega / omega_n, omega_n = sqrt(8 k_z / m)",
    "Omega_1 ... Omega_4": "the frequencies where T_z = 0 dB in Fig. 6 for l_hat = 0.667, "
                           "0.8, 0.9 and 1 (Omega_4 = sqrt(2), the ELS)",
    "T_x, T_y, T_z": "force transmissibility 20 log10(RMS transmitted force / RMS applied "
                     "force) in x, y, z [dB] (paper Eq. 12); below 0 dB the raft isolates",
    "xi": "dimensionless damping c omega_n / k_z (0.06)",
    "protocol": "how each frequency point starts: from rest (the paper's ode45 runs), or "
                "along a sweep up / down from the previous point's final state; a raft with "
                "coexisting steady states can answer differently",
    "envelope": "the range of T over the protocols at each Omega (shaded in Figs. 7-13)",
    "superharmonic / subharmonic": "response at k Omega (k = 2, 3, ...) / at Omega / k",
    "reduced model": "the paper's Eq. (3) (two isolators, load share 4) and Eq. (4) (one row "
                     "of four, load share 2) used for Figs. 2-5 (PHYSICS.md §2)",
    "full raft": "the 8-isolator raft of Eq. (1) (hslds.static_equilibrium)",
    "cubic law / exact law": "the paper's k_lz u + k_nz u^3 and the three-spring mechanism "
                             "it expands (hslds.ThreeSpringLaw)",
}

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
.badge { display: inline-block; padding: 1px 7px; border-radius: 10px; color: #fff;
         font-size: 12px; font-weight: 600; white-space: normal; max-width: 100%;
         text-align: center; line-height: 1.3; }
.kind { display: inline-block; font-size: 11px; color: var(--muted); border: 1px solid
        var(--line); border-radius: 3px; padding: 0 4px; margin-bottom: 2px; }
.small { font-size: 12px; color: var(--muted); }
h4 { font-size: 13.5px; margin: 10px 0 4px; }
dl.gloss { display: grid; grid-template-columns: minmax(120px, max-content) 1fr;
           gap: 2px 14px; margin: 6px 0; font-size: 13px; }
dl.gloss dt { font-weight: 600; } dl.gloss dd { margin: 0; }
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
  // layout evidence for a headless check: page width against the viewport, badges that
  // stick out of their table cell
  var de = document.documentElement, over = 0;
  document.querySelectorAll('td .badge').forEach(function (b) {
    var cell = b.closest('td').getBoundingClientRect(), r = b.getBoundingClientRect();
    if (r.right > cell.right + 0.5 || r.left < cell.left - 0.5) { over += 1; }
  });
  document.body.setAttribute('data-scroll-width', String(de.scrollWidth));
  document.body.setAttribute('data-client-width', String(de.clientWidth));
  document.body.setAttribute('data-badges-overflowing', String(over));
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
    """Paper claims under the paper's own conditions, per verdict (every verdict present):
    the report's headline tally. Consistency checks and evaluations under other protocols
    or models are not counted (:func:`check_counts`, :func:`other_counts`)."""
    counts = Counter({v: 0 for v in VERDICTS})
    for res in results:
        counts.update(c.verdict for c in res.claims if _counted(c))
    return counts


def other_counts(results) -> Counter:
    """Paper claims evaluated under other protocols or models, per verdict (not counted)."""
    counts = Counter({v: 0 for v in VERDICTS})
    for res in results:
        counts.update(c.verdict for c in res.claims
                      if _kind(c) == "paper claim" and not _counted(c))
    return counts


def check_counts(results) -> Counter:
    """Consistency checks per verdict ("passed", "failed")."""
    counts = Counter({v: 0 for v in CHECK_VERDICTS})
    for res in results:
        counts.update(c.verdict for c in res.claims if _kind(c) == "consistency check")
    return counts


def _kind(c) -> str:
    return getattr(c, "kind", "paper claim")


def _counted(c) -> bool:
    return _kind(c) == "paper claim" and bool(getattr(c, "paper_conditions", True))


def find_physics_md():
    """The PHYSICS.md of this source tree (repository root), or None."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        cand = parent / PHYSICS_NAME
        if cand.is_file() and (parent / "pyproject.toml").is_file():
            return cand
    return None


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


def _counts_html(counts: Counter, verdicts=VERDICTS) -> str:
    return '<p class="counts">' + "".join(
        f'{_badge(v)}<b>{counts[v]}</b>&nbsp;&nbsp;' for v in verdicts) + "</p>"


def _summary_table(results) -> str:
    rows = []
    for res in results:
        counted = [c for c in res.claims if _counted(c)]
        for c in counted:
            rows.append(
                f'<tr><td><a href="#{res.stem}">Fig. {res.number}</a></td>'
                f"<td>{_e(c.statement)}</td><td class=num>{_e(c.paper)}</td>"
                f"<td class=num>{_e(c.ours)}</td><td class=num>{_e(c.difference)}</td>"
                f"<td>{_badge(c.verdict)}</td></tr>")
        if not counted:
            rows.append(f'<tr><td><a href="#{res.stem}">Fig. {res.number}</a></td>'
                        '<td colspan=5><i>no paper claim under the paper\'s conditions for '
                        'this figure</i></td></tr>')
    return ("<table class=summary><colgroup><col style='width:6%'><col style='width:32%'>"
            "<col style='width:15%'><col style='width:28%'><col style='width:8%'>"
            "<col style='width:11%'></colgroup>"
            "<thead><tr><th>Figure</th><th>Paper's statement</th>"
            "<th>Paper</th><th>Ours</th><th>Difference</th><th>Verdict</th></tr></thead>"
            f"<tbody>{''.join(rows)}</tbody></table>")


def _checks_table(results) -> str:
    rows = "".join(
        f'<tr><td><a href="#{res.stem}">Fig. {res.number}</a></td><td>{_e(c.statement)}</td>'
        f"<td class=num>{_e(c.ours)}</td><td>{_e(c.tolerance)}</td>"
        f"<td>{_badge(c.verdict)}</td></tr>"
        for res in results for c in res.claims if _kind(c) == "consistency check")
    if not rows:
        return "<p><i>No consistency checks in this run.</i></p>"
    return ("<table class=summary><colgroup><col style='width:6%'><col style='width:34%'>"
            "<col style='width:37%'><col style='width:12%'><col style='width:11%'>"
            "</colgroup><thead><tr><th>Figure</th><th>Check</th><th>Ours</th>"
            f"<th>Tolerance</th><th>Verdict</th></tr></thead><tbody>{rows}</tbody></table>")


def _claim_details(c) -> str:
    parts = [f"<div class=explanation>{_e(c.explanation)}</div>"] if c.explanation else []
    for label, attr in (("tolerance", "tolerance"), ("fails if", "fails_if"),
                        ("model", "model")):
        v = getattr(c, attr, "")
        if v:
            parts.append(f"<div class=explanation><b>{label}:</b> {_e(v)}</div>")
    return "".join(parts)


def _claims_table(claims) -> str:
    if not claims:
        return "<p><i>This figure states no checkable claim.</i></p>"
    groups: dict = {}
    for c in claims:
        groups.setdefault(getattr(c, "setting", "") or "", []).append(c)
    out = []
    for setting, cs in groups.items():
        paper_cond = any(_counted(c) for c in cs)
        head = setting or "claims"
        note = (" (the paper's conditions: counted)" if paper_cond else
                " (not counted)")
        rows = "".join(
            f"<tr><td><span class=kind>{_e(_kind(c))}</span><br>{_e(c.statement)}"
            f"<div class=explanation><code>{_e(c.id)}</code></div></td>"
            f"<td class=num>{_e(c.paper)}</td><td class=num>{_e(c.ours)}</td>"
            f"<td class=num>{_e(c.difference)}</td><td>{_e(c.protocol)}</td>"
            f"<td>{_badge(c.verdict)}{_claim_details(c)}</td></tr>"
            for c in cs)
        out.append(
            f"<h4>{_e(head)}<span class=small>{_e(note)}</span></h4>"
            "<table class=claims><colgroup><col style='width:22%'><col style='width:11%'>"
            "<col style='width:19%'><col style='width:7%'><col style='width:14%'>"
            "<col style='width:27%'></colgroup>"
            "<thead><tr><th>Statement</th><th>Paper</th><th>Ours</th>"
            "<th>Difference</th><th>Protocol</th><th>Verdict and explanation</th></tr></thead>"
            f"<tbody>{rows}</tbody></table>")
    return "".join(out)


def _how_to_read(results, physics_link) -> str:
    meaning = "".join(f"<dt>{_badge(v)}</dt><dd>{_e(t)}</dd>" for v, t in VERDICT_MEANING.items())
    gloss = "".join(f"<dt>{_e(k)}</dt><dd>{_e(v)}</dd>" for k, v in GLOSSARY.items())
    assumptions: dict = {}
    for res in results:
        for k, v in ((getattr(res, "metadata", None) or {}).get("assumptions") or {}).items():
            assumptions.setdefault(k, v)
    assume = "".join(f"<li><b>{_e(k)}</b>: {_e(v)}</li>" for k, v in assumptions.items())
    phys = (f'<a href="{_e(physics_link)}">PHYSICS.md</a> (included beside this report)'
            if physics_link else "PHYSICS.md (not found in this installation)")
    return f"""
<h2 id="reading">How to read this report</h2>
<p>Each figure of the paper is recomputed in this run. Its claims are of two kinds:
<b>paper claims</b>, statements the paper makes about the figure, and <b>consistency
checks</b>, checks of our computation against something independent of it (a closed form,
an identity of the model equations, a tight reference integrator, the computed modes, the
model's validity). Only paper claims evaluated under the paper's own conditions (every
frequency point from rest; the paper's reduced models with its cubic isolator law) are
counted as reproduced / differs / not reproduced; the same statements under another
protocol or model are shown beside them, grouped by their conditions, and not counted.
Every claim states its tolerance, the result that would make it fail, and the model its
verdict uses. The physics specification this software follows, with the paper's errata,
is {phys}; the paper is cited as paper Eq. N.</p>
<h3>Verdicts</h3><dl class="gloss">{meaning}</dl>
<h3>Assumptions: what the paper does not state</h3>
<ul>{assume or "<li><i>none recorded</i></li>"}</ul>
<h3>Glossary</h3><dl class="gloss">{gloss}</dl>
"""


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
    statements = "".join(f"<li>{_e(t)}</li>" for t in dict.fromkeys(
        c.statement for c in res.claims if _kind(c) == "paper claim"))
    counts = Counter(c.verdict for c in res.claims if _counted(c))
    checks = Counter(c.verdict for c in res.claims if _kind(c) == "consistency check")
    tally = " ".join(f"{_badge(v)} {counts[v]}" for v in VERDICTS if counts[v])
    tally += ("" if not sum(checks.values()) else " <span class=small>checks:</span> "
              + " ".join(f"{_badge(v)} {checks[v]}" for v in CHECK_VERDICTS if checks[v]))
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
    <div class="label">Verdicts (paper claims under the paper's conditions)</div>
    <p>{tally or "<i>no claims</i>"}</p>
    <div class="label">Computed in</div>
    <p>{_seconds(compute)} s (files written in {_seconds(timing.get("save_s"))} s)</p>
  </div>
</div>
<h3>Claims: the paper's numbers beside ours, grouped by conditions</h3>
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


def build_report(out_dir, results, run_metadata: dict, *, physics_md="auto") -> Path:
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
    physics_md : path-like, "auto" or None
        The specification copied beside the report as ``PHYSICS.md`` and linked from it
        ("auto": the source tree's, :func:`find_physics_md`; None: not included).

    Returns
    -------
    pathlib.Path
        The report written (atomically: a temporary file renamed into place).

    Notes
    -----
    One self-contained file (plus the linked ``PHYSICS.md``): PNGs as base64 data URIs,
    inline CSS and a few lines of inline script marking each image ``data-loaded="yes"``
    once decoded and recording the page's layout (scroll width, badges outside their cell)
    for a headless browser check. Verdicts are the ones the figure functions assigned
    (``hslds.paper.figures.VERDICTS`` for paper claims, ``CHECK_VERDICTS`` for checks).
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
    others = other_counts(results)
    checks = check_counts(results)
    n_claims = sum(counts.values())
    physics_link = None
    src = find_physics_md() if physics_md == "auto" else physics_md
    if src is not None and Path(src).is_file():
        dst = out / PHYSICS_NAME
        if Path(src).resolve() != dst.resolve():
            tmp = dst.with_name(f".{dst.name}.{os.getpid()}.part")
            tmp.write_bytes(Path(src).read_bytes())
            tmp.replace(dst)
        physics_link = PHYSICS_NAME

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
{n_claims} paper claims under the paper's conditions, {sum(others.values())} further
evaluations of them under other protocols or models, {sum(checks.values())} consistency
checks; total wall time {_seconds(total)} s.</p>
<p class="small"><a href="#reading">How to read this report</a> (verdicts, assumptions,
glossary){' &middot; <a href="' + physics_link + '">PHYSICS.md</a>' if physics_link else ''}
&middot; <a href="#checks">consistency checks</a> &middot; <a href="#run">run metadata</a></p>
<h2 id="summary">Summary of verdicts</h2>
<h3>Paper claims under the paper's conditions ({n_claims}, counted)</h3>
{_counts_html(counts)}
<h3>The same claims under other protocols or models ({sum(others.values())}, not counted)</h3>
{_counts_html(others)}
<h3>Consistency checks ({sum(checks.values())}, not counted)</h3>
{_counts_html(checks, CHECK_VERDICTS)}
{fail_html}
<h3>Paper claims under the paper's conditions</h3>
{_summary_table(results)}
{_how_to_read(results, physics_link)}
<h2 id="checks">Consistency checks</h2>
{_checks_table(results)}
{sections}
<h2 id="references">References</h2>
<ol><li>{_e(PAPER)} (the seed paper; its equations are cited as paper Eq. N).</li>
<li>hslds {_e(PHYSICS_NAME)}: the physics specification and the paper's errata.</li></ol>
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
