"""The README's Python example runs as written (with fewer taps)."""

from __future__ import annotations

from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_example_runs():
    text = README.read_text()
    start = text.index("```python") + len("```python")
    code = text[start : text.index("```", start)]
    assert "steady_state" in code and "discharge" in code
    code = code.replace("equilibration_taps=100, production_taps=200", "equilibration_taps=2, production_taps=10")
    exec(compile(code, "README.md", "exec"), {})
