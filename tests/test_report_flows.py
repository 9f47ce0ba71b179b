"""The report of a flow study (issue 32, item 5): per Γ and opening, the hazard in bins of
the disks out since the restart, the Kaplan–Meier survival, p(s) in logarithmic bins and
the tail test of the steady avalanches, as CSV, in the report's text and in one figure."""

from __future__ import annotations

import builtins

import numpy as np
import pandas as pd
import pytest
from PIL import Image

import granjam
from granjam import FlowSpec, Model, StudySpec
from granjam.report import figures
from granjam.report.flows import (
    FLOW_TABLES,
    NO_POWERLAW,
    flow_displays,
    flow_hazard,
    flow_hazard_edges,
    flow_table,
    flow_tables,
)
from granjam.study.spec import item_label

SPEC = StudySpec(
    model=Model(delta=0.05), gammas=(1.0,), apertures=(2.5, 3.0), n=100, width=8.0, equilibration_taps=2,
    production_taps=4, save_every=2, replicas=1, seed=3, segment_taps=4, flows=FlowSpec(avalanches=40, segment=20),
)  # fmt: skip
"""Two sequences of 40 avalanches per opening (two saved packings), recirculated: at
D = 3 the first sequence has a transient of 15 avalanches (MSER-5), and some avalanches
run out."""

STAMP = ["granjam FLOW-STAMP provenance line", "quick scale: N = 100"]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    return granjam.run_study(tmp_path_factory.mktemp("flow_report") / "study", SPEC, progress=False, threads=1)


@pytest.fixture(scope="module")
def reported(study):
    from granjam.reproduce import report

    return report(study.folder, figures=False)


def _steady(flow: granjam.Flow) -> tuple[np.ndarray, np.ndarray]:
    t = flow.steady
    return t["s"].to_numpy(), (t["ended"] == "jammed").to_numpy()


def test_the_flow_tables_are_written_with_a_row_per_bin_and_cell(study, reported):
    cells = study.avalanches[["gamma", "item"]].drop_duplicates()
    assert len(cells) == 2
    for name in FLOW_TABLES:
        table = reported[name]
        path = study.folder / f"{name}.csv"
        assert path.is_file() and path in reported.files
        # (An empty string, the notes of a fit the package said nothing of, reads back as NaN.)
        expected = table.reset_index(drop=True).replace("", np.nan)
        pd.testing.assert_frame_equal(pd.read_csv(path), expected, check_dtype=False)
    flows, hazard, survival, pdf, tails = (reported[name] for name in FLOW_TABLES)
    for row in flows.itertuples():

        def cell(t, row=row):
            return t[(t["gamma"] == row.gamma) & (t["item"] == row.item)]

        # Every bin of 1, 2, 5 a decade up to the cell's largest avalanche that an avalanche reached.
        edges = flow_hazard_edges(row.s_max)
        h = cell(hazard)
        assert h["k_from"].tolist() == edges[: len(h)] and h["k_to"].tolist() == edges[1 : len(h) + 1]
        assert h["k_to"].iloc[-1] > row.s_max and (h["trials"] > 0).all()
        # Summed over the bins, the hazard's jams and trials are the flow table's whole-avalanche ones.
        assert (h["jams"].sum(), h["trials"].sum()) == (row.jams, row.trials)
        assert cell(pdf)["count"].sum() == row.jams and cell(pdf)["ran_out"].sum() == row.ran_out
        assert cell(survival)["jams"].sum() == row.jams
        t = cell(tails).iloc[0]
        assert t["n"] + t["censored"] <= row.steady and t["censored"] == row.ran_out
        assert (t["R"] == row.tail_R or np.isnan(t["R"]) and np.isnan(row.tail_R)) and t["tail"] in row.tail
    for title in ("Flow hazard against the disks out since the restart", "Flow survival (Kaplan–Meier)",
                  "Flow tails: exponential or power law"):  # fmt: skip
        assert f"## {title}" in reported.text
    # After the flow table, in the report's order.
    assert (
        reported.text.index("## Flow sequences")
        < reported.text.index("## Flow hazard")
        < reported.text.index("## Flow tails")
    )


