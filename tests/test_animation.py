"""Seeing a discharge: snapshots equal the discharge they record, whatever the kernel; the
animation is written; ``granjam animate --study`` replays exactly the discharge of a row
of a study's table, with the study's stream, and says so."""

from __future__ import annotations

import numpy as np
import pytest

import granjam
from granjam import Model, Opening, StudySpec
from granjam.animation import animate_discharge, discharge_frames, replay
from granjam.cli import main


@pytest.fixture(scope="module")
def packing():
    m = Model(delta=0.02)
    p = granjam.deposit(granjam.random_initial(200, 10.0, seed=1), 10.0, m, seed=1)
    return granjam.tap(p, 1.0, model=m, seed=2)


@pytest.mark.parametrize("kernel", ["plain", "fast"])
def test_snapshots_record_the_discharge_of_the_model_s_own_kernel(packing, kernel):
    model = Model(delta=0.02, kernel=kernel)
    frames = discharge_frames(packing, 2.5, model=model, seed=3, every=5)
    d = granjam.discharge(packing, 2.5, model=model, seed=3)
    assert frames.exited.tolist() == d.exited.tolist() and frames.kept.tolist() == d.kept.tolist()
    assert frames.blocking_arch.tolist() == d.blocking_arch.tolist()
    assert frames.discharge.moves == d.moves and frames.discharge.packing == d.packing
    np.testing.assert_array_equal(frames.positions[0], packing.positions)
    np.testing.assert_array_equal(frames.positions[-1][d.kept], d.packing.positions)
    assert frames.exited_count[0] == 0 and frames.exited_count[-1] == d.avalanche_size
    assert np.all(np.diff(frames.exited_count) >= 0) and len(frames) > 2
    assert frames.present(len(frames) - 1).sum() == len(d.packing)
    # No disk jumps between snapshots (the fast kernel's lazy disks are drawn where
    # their falls are): at most one step of δ a sweep.
    steps = np.linalg.norm(np.diff(frames.positions[:-1], axis=0), axis=2)
    assert steps.max() <= 5 * 0.02 * (1 + 1e-9)


def test_snapshots_draw_the_stream_of_the_batch(packing):
    other = granjam.tap(packing, 0.5, model=Model(delta=0.02), seed=9)
    table = granjam.discharges([packing, other], [2.0, 2.5], model=Model(delta=0.02), seed=6, first_packing=3)
    row = table[(table["packing"] == 1) & (table["D"] == 2.5)].iloc[0]
    frames = discharge_frames(other, 2.5, model=Model(delta=0.02), seed=6, packing_index=4, every=50)
    assert frames.discharge.avalanche_size == row["s"] and frames.discharge.moves == row["moves"]


def test_animation_is_written_and_bad_names_refused(packing, tmp_path):
    frames = discharge_frames(packing, 2.0, model=Model(delta=0.05), seed=1, every=10)
    path = animate_discharge(frames, tmp_path / "d.gif", fps=5)
    assert path.stat().st_size > 1000 and path.read_bytes()[:3] == b"GIF"
    with pytest.raises(ValueError, match=r"\.gif or \.mp4"):
        animate_discharge(frames, tmp_path / "d.png")
    with pytest.raises(ValueError, match="every"):
        discharge_frames(packing, 2.0, every=0)
    with pytest.raises(ValueError, match="move_order='sweeps'"):
        discharge_frames(packing, 2.0, model=Model(delta=0.05, kernel="plain", move_order="random"))
    with pytest.raises(ValueError, match="not both"):
        discharge_frames(packing, 2.0, seed=1, stream=5)


def tiny(**changes) -> StudySpec:
    # Two Γ, two openings, batches of one packing: every discharge but the first of a Γ
    # is run with first_packing > 0.
    fields = dict(
        model=Model(delta=0.05, discharge_delta=0.03), gammas=(0.5, 1.0), apertures=(2.0, 2.5), n=80, width=8.0,
        equilibration_taps=2, production_taps=4, save_every=2, replicas=1, seed=7, segment_taps=6, discharge_batch=1,
    )  # fmt: skip
    return StudySpec(**{**fields, **changes})


@pytest.fixture(scope="module", params=["by_identity", "by_index"])
def study(request, tmp_path_factory):
    folder = tmp_path_factory.mktemp(f"study_{request.param}")
    return granjam.run_study(folder, tiny(discharge_streams=request.param), progress=False)


