"""Every ```python block of docs/model.md runs, in order, from the repository root.

Blocks fenced as ```python-fragment are pieces of library source shown for explanation
(they only make sense inside a function of hslds) and are not run.
"""

import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "model.md"


def _blocks():
    text = DOC.read_text(encoding="utf-8")
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


def test_docs_model_python_blocks_run(monkeypatch, capsys):
    blocks = _blocks()
    assert len(blocks) >= 8  # the page's examples are really found
    monkeypatch.chdir(ROOT)
    namespace = {"__name__": "docs_model"}
    for k, code in enumerate(blocks):
        exec(compile(code, f"{DOC.name}[python block {k + 1}]", "exec"), namespace)
    out = capsys.readouterr().out
    # the error example printed the key path; the QZS coefficients were printed
    assert "config key 'layout.l_hat' = 1.5" in out
    assert "(0.0, 1.875" in out


def test_docs_model_fragment_is_not_collected_as_python():
    text = DOC.read_text(encoding="utf-8")
    assert "```python-fragment" in text
    assert all("elif kind == KIND_TANH" not in b for b in _blocks())
