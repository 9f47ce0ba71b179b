"""The API reference (mkdocs.yml, docs/api/) covers granjam's public API: every name in
``granjam.__all__`` has an entry (``::: granjam.NAME``, or its module's page), and every
page in the folder is in the site's navigation. CI builds the site itself with
``mkdocs build --strict``; this check runs without mkdocs."""

from __future__ import annotations

import importlib
import re
import types
from pathlib import Path

import granjam

ROOT = Path(__file__).resolve().parents[1]
API = ROOT / "docs" / "api"


def entries() -> set[str]:
    found = set()
    for page in API.glob("*.md"):
        found |= set(re.findall(r"^::: granjam\.([\w.]+)", page.read_text(), flags=re.M))
    return found


def test_every_public_name_has_an_entry():
    documented = entries()
    missing = sorted(n for n in granjam.__all__ if n != "__version__" and n not in documented)
    assert not missing, f"names of granjam.__all__ without an entry in docs/api/: {missing}"


def test_every_name_of_granjam_stats_has_an_entry():
    # granjam.stats is public through its module (the statistics of discharges and of
    # sequences of avalanches); two of its names are also granjam's own.
    documented = entries()
    missing = sorted(
        n
        for n in granjam.stats.__all__
        if f"stats.{n}" not in documented and (n not in granjam.__all__ or n not in documented)
    )
    assert not missing, f"names of granjam.stats.__all__ without an entry in docs/api/: {missing}"


def test_every_entry_names_something_that_exists():
    for entry in entries():
        obj, path = granjam, "granjam"
        for part in entry.split("."):
            path += f".{part}"
            if not hasattr(obj, part) and isinstance(obj, types.ModuleType):
                # A submodule granjam does not import itself (granjam.options, which
                # mkdocstrings imports by name): found only once another test imported it.
                try:
                    importlib.import_module(path)
                except ModuleNotFoundError:
                    pass
            assert hasattr(obj, part), f"docs/api/ documents granjam.{entry}, which does not exist"
            obj = getattr(obj, part)


def test_every_page_is_in_the_navigation():
    config = (ROOT / "mkdocs.yml").read_text()
    assert "docs_dir: docs/api" in config
    for page in API.glob("*.md"):
        assert re.search(rf":\s*{re.escape(page.name)}\s*$", config, flags=re.M), (
            f"{page.name} is not in mkdocs.yml's nav"
        )
