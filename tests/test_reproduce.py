"""The study runner and the command line, on tiny systems."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import json

import pandas as pd

from granjam import Model, cli, reproduce

TINY = dict(n=150, width=8.0, model=Model(delta=0.03), equilibration_taps=2, production_taps=4, save_every=2, seed=1)


def test_run_gamma_and_report(tmp_path):
    for g in (0.447, 1.0):
        folder = reproduce.run_gamma(g, tmp_path, apertures=(2.0, 2.5), **TINY)
        assert (folder / "meta.json").exists()
    (tmp_path / "gamma_9").mkdir()  # an unfinished run is skipped
    tables = reproduce.report(tmp_path)
    assert tables["phi"]["gamma"].tolist() == [0.447, 1.0]
    assert tables["phi"]["packings"].tolist() == [2, 2]
    av = tables["avalanches"]
    assert len(av) == 4 and set(av["D"]) == {2.0, 2.5}
    assert (av["discharges"] == 2).all()
    # Paper values are merged in where the paper has that Γ and D.
    if reproduce.paper_table1() is not None:
        assert av.loc[(av["gamma"] == 0.447) & (av["D"] == 2.0), "s_paper"].iloc[0] == 10
    for name in ["fig1_packing_before_after", "fig2_phi_vs_gamma", "fig5_mean_s_vs_gamma", "fig8_span_distributions"]:
        assert (tmp_path / f"{name}.png").stat().st_size > 1000
    assert len(reproduce.load_packings(tmp_path / "gamma_0.447")) == 2
    meta = json.loads((tmp_path / "gamma_1" / "meta.json").read_text())
    assert Model.from_dict(meta["model"]) == Model(delta=0.03) and meta["model_key"] == Model(delta=0.03).key


def test_paper_table1_long_form():
    t = reproduce.paper_table1()
    if t is None:
        return
    assert len(t) == 32 and set(t["D"]) == {2.0, 2.25, 2.5, 2.75}
    assert isinstance(t, pd.DataFrame)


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
