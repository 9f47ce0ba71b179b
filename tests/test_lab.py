"""The lab's scripts (lab/*.py, not lab/archive/) still run: each imports without
simulating anything, its --help exits 0 and is its own, and lab/README.md indexes every
one of them. The studies themselves are too long for CI; lab/README.md says how each runs.
"""

from __future__ import annotations

import ast
import importlib.util
import os
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

import granjam

ROOT = Path(__file__).resolve().parents[1]
LAB = ROOT / "lab"
SCRIPTS = sorted(LAB.glob("*.py"))
NAMES = [p.stem for p in SCRIPTS]

# granjam's entry points that simulate: none may run while a script is imported.
SIMULATIONS = [
    "deposit", "tap", "steady_state", "jamming", "discharge", "discharges", "discharge_repeated",
    "random_initial", "run_study",
]  # fmt: skip


def test_the_lab_is_where_it_should_be():
    assert len(SCRIPTS) >= 19, SCRIPTS
    assert not list(ROOT.glob("scripts/*.py")), "scripts/ became lab/ (and tools/)"
    assert (ROOT / "tools" / "mdtable.py").exists() and (ROOT / "tools" / "docs_tables.py").exists()


@pytest.fixture
def lab_path(monkeypatch):
    """sys.path as ``python lab/NAME.py`` has it (lab/ first), restored afterwards, and
    the lab's own modules the import adds to sys.modules removed again. Only the lab's:
    removing a library the script imported first (matplotlib.pyplot) would leave two
    copies of it, the later tests' and the objects made before, and matplotlib then
    refuses its own GridSpec ("Single argument to subplot must be a three-digit integer")."""
    monkeypatch.syspath_prepend(str(LAB))
    before = set(sys.modules)
    yield
    for name in set(sys.modules) - before:
        where = getattr(sys.modules[name], "__file__", None) or ""
        if name.startswith("lab_") or Path(where).resolve().is_relative_to(LAB.resolve()):
            del sys.modules[name]


def _forbid(name):
    def simulate(*args, **kwargs):
        raise AssertionError(f"granjam.{name} called at import time")

    return simulate


@pytest.mark.parametrize("path", SCRIPTS, ids=NAMES)
def test_imports_without_simulating(path, lab_path, monkeypatch):
    for name in SIMULATIONS:
        monkeypatch.setattr(granjam, name, _forbid(name))
    monkeypatch.setattr(granjam.reference, "deposit", _forbid("reference.deposit"))
    spec = importlib.util.spec_from_file_location(f"lab_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert callable(getattr(module, "main", None)), f"{path.name} has no main()"


def _help(path: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(path.relative_to(ROOT)), "--help"], cwd=ROOT, capture_output=True, text=True, timeout=120
    )


@pytest.fixture(scope="module")
def helps():
    """Every script's ``--help``, run side by side (each is an interpreter start and the
    imports, about a second of CPU: in turn they would take most of this file's time)."""
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        return dict(zip(NAMES, pool.map(_help, SCRIPTS)))


@pytest.mark.parametrize("path", SCRIPTS, ids=NAMES)
def test_help(path, helps):
    proc = helps[path.stem]
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("usage:"), proc.stdout[:200]
    # Its own help: the module docstring's first line, and how to run it from its place.
    first = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))).splitlines()[0]
    assert " ".join(first.split()) in " ".join(proc.stdout.split())
    assert f"lab/{path.name}" in proc.stdout
    assert "scripts/" not in proc.stdout


