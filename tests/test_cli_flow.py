"""``granjam flow``: one sequence of avalanches from the command line, its table as CSV or
Parquet, the progress bar, and its mistakes refused by option before any work."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import granjam
from granjam import cli

SMALL = ["flow", "--n", "150", "--width", "8", "--delta", "0.02", "--seed", "3"]


def test_a_flow_from_the_command_line_is_the_library_s(tmp_path, capsys):
    out = tmp_path / "avalanches.csv"
    assert cli.main([*SMALL, "--avalanches", "6", "--unjam", "tap", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "Flow(6 avalanches" in printed and f"written to {out}" in printed
    table = pd.read_csv(out)
    # The same silo and flow through the library.
    model = granjam.Model(delta=0.02)
    p = granjam.deposit(granjam.random_initial(150, 8.0, seed=3), 8.0, model, seed=3)
    f = granjam.flow(p, 3.0, unjam="tap", avalanches=6, model=model, seed=3)
    assert table["s"].tolist() == f.avalanches["s"].tolist()
    assert table["members"].iloc[0] == " ".join(map(str, f.avalanches["members"].iloc[0]))
    parquet = tmp_path / "avalanches.parquet"
    assert cli.main([*SMALL, "--avalanches", "6", "--unjam", "tap", "--out", str(parquet), "--quiet"]) == 0
    assert capsys.readouterr().out == ""
    back = pd.read_parquet(parquet)
    assert back["s"].tolist() == f.avalanches["s"].tolist()
    assert np.array_equal(back["members"].iloc[-1], f.avalanches["members"].iloc[-1])


def test_the_progress_bar_counts_avalanches_or_disks(capsys):
    assert cli.main([*SMALL, "--avalanches", "5", "--progress"]) == 0
    assert "5/5" in capsys.readouterr().err
    assert cli.main([*SMALL, "--disks", "30", "--progress"]) == 0
    assert "30/30" in capsys.readouterr().err


@pytest.mark.parametrize(
    "options, words",
    [
        (["--gamma", "-1"], "--gamma must be > 0"),
        (["--blast-strength", "2"], "--blast-strength must be in (0, 1]"),
        (["--blast-radius", "0"], "--blast-radius must be > 0"),
        (["--avalanches", "0"], "--avalanches must be >= 1"),
        (["--disks", "-3"], "--disks must be >= 1"),
        (["--n", "0"], "--n must be >= 1"),
        (["--taps", "-1"], "--taps must be >= 0"),
        (["--aperture", "0"], "aperture must be > 0"),
        (["--out", "a.txt"], "--out a.txt: the suffix names the format"),
        (["--unjam", "jet"], "--unjam"),
        (["--scene", "missing.toml"], "missing.toml"),
    ],
)
def test_mistakes_are_one_line_naming_the_option(options, words, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        status = cli.main(["flow", *options])
    except SystemExit as exc:  # argparse's own refusals (a choice) exit at once
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err
    assert err.startswith("granjam flow: error:") and words in err and len(err.strip().split("\n")) == 1


def test_a_continuous_flow_from_the_command_line_is_the_library_s(tmp_path, capsys):
    out = tmp_path / "avalanches.csv"
    options = ["--refill", "continuous", "--disks", "120", "--aperture", "3", "--progress", "--out", str(out)]
    assert cli.main([*SMALL, *options]) == 0
    captured = capsys.readouterr()
    assert "refill='continuous'" in captured.out and "1 stopped" in captured.out and "120/120" in captured.err
    model = granjam.Model(delta=0.02)
    p = granjam.deposit(granjam.random_initial(150, 8.0, seed=3), 8.0, model, seed=3)
    f = granjam.flow(p, 3.0, refill="continuous", disks=120, model=model, seed=3)
    table = pd.read_csv(out)
    assert table["s"].tolist() == f.avalanches["s"].tolist() and table["ended"].iloc[-1] == "stopped"


def test_a_continuous_flow_without_disks_is_refused_naming_disks(capsys):
    assert cli.main([*SMALL, "--refill", "continuous", "--avalanches", "5"]) == 2
    err = capsys.readouterr().err
    assert (
        err.startswith("granjam flow: error: --refill continuous needs --disks N") and len(err.strip().split("\n")) == 1
    )
