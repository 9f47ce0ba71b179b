"""Which source a study records: the commit stamped into the extension at build time
(build.rs, ``_core.build_info``) and, for an editable install, the work tree's HEAD.

A real non-editable install (``pip install .`` into a fresh venv) takes minutes, too long
for the suite; the check run by hand is described in docs/reference/provenance.md. Here: the build stamp's contract, the rule that chooses
between the witnesses, and that a study's files carry both.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

import granjam
from granjam import _build, _core
from granjam.study import units

REPO = Path(__file__).resolve().parents[1]
HEX40 = re.compile(r"^[0-9a-f]{40}$")


def git(*args: str) -> str | None:
    try:
        out = subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True, timeout=10)
    except OSError:
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def test_build_info_contract():
    info = _core.build_info()
    assert set(info) == {"git_commit", "git_dirty", "version"}
    assert info["git_commit"] is None or HEX40.match(info["git_commit"])
    assert info["git_dirty"] in (None, True, False)
    assert info["git_dirty"] is None or info["git_commit"] is not None  # no flag without a commit
    assert info["version"] == granjam.__version__.split("+")[0] or granjam.__version__ == "0+unknown"
    assert _build.build_info() == info and _build.build_info() is not _build.build_info()  # a copy


@pytest.mark.skipif(git("rev-parse", "HEAD") is None, reason="not a git checkout")
def test_a_build_from_this_checkout_is_stamped_with_a_commit_of_it():
    commit = _core.build_info()["git_commit"]
    assert commit is not None, "built from a checkout, the extension should carry its commit"
    # The extension may be older than HEAD (a Python-only commit does not rebuild it),
    # but it was built from a commit of this repository.
    assert git("cat-file", "-t", commit) == "commit"


def test_work_tree_is_asked_only_for_this_package_folder(monkeypatch, tmp_path):
    tree = _build.work_tree()
    if git("rev-parse", "--show-toplevel") is not None and Path(granjam.__file__).parent == REPO / "python" / "granjam":
        assert tree == {"git_commit": git("rev-parse", "HEAD"), "git_dirty": tree["git_dirty"]}
        assert isinstance(tree["git_dirty"], bool)
    # A copy of the package inside another repository (a venv in a project's folder) is
    # no checkout of granjam: that repository's HEAD is not granjam's commit.
    other = tmp_path / "project"
    (other / "lib" / "granjam").mkdir(parents=True)
    if subprocess.run(["git", "init", "-q", str(other)], capture_output=True).returncode != 0:
        pytest.skip("git is not available")
    _build.work_tree.cache_clear()
    monkeypatch.setattr(_build, "_PACKAGE", other / "lib" / "granjam")
    try:
        assert _build.work_tree() is None
    finally:
        _build.work_tree.cache_clear()


@pytest.mark.parametrize(
    "tree, built, expected",
    [
        # editable, extension built at an older commit: both recorded, the work tree chosen
        (
            {"git_commit": "a" * 40, "git_dirty": True},
            {"git_commit": "b" * 40, "git_dirty": False, "version": "0"},
            {"git_commit": "a" * 40, "git_dirty": True, "git_source": "work tree", "build_commit": "b" * 40},
        ),
        # non-editable install: the build stamp is the only witness
        (
            None,
            {"git_commit": "b" * 40, "git_dirty": False, "version": "0"},
            {"git_commit": "b" * 40, "git_dirty": False, "git_source": "build", "build_commit": "b" * 40},
        ),
        # built from a source distribution, installed: nothing known, said as None
        (
            None,
            {"git_commit": None, "git_dirty": None, "version": "0"},
            {"git_commit": None, "git_dirty": None, "git_source": None, "build_commit": None},
        ),
    ],
)
def test_provenance_rule(monkeypatch, tree, built, expected):
    monkeypatch.setattr(_build, "work_tree", lambda: tree)
    monkeypatch.setattr(_build, "build_info", lambda: dict(built))
    assert _build.provenance() == expected
    assert units.git_commit() == expected["git_commit"]


def test_a_study_records_both_witnesses(tmp_path):
    spec = granjam.StudySpec(
        model=granjam.Model(delta=0.05), gammas=(0.5,), apertures=(2.5,), n=40, width=6.0,
        equilibration_taps=1, production_taps=2, save_every=1, replicas=1, seed=3,
    )  # fmt: skip
    study = granjam.run_study(tmp_path / "s", spec, progress=False)
    session = study.meta["sessions"][-1]
    assert {k: session[k] for k in ("git_commit", "git_dirty", "git_source", "build_commit")} == _build.provenance()
    assert units.file_meta(spec)["build_commit"] == _core.build_info()["git_commit"]