def test_extremes_slow_calls_bind_to_the_current_api():
    # The slow cases are not run in CI, so their calls are checked against granjam's
    # signatures: a removed keyword must fail here, not become a row of the table.
    proc = subprocess.run(
        [sys.executable, "lab/extremes_slow.py", "--check"], cwd=ROOT, capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0, proc.stderr
    assert re.search(r"\d+ cases, 0 wrong calls", proc.stdout), proc.stdout


def test_extremes_slow_check_catches_a_removed_keyword(lab_path):
    import extremes_slow

    cases = {"old keyword": ("", "granjam.deposit([[5, 3]], 10.0, kernel='fast')")}
    assert extremes_slow.check_calls(cases) == [
        "old keyword: granjam.deposit: got an unexpected keyword argument 'kernel'"
    ]


def test_the_readme_indexes_every_script():
    text = (LAB / "README.md").read_text(encoding="utf-8")
    listed = re.findall(r"^\| `([\w/]+)\.py` \|", text, flags=re.M)
    assert sorted(n for n in listed if "/" not in n) == sorted(NAMES)
    for archived in (n for n in listed if n.startswith("archive/")):
        assert (LAB / f"{archived}.py").exists(), archived


def test_delta_gate_fit_recovers_a_line_and_its_intercept_error(lab_path):
    # The gate's extrapolation δ → 0 is the intercept of a weighted line; on points exactly
    # on a line it is that line (χ² = 0), and with equal errors σ its error is the textbook
    # σ √(Σx² / (n Σx² − (Σx)²)).
    import delta_gate
    import numpy as np

    x = np.array([0.0062, 0.003, 0.0015])
    fit = delta_gate.weighted_line(x, 0.754 - 0.2 * x, np.full(3, 0.001))
    assert fit["a"] == pytest.approx(0.754) and fit["b"] == pytest.approx(-0.2)
    assert fit["chi2"] == pytest.approx(0.0, abs=1e-12) and fit["dof"] == 1
    expected = 0.001 * np.sqrt((x**2).sum() / (3 * (x**2).sum() - x.sum() ** 2))
    assert fit["a_err"] == pytest.approx(expected)


def test_delta_gate_n_of_k_measures_are_counts_per_particle(lab_path):
    # n(k) enters the gate as arches of k disks per particle, per packing, with the same
    # errors as the other packing measures; data without the counts (the box's first run)
    # give no n(k) rows, and a scene built for one opening (the hopper) gives its packing
    # measures per opening.
    import delta_gate
    import pandas as pd

    rows = []
    for chain in range(2):
        for tap in range(20):
            counts = {"nk2": 10 + chain, "nk3": 4, "nk4": 2, "nk5": 1, "nk6plus": tap % 2}
            rows.append({"gamma": 1.0, "delta": 0.0062, "chain": chain, "tap": tap, "phi": 0.75,
                         "arches_per_particle": 0.2, "mean_arch_size": 2.2, "disks": 100, **counts})  # fmt: skip
    packings = pd.DataFrame(rows)
    discharges = pd.DataFrame(columns=["gamma", "delta", "chain", "tap", "D", "s", "jammed"])
    m = delta_gate.measures_of(packings, discharges).set_index("measure")
    assert m.loc["nk2_pp", "value"] == pytest.approx(0.105) and m.loc["nk6plus_pp", "value"] == pytest.approx(0.005)
    # The two chains differ by 0.01 in n(2) per particle: between-chain error 0.005.
    assert m.loc["nk2_pp", "err"] == pytest.approx(0.005)
    old = delta_gate.measures_of(packings.drop(columns=list(delta_gate.NK_COLUMNS)), discharges)
    assert set(old["measure"]) == {"phi", "arches_per_particle", "mean_arch_size"}
    hopper = delta_gate.measures_of(packings.assign(made_for_D=2.5), discharges)
    assert {"phi_D2.5", "nk3_pp_D2.5"} <= set(hopper["measure"])
    assert delta_gate.label_of("nk6plus_pp_D2.5") == ("n(6+) per particle (D = 2.5 scene)", 6)


def test_delta_gate_scenes_run_and_report_n_of_k(lab_path, tmp_path, monkeypatch):
    # A tiny cell of each new scene (a few disks, two packings) runs in the scene its study
    # defines and is reported with its arch counts; the box keeps the first run's names.
    import delta_gate
    import pandas as pd

    monkeypatch.setattr(delta_gate, "PACKINGS", 2)
    monkeypatch.setattr(delta_gate, "EQUILIBRATION", {1.0: 1})
    for scene in ("hopper", "obstacle", "mix14"):
        monkeypatch.setitem(delta_gate.SCENE_N, scene, 40)
    assert delta_gate.cell_name(1.0, 0.0062, 3) == "g1_d0.0062_c3"
    assert delta_gate.parse_scene("box:7") == ("box", 7)
    with pytest.raises(ValueError, match="--scene"):
        delta_gate.parse_scene("silo")
    out = tmp_path / "out"
    for scene in ("hopper", "obstacle", "mix14"):
        delta_gate.run_cell(out, scene, 1.0, 0.0062, 0)
        study = granjam.load(next((out / delta_gate.cell_name(1.0, 0.0062, 0, scene)).glob("**/study.json")).parent)
        if scene == "hopper":
            assert len(study.spec.scene.walls) == 2
        elif scene == "obstacle":
            assert study.spec.scene.obstacles[0].radius == 1.0
        else:
            assert study.spec.protocol.sizes == granjam.Bidisperse(1.4)
    args = type("Args", (), {})()
    for scene in ("hopper", "obstacle", "mix14"):
        args.out, args.scene, args.data = str(out), scene, str(tmp_path / scene)
        delta_gate.cmd_report(args)
        packings = pd.read_csv(tmp_path / scene / "packings.csv.gz")
        cells = pd.read_csv(tmp_path / scene / "cells.csv")
        assert list(cells["scene"]) == [scene]
        assert set(delta_gate.NK_COLUMNS) <= set(packings.columns) and (packings["disks"] == 40).all()
        # The counts are those of the saved packings' arches.
        total = packings[list(delta_gate.NK_COLUMNS)].sum(axis=1)
        assert (total == packings["arches_per_particle"] * 40).all()
        made_for = sorted(packings["made_for_D"].dropna().unique())
        assert made_for == ([2.0, 2.5, 3.0] if scene == "hopper" else [])
        discharges = pd.read_csv(tmp_path / scene / "discharges.csv.gz")
        assert sorted(discharges["D"].unique()) == [2.0, 2.5, 3.0]
    # A report into a folder whose cells.csv lists cells OUT does not hold (the box's first
    # run, whose packings are gone) would drop them: refused.
    cells = pd.read_csv(tmp_path / "mix14" / "cells.csv")
    pd.concat([cells, cells.assign(chain=5)]).to_csv(tmp_path / "mix14" / "cells.csv", index=False)
    with pytest.raises(SystemExit, match="would drop them"):
        delta_gate.cmd_report(args)


def test_delta_gate_refuses_a_done_cell_of_another_protocol(lab_path, tmp_path, monkeypatch):
    # A cell with its cell.json is skipped on a rerun, but only if it holds the studies the
    # run would make: a changed protocol is refused by name, not silently kept.
    import dataclasses

    import delta_gate

    original = delta_gate.studies_of

    def tiny(taps):
        def studies(scene, gamma, delta, chain):
            return [
                (sub, dataclasses.replace(spec, protocol=spec.protocol.replace(
                    n=40, equilibration_taps=1, production_taps=taps, save_every=1)), d)
                for sub, spec, d in original(scene, gamma, delta, chain)
            ]  # fmt: skip

        return studies

    monkeypatch.setattr(delta_gate, "studies_of", tiny(2))
    delta_gate.run_cell(tmp_path, "box", 1.0, 0.0062, 0)
    assert delta_gate.run_cell(tmp_path, "box", 1.0, 0.0062, 0) == 0.0  # done: skipped
    monkeypatch.setattr(delta_gate, "studies_of", tiny(3))
    with pytest.raises(ValueError, match="other parameters"):
        delta_gate.run_cell(tmp_path, "box", 1.0, 0.0062, 0)
