"""One study file (``granjam config``, ``--config``, the folder's ``study.toml``), the
commented ``granjam model``, ``--dry-run``, ``study.log`` with ``-v``/``--quiet``, and the
help text (issue 21, items 5 and 8)."""

from __future__ import annotations

import argparse
import re
import socket

import matplotlib

matplotlib.use("Agg")

import pytest

import granjam
from granjam import Model, cli
from granjam.model import CHOICES
from granjam.study import StudySpec

TINY = ["--gammas", "1.0", "0.5", "--apertures", "2.0", "--n", "40", "--width", "6", "--equilibration", "2",
        "--production", "4", "--save-every", "2", "--replicas", "1", "--segment-taps", "3"]  # fmt: skip


def key_of_dry_run(capsys, argv) -> str:
    assert cli.main(["reproduce", *argv, "--dry-run"]) == 0
    out = capsys.readouterr().out
    return re.search(r"study key (\w+)", out).group(1)


def test_config_round_trip_is_the_default_study(capsys, tmp_path, monkeypatch):
    # granjam config > s.toml && granjam reproduce --config s.toml: the default study.
    monkeypatch.chdir(tmp_path)
    assert cli.main(["config"]) == 0
    (tmp_path / "s.toml").write_text(capsys.readouterr().out)
    default = StudySpec.at_scale("quick", model=Model.preset(cli.REPRODUCE_PRESET))
    assert StudySpec.from_toml((tmp_path / "s.toml").read_text()) == default
    assert key_of_dry_run(capsys, ["--config", "s.toml"]) == key_of_dry_run(capsys, []) == default.key
    # Explicit options override the file as they override a scale.
    assert key_of_dry_run(capsys, ["--config", "s.toml", "--equilibration", "150", "--set", "mc_loops=25"]) == (
        key_of_dry_run(capsys, ["--equilibration", "150", "--set", "mc_loops=25"])
    )
    # A file of another scale, options on top; and config prints what the options make.
    assert cli.main(["config", "--scale", "paper", *TINY]) == 0
    (tmp_path / "t.toml").write_text(capsys.readouterr().out)
    assert key_of_dry_run(capsys, ["--config", "t.toml"]) == key_of_dry_run(capsys, ["--scale", "paper", *TINY])
    assert key_of_dry_run(capsys, ["--config", "t.toml", "--width", "8"]) == key_of_dry_run(
        capsys, ["--scale", "paper", *TINY, "--width", "8"]
    )  # the centred opening stays centred in the wider box


def test_the_study_file_comments_every_field_from_one_source(capsys):
    assert cli.main(["config"]) == 0
    text = capsys.readouterr().out
    # Every field of the three values and of the spec is there, each under a comment.
    for name in [*Model.field_names(), *granjam.Protocol.field_names(), "width", "gammas", "openings", "scale"]:
        # A field unset by default (the protocol's sizes) is shown commented out.
        line = next(i for i, t in enumerate(text.splitlines()) if t.startswith((f"{name} = ", f"# {name} = (not set)")))
        assert text.splitlines()[line - 1].startswith("#"), name
    for name, choices in CHOICES.items():  # the core's choices, not a list of the CLI's
        assert f"# choices: {', '.join(f'{c!r}'.replace(chr(39), chr(34)) for c in choices)}\n{name} = " in text
    assert "[0, MAX_MC_LOOPS = 100000]" in text  # a named bound is given its value
    assert "[model]" in text and "[scene]" in text and "[protocol]" in text


def test_granjam_model_prints_comments_and_reads_back(capsys, tmp_path):
    assert cli.main(["model", "--set", "kernel=plain"]) == 0
    text = capsys.readouterr().out
    assert Model.from_toml(text) == Model(kernel="plain")
    assert '# choices: "plain", "fast"\nkernel = "plain"' in text
    assert "# discharge_delta = (not set)" in text  # None: TOML has no null
    path = tmp_path / "m.toml"
    path.write_text(text)
    args = cli.build_parser().parse_args(["reproduce", "--model", str(path), "--set", "mc_loops=40"])
    assert cli.model_from_args(args) == Model(kernel="plain", mc_loops=40)


