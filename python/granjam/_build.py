"""Which source granjam runs from, for the provenance of a study.

Two witnesses, and the rule between them:

- the **build stamp**, :func:`granjam._core.build_info`: the commit (and dirty flag)
  that ``build.rs`` compiled into the extension. Every install has it when it was built
  from a git checkout, a non-editable one (``pip install .``, a wheel) included.
- the **work tree**, asked at run time with ``git``: only when this package's folder is
  ``python/granjam`` of a git checkout, i.e. an editable install or a source tree. A
  wheel installed into a virtual environment that happens to sit inside some git
  repository is not asked: that repository's commit says nothing about granjam.

An editable install runs the work tree's Python files, which may be newer than the
compiled extension (a commit of Python changes does not rebuild it), so there the work
tree is preferred; :func:`provenance` records the build stamp beside it, so a
difference is visible. Elsewhere the build stamp is the only witness.
"""

from __future__ import annotations

import functools
import subprocess
from pathlib import Path
from typing import Any

from . import _core

__all__ = ["build_info", "provenance", "source_commit", "work_tree"]

_PACKAGE = Path(__file__).resolve().parent


def build_info() -> dict[str, Any]:
    """What the extension was built from.

    Returns
    -------
    dict
        ``git_commit`` (40 hex digits, or None when built outside a git checkout),
        ``git_dirty`` (True when tracked files differed from that commit as the build
        began, None when unknown) and ``version`` (the crate's version).
    """
    return dict(_core.build_info())


def _git(folder: Path, *args: str) -> str | None:
    try:
        out = subprocess.run(["git", *args], cwd=folder, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


@functools.lru_cache(maxsize=1)
def work_tree() -> dict[str, Any] | None:
    """The git checkout this package runs from, or None when it runs from an install.

    Returns
    -------
    dict or None
        ``{"git_commit": HEAD, "git_dirty": bool or None}`` when this package's folder
        is ``python/granjam`` at the top of a git work tree (an editable install or a
        source tree); otherwise None.
    """
    top = _git(_PACKAGE, "rev-parse", "--show-toplevel")
    if not top or Path(top).resolve() / "python" / "granjam" != _PACKAGE:
        return None
    commit = _git(_PACKAGE, "rev-parse", "HEAD")
    if not commit:
        return None
    status = _git(_PACKAGE, "status", "--porcelain", "--untracked-files=no")
    return {"git_commit": commit, "git_dirty": None if status is None else bool(status)}


def provenance() -> dict[str, Any]:
    """The source fields of a study's provenance.

    Returns
    -------
    dict
        ``git_commit``: the work tree's HEAD for an editable install, else the build
        stamp's commit (None when neither is known); ``git_dirty``: the same witness's
        dirty flag; ``git_source``: ``"work tree"``, ``"build"`` or None, which witness
        that is; ``build_commit``: the build stamp's commit, always recorded, so that an
        editable install whose extension was compiled at another commit shows both.
    """
    built = build_info()
    tree = work_tree()
    chosen, source = (tree, "work tree") if tree else (built, "build" if built["git_commit"] else None)
    return {
        "git_commit": chosen["git_commit"],
        "git_dirty": chosen["git_dirty"],
        "git_source": source,
        "build_commit": built["git_commit"],
    }


def source_commit() -> str | None:
    """The commit granjam runs from (:func:`provenance`'s ``git_commit``)."""
    return provenance()["git_commit"]
