"""The command line (`granjam demo`, `granjam model`, `--version`) and the paper's Table 1 as shipped."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")


import pandas as pd

from granjam import Model, cli, reproduce


def test_paper_table1_ships_with_the_package():
    t = reproduce.paper_table1()
    assert isinstance(t, pd.DataFrame)
    assert len(t) == 32 and set(t["D"]) == {2.0, 2.25, 2.5, 2.75}
    assert t.loc[(t["gamma"] == 1.0) & (t["D"] == 2.0), "s"].iloc[0] == 47
    assert t.loc[t["gamma"] == 0.447, "phi"].iloc[0] == 0.754


def test_version(capsys):
    import pytest

    import granjam

    assert granjam.__version__ and granjam.__version__ != "0+unknown"
    with pytest.raises(SystemExit):
        cli.main(["--version"])
    assert capsys.readouterr().out.strip() == f"granjam {granjam.__version__}"


def test_cli_demo(tmp_path, capsys):
    out = tmp_path / "p.png"
    assert cli.main(["demo", "--n", "120", "--width", "8", "--delta", "0.02", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "deposited 120 disks" in printed and "packing fraction" in printed
    assert out.stat().st_size > 1000


def test_cli_model_options(tmp_path, capsys):
    # `granjam model` prints the defaults as TOML; --model and --set build the same Model.
    assert cli.main(["model"]) == 0
    assert Model.from_toml(capsys.readouterr().out) == Model()
    path = tmp_path / "m.toml"
    path.write_text(Model(kernel="plain", mc_loops=30).to_toml())
    assert cli.main(["model", "--model", str(path), "--set", "mc_step=axes", "--set", "discharge_delta=draft"]) == 0
    assert Model.from_toml(capsys.readouterr().out) == Model(
        kernel="plain", mc_loops=30, mc_step="axes", discharge_delta=0.05
    )
    out = tmp_path / "p.png"
    assert (
        cli.main(["demo", "--n", "60", "--width", "6", "--delta", "draft", "--set", "kernel=plain", "--out", str(out)])
        == 0
    )
    assert "delta=0.05" in capsys.readouterr().out
