"""A polygon wherever a scene goes beyond the core (issue 31, item 3): ``granjam scene
--polygon``, the study file's ``[[scene.polygons]]`` tables and the study's key, the
discharges of several packings, the drawings (plot_packing, the report's scene figure,
the animation) and the report's words. The exports are tests/test_io_polygons.py's; the
polygon itself, its checks and its contacts tests/test_polygons.py's."""

from __future__ import annotations

import numpy as np
import pytest
import tomllib

import granjam
from granjam import BASE, NONE, Model, Packing, Polygon, Scene, StudySpec
from granjam.cli import main

PLATE = Polygon([(4.5, 3.0), (7.5, 3.0), (7.5, 3.4), (4.5, 3.4)])
TRIANGLE = Polygon([(5.0, 3.0), (7.0, 3.0), (6.0, 4.5)])
# The plain kernel: what is drawn or said of a packing does not depend on the kernel.
PLAIN = Model(delta=0.05, kernel="plain")


def _deposit(scene: Scene, n: int, seed: int) -> Packing:
    p = granjam.deposit(granjam.random_initial(n, scene, seed=seed), scene, PLAIN, seed=seed)
    assert p.is_deposited()
    return p


# ---------------------------------------------------------------- the command line


def test_granjam_scene_prints_the_polygons_that_config_and_reproduce_read(tmp_path, capsys):
    argv = ["scene", "--width", "12", "--polygon", "4.5", "3", "7.5", "3", "7.5", "3.4", "4.5", "3.4"]
    assert main([*argv, "--obstacle", "9", "3", "1", "--polygon", "1", "5", "2", "5", "1.5", "6"]) == 0
    text = capsys.readouterr().out
    assert tomllib.loads(text)["polygons"][1] == {"vertices": [[1.0, 5.0], [2.0, 5.0], [1.5, 6.0]]}
    scene = Scene.from_toml(text)
    assert scene == Scene(12.0, obstacles=[(9.0, 3.0, 1.0)], polygons=[PLATE, Polygon([(1, 5), (2, 5), (1.5, 6)])])
    assert "# Fixed polygonal obstacles and inserts" in text
    path = tmp_path / "scene.toml"
    path.write_text(text)
    assert main(["config", "--scene", str(path), "--n", "60"]) == 0
    assert StudySpec.from_toml(capsys.readouterr().out).scene == scene
    assert main(["reproduce", "--scene", str(path), "--n", "60", "--dry-run", "--out", str(tmp_path / "s")]) == 0
    assert "in a box 12 wide with 1 obstacle and 2 polygons" in capsys.readouterr().out
    # In a hopper too.
    assert (
        main(["scene", "--hopper", "60", "--width", "12", "--opening", "3", "--polygon", *"5 5 7 5 6 6.5".split()]) == 0
    )
    hopper = Scene.from_toml(capsys.readouterr().out)
    assert len(hopper.walls) == 2 and hopper.polygons == (Polygon([(5, 5), (7, 5), (6, 6.5)]),)


@pytest.mark.parametrize(
    ("numbers", "message"),
    [
        ("1 2 3 4 5", "--polygon 1 2 3 4 5: 5 numbers, an odd count"),
        ("1 2 x 3 4 5", "--polygon 1 2 x 3 4 5: 'x' is not a number (the x of vertex 1)"),
        ("1 2 3 4", "--polygon 1 2 3 4: 2 vertices, and a polygon has at least 3"),
        ("1 1 3 3 3 1 1 3", "a polygon must be simple"),
        ("1 1 2 1 2 nan", "finite"),
    ],
)
def test_granjam_scene_refuses_a_bad_polygon_in_one_line(numbers, message, capsys):
    assert main(["scene", "--width", "12", "--polygon", *numbers.split()]) == 2
    err = capsys.readouterr().err
    assert err.startswith("granjam scene: error: ") and message in err and err.count("\n") == 1, err


# ------------------------------------------------------------ the study's file and key


def test_a_study_with_a_polygon_writes_it_reads_it_back_and_has_a_key_of_its_own():
    scene = Scene(12.0, obstacles=[TRIANGLE, (9.0, 3.0, 1.0)])
    spec = StudySpec(scene=scene, gammas=[1.0], openings=[2.5], n=60)
    text = spec.to_toml()
    assert tomllib.loads(text)["scene"]["polygons"] == [{"vertices": [[5.0, 3.0], [7.0, 3.0], [6.0, 4.5]]}]
    back = StudySpec.from_toml(text)
    assert back == spec and back.scene.polygons == (TRIANGLE,) and back.key == spec.key
    assert StudySpec.from_dict(spec.to_dict()) == spec
    # The polygon is part of what the study is: without it, another study (another key).
    assert spec.key != spec.replace(scene=scene.replace(polygons=())).key
    alone = StudySpec(scene=Scene(12.0, obstacles=[TRIANGLE]), gammas=[1.0], openings=[2.5], n=60)
    assert alone.key != StudySpec(scene=Scene(12.0), gammas=[1.0], openings=[2.5], n=60).key
    assert "polygons" in alone.to_dict()["scene"]


# ------------------------------------------------------------------- the discharges


def test_discharges_refuse_packings_of_scenes_that_differ_in_a_polygon():
    one = Packing(np.array([[1.0, 0.5]]), [[BASE, NONE]], Scene(12.0, obstacles=[PLATE]))
    other = Packing(np.array([[1.0, 0.5]]), [[BASE, NONE]], Scene(12.0, obstacles=[TRIANGLE]))
    with pytest.raises(ValueError, match="same width, obstacles, walls, polygons and number of disks"):
        granjam.discharges([one, other], [2.5], model=PLAIN)
    # Their openings are the discharge's own: the same scene with an opening is the same.
    opened = Packing(one.positions, one.supports, Scene(12.0, openings=[2.5], obstacles=[PLATE]))
    assert len(granjam.discharges([one, opened], [2.5], model=PLAIN)) == 2


