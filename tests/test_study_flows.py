"""Flow sequences as an item of a study (issue 32, item 4): FlowSpec, the avalanches table
with the study's manifest, resumable mid-sequence after SIGKILL, the [flows] TOML table."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pandas as pd
import pytest

import granjam
from granjam import FlowSpec, Model, Opening, StudySpec
from granjam.study import sequence_seed, verify

BASE = dict(
    model=Model(delta=0.05),
    gammas=(1.0,),
    apertures=(2.5,),
    n=100,
    width=8.0,
    equilibration_taps=2,
    production_taps=4,
    save_every=2,
    replicas=1,
    seed=3,
    segment_taps=4,
)
FLOWS = FlowSpec(avalanches=6, segment=2)
SPEC = StudySpec(**BASE, flows=FLOWS)


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    return granjam.run_study(tmp_path_factory.mktemp("flows") / "whole", SPEC, progress=False, threads=1)


def test_a_spec_without_flows_keeps_its_dict_toml_and_key():
    # test_study.py's TINY: its key as every granjam before flows computed it.
    tiny = StudySpec(
        model=Model(delta=0.05), gammas=(0.5, 1.0), apertures=(2.0, 2.5), n=100, width=8.0, equilibration_taps=5,
        production_taps=10, save_every=2, replicas=2, seed=3, segment_taps=4, discharge_batch=3,
    )  # fmt: skip
    assert tiny.flows is None and "flows" not in tiny.to_dict() and "flows" not in tiny.to_toml()
    assert tiny.key == "f6ca6f090483ff1e"
    assert StudySpec(**BASE).key != SPEC.key


def test_flowspec_is_a_checked_value_with_its_own_dict_and_key():
    f = FlowSpec(avalanches=10, every=3, segment=4, unjam="blast", blast_radius=2.0)
    assert FlowSpec.from_dict(f.to_dict()) == f and f.key == FlowSpec.from_dict(f.to_dict()).key
    assert f.segments() == [(0, 4), (4, 8), (8, 10)] and f.starts(8) == [0, 3, 6]
    assert FlowSpec(avalanches=5).segment == 5 and FlowSpec(avalanches=5).blast_radius == granjam.flowing.BLAST_RADIUS
    assert f.key != f.replace(every=2).key
    with pytest.raises(ValueError, match="flows.unjam"):
        FlowSpec(avalanches=3, unjam="jet")
    with pytest.raises(ValueError, match="flows.avalanches"):
        FlowSpec(avalanches=0)
    with pytest.raises(TypeError, match="flows.every"):
        FlowSpec(avalanches=3, every=1.5)
    with pytest.raises(ValueError, match="flows.blast_strength"):
        FlowSpec(avalanches=3, blast_strength=0)
    with pytest.raises(ValueError, match=r"unknown flows field\(s\) \['avalanche'\]"):
        StudySpec(**BASE, flows={"avalanche": 3})
    with pytest.raises(TypeError, match="flows must be"):
        StudySpec(**BASE, flows=3)


def test_the_study_toml_has_a_flows_table_that_reads_back():
    spec = SPEC.replace(flows=FlowSpec(avalanches=7, every=2, unjam="tap", gamma=0.5, refill="none"))
    text = spec.to_toml()
    assert "\n[flows]\n" in text and 'unjam = "tap"' in text and '# choices: "remove", "blast", "tap"' in text
    back = StudySpec.from_toml(text)
    assert back == spec and back.key == spec.key and back.flows.gamma == 0.5
    with pytest.raises(ValueError, match=r"unknown flows field\(s\) \['avalanche'\]"):
        StudySpec.from_toml(text.replace("avalanches = 7", "avalanche = 7"))


def test_sequence_seeds_are_by_identity():
    a, b = Opening(2.5, 4.0), Opening(3.0, 4.0)
    seeds = {sequence_seed(3, g, i, o) for g in (0.5, 1.0) for i in (0, 1) for o in (a, b, (a,))}
    # A group of one opening is that opening; everything else differs.
    assert len(seeds) == 8
    assert sequence_seed(3, 1.0, 1, a) == sequence_seed(3, 1.0, 1, Opening(2.5, 4.0)) < 2**63
    assert sequence_seed(4, 1.0, 1, a) != sequence_seed(3, 1.0, 1, a)


def test_a_study_runs_the_flows_granjam_flow_gives(whole):
    t = whole.avalanches
    assert whole.flows == FLOWS and whole.complete and "avalanches=12," in repr(whole)
    # 6 taps in segments of 4: 2 chain segments; 1 discharge batch; 2 sequences of 3 segments.
    assert SPEC.units() == 2 + 1 + 2 * 3 and len(SPEC.sequences()) == 2
    assert len(t) == 2 * 6 and sorted(t["unit"].unique()) == sorted(
        f"g1_f0_p{i}_a{a}-{b}" for i in (0, 1) for a, b in FLOWS.segments()
    )
    for i, packing in enumerate(whole.packings_of(1.0)):
        opening = SPEC.openings[0]
        seed = sequence_seed(SPEC.protocol.seed, 1.0, i, opening)
        alone = granjam.flow(packing, opening, avalanches=6, model=SPEC.model, seed=seed).avalanches
        mine = t[t["packing"] == i].reset_index(drop=True)
        assert (mine["seed"] == seed).all() and (mine["item"] == "2.5@4.0").all()
        saved = whole.packings[whole.packings["index"] == i].iloc[0]
        assert (mine["replica"] == saved["replica"]).all() and (mine["tap"] == saved["tap"]).all()
        for column in alone.columns:
            if column == "members":
                assert all(np.array_equal(x, y) for x, y in zip(mine[column], alone[column]))
            else:
                np.testing.assert_array_equal(mine[column].to_numpy(), alone[column].to_numpy(), err_msg=column)


def test_the_cut_into_segments_changes_no_avalanche(tmp_path, whole):
    one = granjam.run_study(tmp_path / "one", SPEC.replace(flows=FLOWS.replace(segment=6)), progress=False, threads=1)
    a, b = one.avalanches.drop(columns="unit"), whole.avalanches.drop(columns="unit")
    pd.testing.assert_frame_equal(a, b)


def test_a_damaged_avalanches_file_is_refused_by_name_and_rebuilt(tmp_path, whole):
    folder = tmp_path / "s"
    granjam.run_study(folder, SPEC, progress=False, threads=1)
    part = sorted((folder / "avalanches").glob("*.parquet"))[1]
    data = bytearray(part.read_bytes())
    data[len(data) // 3] ^= 0xFF
    part.write_bytes(bytes(data))
    with pytest.raises(granjam.StudyFileError, match=part.name):
        granjam.load(folder)
    assert any(part.name in p for p in verify(folder).problems)
    # A lost checkpoint of the segment before: that unit is run again first.
    checkpoint = sorted((folder / "flows").glob("*.npz"))[0]
    checkpoint.unlink()
    rebuilt = granjam.run_study(folder, SPEC, progress=False, threads=1)
    pd.testing.assert_frame_equal(rebuilt.avalanches, whole.avalanches)


def test_a_silo_that_runs_out_leaves_empty_segments_and_a_sound_study(tmp_path):
    # 60 disks through D = 3 with no refill: the first avalanche empties the silo.
    spec = StudySpec(**{**BASE, "n": 60, "apertures": (3.0,), "production_taps": 2},
                     flows=FlowSpec(avalanches=20, segment=5, refill="none", remove="arch"))  # fmt: skip
    study = granjam.run_study(tmp_path / "s", spec, progress=False, threads=1)
    assert study.complete and verify(tmp_path / "s").sound
    t = study.avalanches
    assert len(t) >= 1 and t["ended"].iloc[-1] == "ran_out" and t["avalanche"].tolist() == list(range(len(t)))


def test_a_study_killed_mid_sequence_resumes_bit_for_bit(tmp_path, whole):
    # The child SIGKILLs itself right after the second flow checkpoint lands: sequence 0
    # stands after avalanche 3 of 6 (its segments 0-2 and 2-4 done), sequence 1 not begun.
    folder = tmp_path / "killed"
    script = textwrap.dedent(
        f"""
        import json, os, signal
        import granjam

        replace, landed = os.replace, []

        def replace_then_die(src, dst, *args, **kwargs):
            replace(src, dst, *args, **kwargs)
            if str(dst).endswith(".npz") and "/flows/" in str(dst):
                landed.append(dst)
                if len(landed) == 2:
                    os.kill(os.getpid(), signal.SIGKILL)

        os.replace = replace_then_die
        spec = granjam.StudySpec.from_dict(json.loads({json.dumps(json.dumps(SPEC.to_dict()))}))
        granjam.run_study({str(folder)!r}, spec, progress=False, threads=1)
        """
    )
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert proc.returncode == -signal.SIGKILL, f"not killed at the second flow checkpoint: {proc.stderr[-2000:]}"
    assert sorted(p.name for p in (folder / "flows").glob("*.npz")) == ["g1_f0_p0_a0-2.npz", "g1_f0_p0_a2-4.npz"]
    # The second segment's record was never written: its unit runs again from the first's checkpoint.
    assert not (folder / "manifest" / "g1_f0_p0_a2-4.json").exists()
    resumed = granjam.run_study(folder, SPEC, progress=False, threads=1)
    pd.testing.assert_frame_equal(resumed.avalanches, whole.avalanches)
    assert len(resumed.meta["sessions"]) == 2 and json.loads((folder / "study.json").read_text())["spec"]["flows"]


def test_dask_runs_the_sequences_as_independent_tasks_to_the_same_table(tmp_path, whole):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            b = granjam.run_study(tmp_path / "dask", SPEC, client=client, progress=False)
    assert b.complete and b.meta["sessions"][-1]["executor"].startswith("dask")
    pd.testing.assert_frame_equal(b.avalanches, whole.avalanches)


def test_the_flow_table_counts_jams_per_disk_at_risk_with_run_outs_censored():
    from granjam.report.tables import flow_table

    # Sequence 0: s = 3, 1 (jammed); sequence 1: s = 4 (jammed), 2 (ran out). At risk:
    # (3 + 1) + (1 + 1) + (4 + 1) + 2 = 13 disks, 3 jams.
    t = pd.DataFrame({
        "gamma": 1.0, "D": 2.5, "item": "2.5@4.0", "packing": [0, 0, 5, 5], "avalanche": [0, 1, 0, 1],
        "s": [3, 1, 4, 2], "ended": ["jammed", "jammed", "jammed", "ran_out"],
    })  # fmt: skip
    row = flow_table(t, "none").iloc[0]
    assert (row["sequences"], row["avalanches"], row["steady"], row["ran_out"]) == (2, 4, 4, 1)
    assert row["s_mean"] == 2.5 and (row["jams"], row["trials"]) == (3, 13) and row["hazard"] == 3 / 13
    # Under recirculation each sequence's transient is dropped (MSER-5): 20 avalanches of
    # 50 then 40 of 2 keep only the steady 2s.
    s = [50] * 20 + [2] * 40
    long = pd.DataFrame({"gamma": 1.0, "D": 2.5, "item": "2.5@4.0", "packing": 0, "avalanche": range(60), "s": s,
                         "ended": "jammed"})  # fmt: skip
    row = flow_table(long, "recirculate").iloc[0]
    assert row["steady"] == 40 and row["s_mean"] == 2.0 and row["s_sem"] == 0.0


def test_the_report_lists_the_flows_per_cell(whole):
    from granjam.reproduce import report

    r = report(whole.folder, figures=False)
    flows = r["flows"]
    assert len(flows) == 1 and flows["avalanches"].iloc[0] == 12 and (whole.folder / "flows.csv").is_file()
    assert "## Flow sequences at every Γ and opening" in r.text and "2.5@4.0" in r.text
    # The hazard, the survival's median, the lag-1 correlation and the tail test per cell
    # (the tail test over 12 avalanches can tell neither law, but it is there).
    row = flows.iloc[0]
    steady = []
    for _, sequence in whole.avalanches.groupby("packing"):
        sequence = sequence.sort_values("avalanche")
        steady.append(sequence.iloc[granjam.flowing.mser_truncation(sequence["s"]) :])
    kept = pd.concat(steady)
    s, jammed = kept["s"].to_numpy(), (kept["ended"] == "jammed").to_numpy()
    assert row["s_median"] == granjam.stats.kaplan_meier_median(s, jammed) and np.isfinite(row["hazard"])
    groups = np.concatenate([np.full(len(q), i) for i, q in enumerate(steady)])
    assert np.isclose(row["lag1"], granjam.stats.lag_correlation(s, 1, groups=groups)["correlation"].iloc[0])
    assert {"tail_R", "tail_p", "tail"} <= set(flows.columns)
    try:
        tail = granjam.stats.tail_test(s, jammed=jammed)
    except ImportError:
        assert np.isnan(row["tail_R"]) and "powerlaw" in row["tail"]
    else:
        assert (row["tail_R"], row["tail_p"], row["tail"]) == (tail.R, tail.p, tail.preferred())
    assert np.isclose(row["rate"], s.sum() / (kept["last_exit"].sum() * SPEC.model.discharge_step))
    for header in ("median s (survival)", "lag-1 corr.", "tail R (p)", "jam probability per disk", "flow rate"):
        assert header in r.text


def _alone(study, spec, item=0, packing=0):
    """The flow granjam.flow gives for one sequence of ``study``."""
    opening = spec.openings[item]
    seed = sequence_seed(spec.protocol.seed, 1.0, packing, opening)
    group = list(opening) if isinstance(opening, tuple) else opening
    f = spec.flows
    return granjam.flow(
        study.packings_of(1.0)[packing], group, avalanches=f.avalanches, model=spec.model, seed=seed,
        **f.flow_arguments(),
    )  # fmt: skip


@pytest.mark.parametrize("unjam", ["blast", "tap"])
def test_every_unjam_rule_runs_in_a_study_as_granjam_flow_runs_it(tmp_path, unjam):
    # Two chains of two packings each: the sequences start from packings 0 and 2 (chain 1).
    spec = SPEC.replace(flows=FlowSpec(avalanches=4, segment=2, every=2, unjam=unjam, gamma=0.5), replicas=2)
    study = granjam.run_study(tmp_path / "s", spec, progress=False, threads=1)
    t = study.avalanches
    for i in (0, 2):
        alone = _alone(study, spec, packing=i).avalanches
        mine = t[t["packing"] == i]
        assert mine["s"].tolist() == alone["s"].tolist() and len(alone) == 4
        assert mine["moves"].tolist() == alone["moves"].tolist()
        saved = study.packings[study.packings["index"] == i].iloc[0]
        assert (mine["replica"] == saved["replica"]).all() and (mine["tap"] == saved["tap"]).all()
    assert sorted(t["replica"].unique()) == [0, 1]


def test_a_group_of_openings_flows_with_its_disks_out_by_opening(tmp_path):
    spec = StudySpec(**{**BASE, "width": 10.0, "apertures": None, "production_taps": 2},
                     openings=[(Opening(2.0, 3.0), Opening(2.0, 7.0))], flows=FlowSpec(avalanches=4, segment=2))  # fmt: skip
    study = granjam.run_study(tmp_path / "s", spec, progress=False, threads=1)
    alone = _alone(study, spec).avalanches
    t = study.avalanches
    assert (t["item"] == "2.0@3.0+2.0@7.0").all() and t["s"].tolist() == alone["s"].tolist()
    assert [list(v) for v in t["s_by_opening"]] == alone[["s_0", "s_1"]].to_numpy().tolist()


def test_a_folder_of_other_flows_is_refused_naming_them(tmp_path, whole):
    with pytest.raises(ValueError, match=r"flows.avalanches: 7 != 6\)"):
        granjam.run_study(whole.folder, SPEC.replace(flows=FLOWS.replace(avalanches=7)), progress=False)
    with pytest.raises(ValueError, match=r"flows: None != \{'avalanches': 6"):
        granjam.run_study(whole.folder, StudySpec(**BASE), progress=False)


def test_verify_rebuilds_the_records_of_flow_segments_from_their_files(tmp_path, whole):
    import shutil

    folder = tmp_path / "copy"
    shutil.copytree(whole.folder, folder)
    shutil.rmtree(folder / "manifest")
    check = verify(folder, repair=True)
    assert check.sound and {u for u in check.rebuilt if "_f0_" in u} == {
        f"g1_f0_p{i}_a{a}-{b}" for i in (0, 1) for a, b in FLOWS.segments()
    }
    pd.testing.assert_frame_equal(granjam.load(folder).avalanches, whole.avalanches)
    # A segment's avalanches moved under another segment's name prove nothing.
    shutil.rmtree(folder / "manifest")
    (folder / "avalanches" / "g1_f0_p0_a2-4.parquet").write_bytes(
        (folder / "avalanches" / "g1_f0_p0_a0-2.parquet").read_bytes()
    )
    check = verify(folder)
    assert any("g1_f0_p0_a2-4.parquet: not the avalanches 2..3 in order" in p for p in check.problems)


def test_granjam_reproduce_reads_the_flows_of_a_study_file(tmp_path, capsys):
    from granjam import cli

    path = tmp_path / "s.toml"
    path.write_text(SPEC.to_toml())
    assert cli.main(["reproduce", "--config", str(path), "--out", str(tmp_path / "s"), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert f"study key {SPEC.key}" in out and "flows per Γ: 2 sequence(s) of 6 avalanches" in out
    assert "9 units" in out


# -- faults in the flows' files, and kills anywhere ------------------------------------

KINDS = ("delete", "truncate", "flip")


def _damaged_then_rebuilt(whole, tmp_path, relative: str, kind: str, at: float = 0.5) -> str:
    """Damage one flow file of a copy of ``whole``; the copy is refused naming a file of it,
    or read as incomplete, never read as complete and different; a rerun (after the file
    named is removed, as a user would) rebuilds the same avalanches. Returns the outcome."""
    import shutil

    folder = tmp_path / f"{kind}_{at}_{relative.replace('/', '_')}"
    shutil.copytree(whole.folder, folder)
    target = folder / relative
    data = target.read_bytes()
    if kind == "delete":
        target.unlink()
    elif kind == "truncate":
        target.write_bytes(data[: int(len(data) * at)])
    else:
        flipped = bytearray(data)
        flipped[int(len(data) * at)] ^= 0x10
        target.write_bytes(bytes(flipped))
    try:
        study = granjam.load(folder)
    except granjam.StudyFileError as exc:
        named = folder / str(exc).split(": ", 1)[0]
        assert named.is_relative_to(folder) and named.exists(), f"{kind} {relative}: {exc}"
        named.unlink()
        outcome = "refused"
    else:
        # A checkpoint is read only to go on: a damaged one leaves the study incomplete.
        assert not study.complete, f"{kind} {relative}: read as complete"
        outcome = "incomplete"
    rebuilt = granjam.run_study(folder, SPEC, progress=False, threads=1)
    assert rebuilt.complete, f"{kind} {relative}: not rebuilt"
    pd.testing.assert_frame_equal(rebuilt.avalanches, whole.avalanches)
    return outcome


def test_damaged_flow_files_are_refused_or_incomplete_and_rebuilt(tmp_path, whole):
    cases = [
        ("avalanches/g1_f0_p1_a2-4.parquet", "truncate"),
        ("avalanches/g1_f0_p0_a0-2.parquet", "flip"),
        ("flows/g1_f0_p0_a2-4.npz", "flip"),
        ("flows/g1_f0_p1_a0-2.npz", "delete"),
    ]
    outcomes = [_damaged_then_rebuilt(whole, tmp_path, rel, kind) for rel, kind in cases]
    assert outcomes[0] == "refused" and outcomes[3] == "incomplete"


@pytest.mark.validation
@pytest.mark.timeout(1800)
def test_every_damage_to_every_flow_file_is_caught_and_rebuilt(tmp_path, whole):
    files = sorted(
        str(p.relative_to(whole.folder)) for sub in ("avalanches", "flows") for p in (whole.folder / sub).glob("*")
    )
    outcomes = [
        _damaged_then_rebuilt(whole, tmp_path, rel, kind, at) for rel in files for kind in KINDS for at in (0.1, 0.7)
    ]
    print(f"\n{len(outcomes)} damages: {outcomes.count('refused')} refused, {outcomes.count('incomplete')} incomplete")


@pytest.mark.validation
@pytest.mark.timeout(1800)
def test_kills_at_random_points_of_a_flow_study_resume_bit_for_bit(tmp_path, whole):
    import random

    def child(folder, kill_at):
        script = textwrap.dedent(
            f"""
            import json, os, signal
            import granjam
            calls = 0
            def counted(real):
                def call(*args, **kwargs):
                    global calls
                    calls += 1
                    if calls == {kill_at}:
                        os.kill(os.getpid(), signal.SIGKILL)
                    return real(*args, **kwargs)
                return call
            for name in ("open", "write", "chmod", "replace"):
                setattr(os, name, counted(getattr(os, name)))
            spec = granjam.StudySpec.from_dict(json.loads({json.dumps(json.dumps(SPEC.to_dict()))}))
            granjam.run_study({str(folder)!r}, spec, progress=False, threads=1)
            print(calls)
            """
        )
        return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)

    counting = child(tmp_path / "counted", 0)
    assert counting.returncode == 0, counting.stderr
    calls = int(counting.stdout.split()[-1])
    points = sorted(random.Random(5).sample(range(1, calls + 1), 16))
    for k in points:
        folder = tmp_path / f"k{k}"
        assert child(folder, k).returncode == -signal.SIGKILL
        resumed = granjam.run_study(folder, SPEC, progress=False, threads=1)
        pd.testing.assert_frame_equal(resumed.avalanches, whole.avalanches)
    print(f"\nkilled at file system calls {points} of {calls}: every one resumed bit for bit")


def test_a_sequence_of_a_study_is_run_again_bit_for_bit(whole):
    again = whole.sequence(1.0, 1)
    mine = whole.avalanches[whole.avalanches["packing"] == 1].reset_index(drop=True)
    assert again.avalanches["s"].tolist() == mine["s"].tolist() and len(again.exits) == mine["s"].sum()
    assert again.avalanches["moves"].tolist() == mine["moves"].tolist()
    with pytest.raises(ValueError, match=r"from packings \[0, 1\] through items 0..0"):
        whole.sequence(1.0, 2)
    with pytest.raises(ValueError, match="gamma must be one of"):
        whole.sequence(0.5, 0)


# -- continuous recirculation: sequences stopped at their disks out --------------------

CONTINUOUS_BASE = {**BASE, "n": 80, "apertures": (3.0,)}
CONTINUOUS = FlowSpec(avalanches=12, segment=3, refill="continuous", disks=120)
CONTINUOUS_SPEC = StudySpec(**CONTINUOUS_BASE, flows=CONTINUOUS)


@pytest.fixture(scope="module")
def continuous(tmp_path_factory):
    return granjam.run_study(tmp_path_factory.mktemp("continuous") / "s", CONTINUOUS_SPEC, progress=False, threads=1)


def test_disks_is_recorded_only_when_set_so_every_spec_before_keeps_its_key():
    # The keys of FLOWS and SPEC as granjam computed them before FlowSpec had disks.
    assert FLOWS.disks is None and "disks" not in FLOWS.to_dict()
    assert FLOWS.key == "3ad9dcd992440f14" and SPEC.key == "26e4b6be2176d993"
    assert "# disks = (not set)" in SPEC.to_toml() and StudySpec.from_toml(SPEC.to_toml()).key == SPEC.key
    stopped = FLOWS.replace(disks=50)
    assert stopped.to_dict()["disks"] == 50 and FlowSpec.from_dict(stopped.to_dict()) == stopped
    assert stopped.key != FLOWS.key and stopped.flow_arguments()["disks"] == 50
    # A stop in disks out with any refill; required with "continuous", refused by name without.
    assert FlowSpec(avalanches=3, refill="none", disks=10).disks == 10
    with pytest.raises(ValueError, match=r"flows.disks is required with flows.refill = \"continuous\""):
        FlowSpec(avalanches=3, refill="continuous")
    with pytest.raises(ValueError, match="flows.disks is required"):
        StudySpec(**BASE, flows={"avalanches": 3, "refill": "continuous"})
    with pytest.raises(ValueError, match="flows.disks must be >= 1"):
        FlowSpec(avalanches=3, disks=0)
    with pytest.raises(TypeError, match="flows.disks"):
        FlowSpec(avalanches=3, disks=2.5)
    # A folder's flows with and without a stop differ by name, whichever side has it.
    assert SPEC.differences(SPEC.replace(flows=stopped)) == ["flows.disks: None != 50"]
    assert SPEC.replace(flows=stopped).differences(SPEC) == ["flows.disks: 50 != None"]


def test_the_study_toml_s_flows_table_accepts_disks(tmp_path, capsys):
    from granjam import cli

    text = CONTINUOUS_SPEC.to_toml()
    assert "\ndisks = 120\n" in text and '\nrefill = "continuous"\n' in text
    assert '# choices: "none", "recirculate", "continuous"' in text
    back = StudySpec.from_toml(text)
    assert back == CONTINUOUS_SPEC and back.key == CONTINUOUS_SPEC.key and back.flows.disks == 120
    with pytest.raises(ValueError, match="flows.disks is required"):
        StudySpec.from_toml(text.replace("\ndisks = 120\n", "\n"))
    path = tmp_path / "s.toml"
    path.write_text(text)
    assert cli.main(["reproduce", "--config", str(path), "--out", str(tmp_path / "s"), "--dry-run"]) == 0
    assert "refill = continuous, segments of 3, each stopped at 120 disks out" in capsys.readouterr().out


def test_a_continuous_study_runs_the_flows_granjam_flow_gives_stopped_at_their_disks(continuous):
    t = continuous.avalanches
    assert continuous.complete and verify(continuous.folder).sound
    for i, packing in enumerate(continuous.packings_of(1.0)):
        seed = sequence_seed(CONTINUOUS_SPEC.protocol.seed, 1.0, i, CONTINUOUS_SPEC.openings[0])
        alone = granjam.flow(
            packing, 3.0, refill="continuous", disks=120, avalanches=12, model=CONTINUOUS_SPEC.model, seed=seed
        ).avalanches
        mine = t[t["packing"] == i].reset_index(drop=True)
        assert len(mine) == len(alone) < 12 and mine["ended"].iloc[-1] == "stopped" and mine["s"].sum() == 120
        assert (mine["inside"] == 80).all() and (mine["ended"].iloc[:-1] == "jammed").all()
        for column in alone.columns:
            if column == "members":
                assert all(np.array_equal(x, y) for x, y in zip(mine[column], alone[column]))
            else:
                np.testing.assert_array_equal(mine[column].to_numpy(), alone[column].to_numpy(), err_msg=column)
        # The segments after the stop are there, empty, and their checkpoints say so.
        from granjam.study.storage import avalanches_path, flow_checkpoint_path, read_flow_checkpoint

        for a, b in CONTINUOUS.segments():
            part = pd.read_parquet(avalanches_path(continuous.folder, 1.0, 0, i, a, b))
            assert len(part) == (mine["avalanche"].between(a, b - 1)).sum()
            state = read_flow_checkpoint(flow_checkpoint_path(continuous.folder, 1.0, 0, i, a, b), CONTINUOUS_SPEC.key)
            assert state["avalanche"] == b and sorted(state["labels"]) == list(range(80))
            if a > mine["avalanche"].iloc[-1]:
                assert len(part) == 0 and state["out_total"] == 120 and not state["jammed"]
    # A sequence that stops inside a later segment leaves that segment short: the test's
    # silos stop in segments 0 and 1 (as measured on 2026-12-24; a change there changes this).
    assert sorted(t.groupby("packing")["avalanche"].max() // CONTINUOUS.segment) == [0, 1]


def test_a_continuous_study_s_cut_into_segments_changes_no_avalanche(tmp_path, continuous):
    whole = CONTINUOUS_SPEC.replace(flows=CONTINUOUS.replace(segment=12))
    one = granjam.run_study(tmp_path / "one", whole, progress=False, threads=1)
    pd.testing.assert_frame_equal(one.avalanches.drop(columns="unit"), continuous.avalanches.drop(columns="unit"))
    again = continuous.sequence(1.0, 1)
    assert again.avalanches["s"].tolist() == continuous.avalanches.query("packing == 1")["s"].tolist()
    assert again.stopped == "disks"


def test_short_segments_are_proved_by_the_stop_and_refused_without_it(tmp_path, continuous):
    import shutil

    from granjam.study.storage import flow_checkpoint_path, read_flow_checkpoint, write_flow_checkpoint

    folder = tmp_path / "copy"
    shutil.copytree(continuous.folder, folder)
    shutil.rmtree(folder / "manifest")
    # Proved from their files alone, the short and empty segments of the stopped sequences are sound.
    check = verify(folder, repair=True)
    assert check.sound and {u for u in check.rebuilt if "_f0_" in u} == {
        f"g1_f0_p{i}_a{a}-{b}" for i in (0, 1) for a, b in CONTINUOUS.segments()
    }
    pd.testing.assert_frame_equal(granjam.load(folder).avalanches, continuous.avalanches)
    shutil.rmtree(folder / "manifest")
    # The checkpoint after the empty segment claims fewer disks out than the stop.
    path = flow_checkpoint_path(folder, 1.0, 0, 0, 9, 12)
    state = read_flow_checkpoint(path, CONTINUOUS_SPEC.key)
    write_flow_checkpoint(path, {**state, "out_total": 119}, CONTINUOUS_SPEC.key)
    check = verify(folder)
    assert any("g1_f0_p0_a9-12.parquet: 0 avalanches, its segment has 3" in p for p in check.problems), check.problems


def test_a_continuous_study_killed_mid_sequence_resumes_bit_for_bit(tmp_path, continuous):
    # The child SIGKILLs itself right after the checkpoint of sequence 1's first segment
    # lands: the sequence stands after avalanche 2, before its stop.
    folder = tmp_path / "killed"
    script = textwrap.dedent(
        f"""
        import json, os, signal
        import granjam

        replace = os.replace

        def replace_then_die(src, dst, *args, **kwargs):
            replace(src, dst, *args, **kwargs)
            if str(dst).endswith("/flows/g1_f0_p1_a0-3.npz"):
                os.kill(os.getpid(), signal.SIGKILL)

        os.replace = replace_then_die
        spec = granjam.StudySpec.from_dict(json.loads({json.dumps(json.dumps(CONTINUOUS_SPEC.to_dict()))}))
        granjam.run_study({str(folder)!r}, spec, progress=False, threads=1)
        """
    )
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert proc.returncode == -signal.SIGKILL, f"not killed at the checkpoint: {proc.stderr[-2000:]}"
    assert not (folder / "manifest" / "g1_f0_p1_a0-3.json").exists()
    assert continuous.avalanches.query("packing == 1")["avalanche"].max() >= 3  # it was mid-sequence
    resumed = granjam.run_study(folder, CONTINUOUS_SPEC, progress=False, threads=1)
    pd.testing.assert_frame_equal(resumed.avalanches, continuous.avalanches)
    assert json.loads((folder / "study.json").read_text())["spec"]["flows"]["disks"] == 120