def test_a_replay_is_the_row_s_discharge(study):
    table = study.discharges
    assert len(table) == 2 * 2 * 2
    for row in range(len(table)):
        r = replay(study, row, every=50)
        recorded = table.iloc[row]
        d = r.frames.discharge
        assert r.differences == [] and r.streams == study.spec.discharge_streams
        assert (d.avalanche_size, d.jammed, d.blocking_k, d.moves) == (
            recorded["s"],
            recorded["jammed"],
            recorded["k"],
            recorded["moves"],
        )
        # The disks that left, against an independent run of the row's discharge: the
        # same packing, the study's model and the stream of the study's scheme.
        at = np.flatnonzero(
            (study.packings["gamma"] == recorded["gamma"]) & (study.packings["index"] == recorded["packing"])
        )
        p = study.packing(int(at[0]))
        opening = Opening(recorded["D"], 4.0)
        if study.spec.discharge_streams == "by_identity":
            again = granjam.discharge(
                p, opening=opening, model=study.model, seed=7, packing_index=int(recorded["packing"])
            )
        else:
            k = int(recorded["packing"]) * 2 + study.spec.apertures.index(recorded["D"])
            again = granjam.discharge(p, opening=opening, model=study.model, stream=_numbered(7, k))
        assert again.exited.tolist() == d.exited.tolist() and again.avalanche_size == recorded["s"]
        assert len(d.exited) + len(d.packing) == len(p)
    # The same discharge named by Γ, packing index and D.
    last = table.iloc[-1]
    named = replay(study, gamma=last["gamma"], index=int(last["packing"]), aperture=last["D"], every=50)
    assert named.row == len(table) - 1


def _numbered(seed: int, k: int) -> int:
    """The state of stream ``k`` of ``seed`` (the by-index scheme), from the reference."""
    return granjam.reference.rng.Rng.stream(seed, k).state


def test_granjam_animate_replays_a_row_and_says_so(study, tmp_path, capsys):
    row = 5
    recorded = study.discharges.iloc[row]
    out = tmp_path / "row.gif"
    assert main(["animate", "--study", str(study.folder), "--row", str(row), "--out", str(out), "--every", "40"]) == 0
    lines = capsys.readouterr().out.splitlines()
    g, p, d, s = recorded["gamma"], int(recorded["packing"]), recorded["D"], int(recorded["s"])
    assert lines[0].startswith(f"row {row}: Γ = {g:g}, packing {p}, D = {d:g}, s = {s} as recorded")
    assert study.spec.discharge_streams in lines[0] and out.read_bytes()[:3] == b"GIF"


def test_granjam_animate_refuses_a_replay_that_differs(study, tmp_path, capsys, monkeypatch):
    # A wrong stream (as the command used before: seed 0, not the study's stream).
    monkeypatch.setattr(granjam.animation, "discharge_stream", lambda *a, **k: 0)
    out = tmp_path / "wrong.gif"
    assert main(["animate", "--study", str(study.folder), "--row", "3", "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("granjam animate: error: the replay is not the recorded discharge")
    assert not out.exists()


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--row", "99"], "row 99: the study's discharges table has 8 rows"),
        (["--aperture", "2.5"], "several gamma values (0.5, 1): give one"),
        (["--gamma", "0.7"], "gamma 0.7 is not in the study (it has 0.5, 1)"),
        (["--gamma", "1", "--aperture", "2.5", "--index", "9"], "0 discharges of packing 9 at gamma 1"),
        (["--row", "1", "--gamma", "1"], "not both"),
        (["--seed", "3"], "--seed make a fresh packing, without --study"),
        (["--set", "kernel=plain"], "--set make a fresh packing"),
        (["--out", "a.avi"], "--out a.avi: the suffix names the format, one of .gif, .mp4; got .avi"),
    ],
)
def test_granjam_animate_study_mistakes_are_one_line(study, tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    assert main(["animate", "--study", str(study.folder), "--out", "x.gif", *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("granjam animate: error: ") and message in err[0], err
    assert not (tmp_path / "x.gif").exists()


def test_granjam_animate_without_a_study(tmp_path, capsys):
    assert main(["animate", "--study", str(tmp_path / "none"), "--out", str(tmp_path / "a.gif")]) == 2
    assert "no study here" in capsys.readouterr().err
    assert main(["animate", "--row", "1", "--out", str(tmp_path / "a.gif")]) == 2
    assert "give --study" in capsys.readouterr().err
    out = tmp_path / "fresh.gif"
    argv = ["animate", "--n", "60", "--width", "6", "--taps", "1", "--every", "50", "--out", str(out)]
    assert main([*argv, "--set", "delta=0.05"]) == 0
    assert "frames, s = " in capsys.readouterr().out and out.read_bytes()[:3] == b"GIF"