def test_the_hazard_and_survival_are_those_of_flow_hazard_of_the_same_avalanches(study, reported):
    """The study's sequences run again (Study.sequence: bit for bit its rows): each
    sequence's Flow.hazard, its transient dropped, summed over the two sequences of a
    cell, is the report's hazard; a table of one sequence gives Flow.hazard exactly,
    errors and all. A report that kept the transient, counted a run-out as a jam or cut
    its blocks across the sequences would differ."""
    hazard = reported["flow_hazard"]
    transients, run_outs = [], 0
    for j, opening in enumerate(SPEC.openings):
        item = item_label(opening)
        mine = hazard[hazard["item"] == item]
        edges = [*mine["k_from"], int(mine["k_to"].iloc[-1])]
        pooled, flows = 0, []
        for packing in SPEC.flows.starts(SPEC.packings_per_gamma):
            flow = study.sequence(1.0, packing, j)
            flows.append(flow)
            transients.append(flow.transient)
            run_outs += int((flow.steady["ended"] != "jammed").sum())
            mine_flow = flow.hazard(edges)
            pooled = pooled + mine_flow[["jams", "trials", "entering"]].to_numpy()
            rows = study.avalanches[(study.avalanches["item"] == item) & (study.avalanches["packing"] == packing)]
            alone = flow_hazard(rows, "recirculate")
            # Its own bins end at its own largest avalanche: those beyond have no trial.
            expected = mine_flow[mine_flow["trials"] > 0].reset_index(drop=True)
            pd.testing.assert_frame_equal(alone.drop(columns=["gamma", "D", "item"]), expected, check_dtype=False)
        np.testing.assert_array_equal(mine[["jams", "trials", "entering"]].to_numpy(), pooled)
        # The survival is Kaplan–Meier of the pooled steady avalanches of the Flows.
        s, jammed = map(np.concatenate, zip(*map(_steady, flows)))
        # The pooled errors: blocks of 10 successive avalanches, none across two sequences.
        blocks = np.concatenate([1000 * i + np.arange(len(f.steady)) // 10 for i, f in enumerate(flows)])
        both = granjam.stats.hazard(s, jammed, edges, groups=blocks)
        np.testing.assert_allclose(mine["hazard_err"], both["hazard_err"][both["trials"] > 0], rtol=1e-12)
        km = reported["flow_survival"][reported["flow_survival"]["item"] == item].drop(columns=["gamma", "D", "item"])
        pd.testing.assert_frame_equal(km.reset_index(drop=True), granjam.stats.kaplan_meier(s, jammed))
    # The check has teeth: some transient dropped, some avalanche censored.
    assert max(transients) > 0 and run_outs > 0


def test_run_outs_and_stopped_avalanches_are_censored_not_jams():
    # s = 3, 1, 4 jammed; 2 ran out; 5 stopped (refill="continuous"): at risk up to s - 1.
    t = pd.DataFrame({
        "gamma": 1.0, "D": 2.5, "item": "2.5@4.0", "packing": 0, "avalanche": range(5), "s": [3, 1, 4, 2, 5],
        "ended": ["jammed", "jammed", "jammed", "ran_out", "stopped"],
    })  # fmt: skip
    out = flow_tables(t, "none")
    h = out["flow_hazard"]
    # last k at risk: 3, 1, 4, 1, 4. [0, 1): 5 trials, no jam; [1, 2): 5 trials, the jam
    # at 1; [2, 5): 2 + 0 + 3 + 0 + 3 trials, the jams at 3 and 4; [5, 10): no trial, no row.
    assert h[["k_from", "k_to", "entering", "trials", "jams"]].values.tolist() == [
        [0, 1, 5, 5, 0], [1, 2, 5, 5, 1], [2, 5, 3, 8, 2]
    ]  # fmt: skip
    km = out["flow_survival"]
    assert km["k"].tolist() == [1, 3, 4] and km["at_risk"].tolist() == [5, 3, 2]
    assert np.allclose(km["survival"], [0.8, 0.8 * 2 / 3, 0.8 * 2 / 3 / 2])
    pdf = out["flow_pdf"]
    assert pdf["count"].sum() == 3 and pdf["ran_out"].sum() == 2
    assert pdf.loc[pdf["s_from"] == 2, "ran_out"].item() == 1 and pdf.loc[pdf["s_from"] == 3, "ran_out"].item() == 1
    row = out["flows"].iloc[0]
    assert (row["jams"], row["trials"], row["ran_out"], row["s_max"]) == (3, 18, 2, 5)
    assert out["flow_tails"]["censored"].item() == 2 and out["flow_tails"]["tail"].item().startswith("too few")
    # "stopped" is censored exactly as "ran_out" is.
    as_run_out = flow_tables(t.assign(ended=t["ended"].replace("stopped", "ran_out")), "none")
    for name in FLOW_TABLES:
        pd.testing.assert_frame_equal(out[name], as_run_out[name])


def test_a_continuous_refill_drops_the_transient_as_recirculation_does():
    # 20 avalanches of 50, then 40 of 2: MSER-5 keeps the 40 under either recirculating refill.
    s = [50] * 20 + [2] * 40
    t = pd.DataFrame({"gamma": 1.0, "D": 2.5, "item": "2.5@4.0", "packing": 0, "avalanche": range(60), "s": s,
                      "ended": "jammed"})  # fmt: skip
    for refill in ("recirculate", "continuous"):
        row = flow_table(t, refill).iloc[0]
        assert row["steady"] == 40 and row["s_mean"] == 2.0
    none = flow_table(t, "none").iloc[0]
    assert none["steady"] == 60
    # Two sizes far apart: the powerlaw package's fit fails; the cell says why, the table is made.
    if none["tail"] != NO_POWERLAW:
        assert none["tail"].startswith("no test (") and np.isnan(none["tail_R"])


def test_without_powerlaw_the_tail_table_says_so_by_name(study, monkeypatch):
    real = builtins.__import__

    def no_powerlaw(name, *args, **kwargs):
        if name == "powerlaw":
            raise ImportError("No module named 'powerlaw'")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_powerlaw)
    from granjam.reproduce import report

    r = report(study.folder, figures=False)
    tails = r["flow_tails"]
    assert len(tails) == 2 and (tails["tail"] == NO_POWERLAW).all() and tails["R"].isna().all()
    assert "powerlaw" in NO_POWERLAW and "granjam[flows]" in NO_POWERLAW
    assert (r["flows"]["tail"] == NO_POWERLAW).all()
    (_, text, _) = next(d for d in flow_displays(r) if d[0].startswith("Flow tails"))
    assert (text["tail"] == NO_POWERLAW).all() and NO_POWERLAW in r.text
    # The rest of the report is there: the hazard and survival need no powerlaw.
    assert len(r["flow_hazard"]) and len(r["flow_survival"])


def test_one_figure_of_hazard_and_survival_with_the_reports_provenance(study, reported, tmp_path):
    fig, record = figures._flow_figure(study, reported)
    a, b, c = fig.axes[:3]
    assert [ax.get_xscale() for ax in (a, b, c)] == ["symlog"] * 3 and [ax.get_yscale() for ax in (a, b, c)] == [
        "log"
    ] * 3
    assert len(b.lines) == 2  # one survival curve per Γ and opening
    assert [t.get_text() for t in a.get_legend().get_texts()] == ["Γ = 1, 2.5@4.0", "Γ = 1, 3.0@4.0"]
    figures.write_figure(fig, record, tmp_path, STAMP, ("png", "svg"))
    assert [p.name for p in record.files] == ["flow_hazard_survival.png", "flow_hazard_survival.svg"]
    png = Image.open(tmp_path / "flow_hazard_survival.png")
    assert all(line in png.text["Description"] for line in STAMP) and record.caption in png.text["Description"]
    assert STAMP[0] in (tmp_path / "flow_hazard_survival.svg").read_text(encoding="utf-8")
    # A study without flows has no such figure.
    assert figures._flow_figure(study, {k: v for k, v in reported.items() if not k.startswith("flow")}) is None


def test_the_figure_of_many_cells_has_a_colour_each_and_its_legend_below(study, tmp_path):
    # Twelve cells (more than the ten qualitative colours): one table of many openings.
    parts = [
        study.avalanches.assign(item=f"{2 + i / 4:g}@4", D=2 + i / 4) for i in range(12)
    ]  # the same avalanches under twelve names: the drawing, not the data, is under test
    t = flow_tables(pd.concat(parts, ignore_index=True), "recirculate", tails=False)
    fig, record = figures._flow_figure(study, t)
    survival = fig.axes[1].lines
    assert len(survival) == 12 and len({line.get_color() for line in survival}) == 12
    assert fig.axes[0].get_legend() is None and len(fig.legends) == 1
    figures.write_figure(fig, record, tmp_path, STAMP, ("png",))
