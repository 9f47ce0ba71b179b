"""granjam.Scene and granjam.Opening: the box and its openings as values, accepted
wherever a box width is, crossing to the core through one converter."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import numpy as np
import pytest

import granjam
from granjam import Model, Opening, Scene

MODEL = Model(delta=0.05)
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def packing():
    return granjam.deposit(granjam.random_initial(120, 8.0, seed=3), 8.0, MODEL, seed=3)


def test_the_default_scene_is_the_papers_box():
    assert Scene() == granjam.paper.SCENE and Scene().width == 24.78 == granjam.paper.WIDTH
    assert Scene().openings == ()
    s = Scene(10.0, openings=[Opening(1.5, center=2.0), 2.5])
    assert s.openings == (Opening(1.5, 2.0), Opening(2.5, 5.0))  # a bare width goes in the middle
    assert Scene.from_dict(json.loads(s.to_json())) == s == Scene.from_json(s.to_json()) == Scene.from_toml(s.to_toml())
    assert s.key != Scene(10.0).key and s.replace(width=12.0).openings[1] == Opening(2.5, 5.0)
    assert s.closed() == Scene(10.0) and s.with_opening(3.0).openings == (Opening(3.0, 5.0),)


@pytest.mark.parametrize(
    "kwargs,exc,match",
    [
        (dict(width=0.5), ValueError, "width"),
        (dict(width="24"), TypeError, "width"),
        (dict(width=1e5), ValueError, "width must be at most"),
        (dict(width=10.0, openings=[Opening(2.0, 11.0)]), ValueError, "on the base"),
        (dict(width=10.0, openings=[Opening(2.0, 4.0), Opening(2.0, 5.0)]), ValueError, "overlap"),
        (dict(width=10.0, openings=[Opening(2.0, 8.0), Opening(2.0, 2.0)]), ValueError, "left to right"),
        (dict(width=10.0, openings=2.0), TypeError, "iterable"),
        (dict(width=10.0, openings=["2"]), TypeError, "opening"),
    ],
)
def test_bad_scenes_are_refused(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        Scene(**kwargs)


@pytest.mark.parametrize(
    "args,exc,match",
    [((0.0,), ValueError, "> 0"), ((float("nan"),), ValueError, "finite"), (("2",), TypeError, "real number")],
)
def test_bad_openings_are_refused(args, exc, match):
    with pytest.raises(exc, match=match):
        Opening(*args)


def test_a_width_is_shorthand_for_its_box(packing):
    pos = granjam.random_initial(120, Scene(8.0), seed=3)
    assert np.array_equal(pos, granjam.random_initial(120, width=8.0, seed=3))
    same = granjam.deposit(pos, Scene(8.0), MODEL, seed=3)
    assert same == packing and same.scene == Scene(8.0) and packing.width == 8.0
    assert granjam.Packing(packing.positions, packing.supports, 8.0) == packing
    with pytest.raises(ValueError, match="not both"):
        granjam.deposit(pos, Scene(8.0), MODEL, width=8.0)


def test_a_packing_keeps_its_scene_through_taps_and_discharges(packing):
    scene = Scene(8.0, openings=[2.5])
    p = granjam.Packing(packing.positions, packing.supports, scene)
    tapped = granjam.tap(p, 0.5, model=MODEL, seed=1)
    assert tapped.scene == scene
    # The scene's one opening is what a bare discharge opens: the same flow as the shorthand.
    a = granjam.discharge(tapped, model=MODEL, seed=2)
    b = granjam.discharge(tapped, 2.5, model=MODEL, seed=2)
    c = granjam.discharge(tapped, opening=Opening(2.5, 4.0), model=MODEL, seed=2)
    assert a.avalanche_size == b.avalanche_size == c.avalanche_size > 0
    assert np.array_equal(a.exited, b.exited) and np.array_equal(a.exited, c.exited)
    assert a.opening == Opening(2.5, 4.0) and a.packing.scene == scene
    with pytest.raises(ValueError, match="has 0 openings"):
        granjam.discharge(packing, model=MODEL)
    with pytest.raises(ValueError, match="not both"):
        granjam.discharge(tapped, 2.5, opening=Opening(2.5), model=MODEL)


def test_the_reference_kernel_takes_the_same_scene(packing):
    plain = Model(delta=0.05, kernel="plain")
    pos = granjam.random_initial(30, 5.0, seed=1)
    assert granjam.reference.deposit(pos, Scene(5.0), plain, seed=1) == granjam.deposit(pos, 5.0, plain, seed=1)
    ref = granjam.reference.discharge(packing, opening=Opening(2.0), model=plain, seed=4)
    core = granjam.discharge(packing, opening=Opening(2.0), model=plain, seed=4)
    assert np.array_equal(ref.exited, core.exited) and ref.opening == core.opening


def test_batches_take_openings_as_values(packing):
    """A width is the opening of that width in the middle; an Opening goes anywhere."""
    shorthand = granjam.discharges([packing], [2.0, 2.5], model=MODEL, seed=1)
    explicit = granjam.discharges([packing], [Opening(2.0, 4.0), Opening(2.5)], model=MODEL, seed=1)
    assert shorthand.equals(explicit)
    moved = granjam.discharges([packing], [Opening(2.0, 1.5)], model=MODEL, seed=1)
    assert moved["D"].tolist() == [2.0] and moved["s"].iloc[0] >= 1  # the disks over it fall at once
    with pytest.raises(ValueError, match="on the base"):
        granjam.discharges([packing], [Opening(2.0, 9.0)], model=MODEL)


def test_recorded_studies_keep_their_keys():
    """A study recorded before the scene and the protocol became values reads back with
    the key its files carry (docs/data/paper_natural)."""
    record = json.loads((ROOT / "docs" / "data" / "paper_natural" / "study.json").read_text())
    spec = granjam.StudySpec.from_dict(record["spec"])
    assert spec.key == record["study_key"]
    flat = spec.to_dict()
    assert flat.pop("model") == {**record["spec"]["model"], "exit_rule": "at_base"}  # a later field, at its default
    assert flat == {k: v for k, v in record["spec"].items() if k != "model"}
    # Off-centre openings need the structured form, and round-trip through it.
    moved = spec.replace(openings=[Opening(2.0, 10.0)])
    assert "protocol" in moved.to_dict() and granjam.StudySpec.from_dict(moved.to_dict()) == moved
    assert moved.key != spec.key


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level >= 1:
            out.add(("." * node.level) + (node.module or ""))
    return out


def test_layering():
    """discharging does not know tapping (jamming composes them), and the reference
    kernel, the executable specification, imports only the values of the front end."""
    pkg = ROOT / "python" / "granjam"
    assert not {".tapping", ".jamming"} & _imports(pkg / "discharging.py")
    values = {"..", "..model", "..packing", "..scene", "..records", ".._checks", ".._core"}
    for path in (pkg / "reference").glob("*.py"):
        outside = {m for m in _imports(path) if m.startswith("..")} - values
        assert not outside, f"{path.name} imports {outside}"