def test_dry_run_prints_the_plan_and_writes_nothing(capsys, tmp_path):
    folder = tmp_path / "study"
    assert cli.main(["reproduce", "--out", str(folder), "--scale", "paper", "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert not folder.exists()
    assert f"study {folder} (new): paper scale" in out
    assert "per Γ: 1 chain(s) of 1000 + 5000 taps, a packing every 10 (500 packings), 2000 discharges" in out
    assert "in all: 48008 deposits and taps, 16000 discharges, 560 units" in out
    assert out.rstrip().endswith("dry run: nothing was written")
    # An unreachable scheduler is not contacted by a dry run: it checks what it can.
    pytest.importorskip("distributed")
    assert cli.main(["reproduce", "--out", str(folder), "--scheduler", "tcp://10.255.255.1:8786", "--dry-run"]) == 0
    assert "on the Dask scheduler tcp://10.255.255.1:8786" in capsys.readouterr().out


@pytest.fixture
def no_report(monkeypatch):
    """The report (tests/test_study.py checks it) stubbed: its figures take half a minute
    on a loaded machine."""
    import pandas as pd

    def report(*args, **kwargs):
        result = granjam.reproduce.Report({"avalanches": pd.DataFrame({"s": [1]})})
        result.text = "== avalanches =="
        return result

    monkeypatch.setattr(granjam.reproduce, "report", report)


def test_study_log_verbose_quiet_and_study_toml(capsys, tmp_path, no_report):
    folder = tmp_path / "s"
    spec = cli.spec_from_args(cli.build_parser().parse_args(["reproduce", *TINY]))
    assert cli.main(["reproduce", "--out", str(folder), *TINY, "-v"]) == 0
    captured = capsys.readouterr()
    log = (folder / "study.log").read_text().splitlines()
    units = [line for line in log if " unit " in line]
    assert len(units) == spec.units() == 6  # one line per unit: 2 Γ × (2 segments + 1 batch)
    host = socket.gethostname()
    assert all(re.search(rf" done in \d+\.\d s on {re.escape(host)} pid \d+ \(\d of 6 units\)$", u) for u in units)
    assert units[-1].endswith("(6 of 6 units)")
    assert " start: 0 of 6 units done" in log[0] and " finish: 6 of 6 units done" in log[-1]
    assert captured.err.splitlines() == log  # -v prints the log's lines as they come
    assert "== avalanches ==" in captured.out
    # The folder keeps the study it ran; rerunning it from there resumes it, quietly.
    assert StudySpec.from_toml((folder / "study.toml").read_text()) == spec
    assert cli.main(["reproduce", "--config", str(folder / "study.toml"), "--out", str(folder), "--quiet"]) == 0
    assert capsys.readouterr() == ("", "")
    log = (folder / "study.log").read_text().splitlines()
    assert " checking 6 recorded units" in log[-3] and " resume: 6 of 6 units done" in log[-2]


def test_a_folder_of_the_old_streams_continues_with_them(capsys, tmp_path, no_report):
    # A study begun before the streams by identity: the same command continues it with
    # its recorded scheme, and says so, rather than refusing the folder; a folder that
    # differs in more than the scheme is still refused, naming the difference.
    from granjam.study.runner import check_folder

    folder = tmp_path / "old"
    args = ["reproduce", "--out", str(folder), *TINY]
    spec = cli.spec_from_args(cli.build_parser().parse_args(args))
    assert spec.discharge_streams == "by_identity"
    old = spec.replace(discharge_streams="by_index")
    granjam.study.run_study(folder, old, progress=False)
    with pytest.raises(ValueError, match="discharge_streams"):
        check_folder(folder, spec)
    recorded = granjam.load(folder).discharges
    assert cli.main(args) == 0
    out = capsys.readouterr().out
    assert f"{folder}: recorded with discharge streams 'by_index'; it continues with them" in out
    assert f"study key {old.key}" in out
    assert granjam.load(folder).discharges.equals(recorded)
    assert cli.main([*args[:-2], "--segment-taps", "2"]) == 2
    assert "segment_taps" in capsys.readouterr().err


def test_help_says_each_default_once_and_names_the_study(capsys):
    parser = cli.build_parser()
    commands = parser._subparsers._group_actions[0].choices
    assert set(commands) == {"demo", "reproduce", "config", "animate", "model", "report", "scene", "verify", "flow"}
    for name, command in commands.items():
        for action in command._actions:
            if isinstance(action, argparse._HelpAction) or not action.option_strings:
                continue
            text = cli._Help("granjam")._get_help_string(action) % vars(action)
            flag = action.nargs == 0
            # Each option of these commands says its default once (animate's and flow's, whose
            # progress flag says when the bar is drawn by default: at most once).
            said = 0 if flag else 1
            lenient = name in ("animate", "flow") and text.count("default") <= 1
            assert text.count("default") == said or lenient, (name, text)
            assert "(default: None)" not in text
    with pytest.raises(SystemExit):
        cli.main(["reproduce", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "(default: quick, unless --config)" in text and "default: None" not in text
    assert "every option below given explicitly overrides the file's value" in text  # the precedence
    assert "What wins: the --scale (default quick) or the --config file, then every option given explicitly" in text
    with pytest.raises(SystemExit):
        cli.main(["report", "--help"])
    assert "usage: granjam report [-h] [--formats" in capsys.readouterr().out.replace("\n", " ")
    with pytest.raises(SystemExit):
        cli.main(["report", "--help"])
    assert "STUDY" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    top = capsys.readouterr().out
    assert "Manna-Khakhar" in top and "granjam reproduce --out study" in top and "exit status 2" in top