# --------------------------------------------------------------------- the drawings


def _polygon_patches(ax) -> list:
    """The vertices of each polygon drawn on ``ax``, filled in the obstacles' colour."""
    from matplotlib.collections import PatchCollection
    from matplotlib.colors import to_rgba

    from granjam.plots import OBSTACLE_COLOR

    dark = np.array(to_rgba(OBSTACLE_COLOR))
    out = []
    for c in ax.collections:
        if isinstance(c, PatchCollection) and len(c.get_facecolor()) and np.allclose(c.get_facecolor()[0], dark):
            out += [path.vertices for path in c.get_paths() if len(path.vertices) != 1 and not _is_circle(path)]
    return out


def _is_circle(path) -> bool:
    return path.codes is not None and 4 in set(path.codes.tolist())  # a circle's Bézier curves


def test_plot_packing_fills_each_polygon_and_reaches_its_top():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from granjam.plots import plot_packing

    high = Polygon([(8.0, 8.0), (10.0, 8.0), (9.0, 11.0)])  # above every disk of the packing
    p = _deposit(Scene(12.0, obstacles=[TRIANGLE, high, (2.0, 3.0, 0.8)]), 30, 1)
    assert float(p.positions[:, 1].max()) < 8.0
    ax = plot_packing(p, legend=True)
    drawn = _polygon_patches(ax)
    assert len(drawn) == 2
    assert np.allclose(drawn[0][:3], TRIANGLE.vertices) and np.allclose(drawn[1][:3], high.vertices)
    assert "fixed polygons" in [t.get_text() for t in ax.get_legend().get_texts()]
    assert ax.get_ylim()[1] >= 11.0
    plt.close(ax.figure)


def test_the_report_draws_and_describes_the_polygons(tmp_path, monkeypatch):
    from granjam import plots
    from granjam.report.scene_figures import draw_scene_figure

    drawn = []
    real = plots.draw_polygons

    def spy(ax, scene):
        mark = real(ax, scene)
        drawn.append((ax, mark))
        return mark

    monkeypatch.setattr(plots, "draw_polygons", spy)
    tall = Polygon([(5.0, 10.0), (7.0, 10.0), (6.0, 14.0)])
    spec = StudySpec(scene=Scene(12.0, obstacles=[tall]), gammas=[1.0], openings=[2.5], n=60)
    figure = draw_scene_figure(spec, tmp_path, stamp=["test"])
    ((ax, mark),) = drawn
    assert mark is not None and len(_polygon_patches(ax)) == 1
    assert ax.get_ylim()[1] >= 14.0  # the drawing reaches the polygon's apex
    assert "polygon 0: a fixed polygonal obstacle of 3 vertices" in figure.caption
    assert "1 polygonal obstacle (the paper: none)" in figure.caption


def test_the_animation_draws_the_polygons_on_every_frame(tmp_path, monkeypatch):
    from PIL import Image

    from granjam import plots
    from granjam.animation import animate_discharge, discharge_frames

    drawn = []
    real = plots.draw_polygons

    def spy(ax, scene):
        mark = real(ax, scene)
        drawn.append(ax)
        return mark

    monkeypatch.setattr(plots, "draw_polygons", spy)
    p = _deposit(Scene(12.0, openings=[2.5], obstacles=[PLATE]), 60, 2)
    frames = discharge_frames(p, 2.5, model=PLAIN, seed=1, every=100)
    assert len(frames) >= 2
    out = animate_discharge(frames, tmp_path / "d.gif", fps=5, dpi=30, window=None)
    (ax,) = drawn
    assert len(_polygon_patches(ax)) == 1
    with Image.open(out) as gif:
        assert gif.n_frames == len(frames)


# ------------------------------------------------------------------ the report's words


def test_the_report_says_the_polygons_and_a_study_with_one_leaves_the_papers_setting():
    from granjam.report.setting import describe_scene, not_paper_setting, study_lines

    # The paper's box and disks, with a plate above the opening: not the paper's setting.
    spec = StudySpec(scene=Scene(24.78, obstacles=[Polygon([(10.0, 3.0), (14.78, 3.0), (14.78, 3.5), (10.0, 3.5)])]))
    assert not_paper_setting(spec) == ["1 polygonal obstacle (the paper: none)"]
    two = spec.replace(scene=spec.scene.replace(polygons=(*spec.scene.polygons, TRIANGLE)))
    assert "2 polygonal obstacles (the paper: none)" in not_paper_setting(two)
    said = describe_scene(spec.scene)
    assert "no obstacles" not in said[0]
    assert said[1] == (
        "polygon 0: a fixed polygonal obstacle of 4 vertices (vertices (10, 3), (14.78, 3), (14.78, 3.5), (10, 3.5)), "
        "area 2.39 d² (its lowest point 3 d above the base)"
    )
    assert "polygon 0: a fixed polygonal obstacle" in dict(study_lines(spec))["scene"]
    # Many vertices: their span, not each one.
    many = Polygon([(6 + 2 * np.cos(t), 6 + 2 * np.sin(t)) for t in np.linspace(0, 2 * np.pi, 12, endpoint=False)])
    (line,) = describe_scene(Scene(12.0, obstacles=[many]))[1:]
    assert "of 12 vertices (x from 4 to 8, y from 4 to 8), area 12 d²" in line
