"""The ``notebook`` extra: with ipywidgets installed, tqdm's notebook bar (what
``tqdm.auto`` picks in Jupyter, and so what granjam's progress bars are there) can be
made; without it tqdm refuses with "IProgress not found". The notebook itself runs in
tests/test_examples.py."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]


def test_the_extras_are_declared():
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert any(req.startswith("ipywidgets") for req in extras["notebook"])
    assert any(req.startswith("mkdocstrings[python]") for req in extras["docs"])


def test_a_notebook_bar_renders_with_ipywidgets(capsys):
    pytest.importorskip("ipywidgets")
    from tqdm.notebook import tqdm

    bar = tqdm(total=3, desc="units")  # raises ImportError("IProgress not found...") without ipywidgets
    bar.update(3)
    bar.close()
    assert bar.n == 3 and bar.container is not None
