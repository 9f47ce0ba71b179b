"""Ctrl-C and a closed pipe at the command line, in real processes (issue 21, item 1):
Ctrl-C during ``granjam reproduce`` is one line saying how far the study got (exit 130)
and rerunning the same command continues it; a reader that goes away (``| head``) ends
the command quietly (exit 141)."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
import types

import pytest

import granjam
import granjam.reproduce
from granjam import cli

# A study of a few seconds, in small units so that Ctrl-C lands in the middle of it.
ARGS = ["--gammas", "1.0", "--apertures", "2.0", "--n", "100", "--width", "8", "--equilibration", "100",
        "--production", "60", "--save-every", "6", "--replicas", "1", "--segment-taps", "10", "--threads", "1"]  # fmt: skip

# The command line in a process of its own, with the report (tests/test_study.py checks
# it) left out: its figures would take most of the time limit on a loaded machine. The
# stand-in has the two fields the command prints (a bare {} made a run that finished
# before its Ctrl-C crash in cli._report, on a loaded machine).
RUN = (
    "import sys, types, granjam.reproduce as r; "
    "r.report = lambda *a, **k: types.SimpleNamespace(text='', html=None); "
    "from granjam.cli import main; sys.exit(main(sys.argv[1:]))"
)


def units_logged(folder) -> int:
    try:
        return sum(" unit " in line for line in (folder / "study.log").read_text().splitlines())
    except FileNotFoundError:
        return 0


def test_ctrl_c_is_one_line_and_the_same_command_continues(tmp_path, monkeypatch):
    folder = tmp_path / "s"
    argv = [sys.executable, "-c", RUN, "reproduce", "--out", str(folder), *ARGS]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 40
    while units_logged(folder) < 2 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert proc.poll() is None, "the study ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    lines = err.splitlines()
    assert len(lines) == 1, err
    m = re.fullmatch(
        rf"granjam reproduce: interrupted: (\d+) of (\d+) units done, kept in {re.escape(str(folder))}; "
        r"run the same command again to continue from there",
        lines[0],
    )
    assert m, lines[0]
    done, total = int(m.group(1)), int(m.group(2))
    assert 2 <= done < total == 17  # 16 segments of 10 taps + 1 batch
    log = (folder / "study.log").read_text().splitlines()
    assert log[-1].endswith(f"interrupted: {done} of {total} units done; the same command continues")
    assert units_logged(folder) == done  # every unit done has its line, none more
    assert not (folder / ".granjam.lock").exists()
    # The same command continues from there (here in this process, to spare a start of
    # Python under the time limit): no unit is run twice.
    monkeypatch.setattr(granjam.reproduce, "report", lambda *a, **k: types.SimpleNamespace(text="", html=None))
    assert cli.main(["reproduce", "--out", str(folder), *ARGS, "--quiet"]) == 0
    log = (folder / "study.log").read_text().splitlines()
    assert any(
        line.endswith(f"resume: {done} of {total} units done") or f"resume: {done} of {total}" in line for line in log
    )
    assert units_logged(folder) == total
    assert log[-1].split(" ", 1)[1].startswith(f"finish: {total} of {total} units done")
    study = granjam.load(folder)
    assert study.complete and len(study.discharges) == 10
    assert len(json.loads((folder / "study.json").read_text())["sessions"]) == 2


@pytest.mark.parametrize("argv", [["config"], ["reproduce", "--dry-run", "--out", "x"], ["model"]])
def test_a_closed_pipe_ends_quietly(argv, tmp_path):
    # `granjam config | head -3` where head has gone: the reader's end closed before the
    # command writes anything, so the broken pipe is certain, not a race.
    proc = subprocess.Popen(
        [sys.executable, "-m", "granjam.cli", *argv], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.stderr.close()
    assert proc.wait(timeout=50) == 141 and err == ""


def test_head_of_a_command_in_a_shell(tmp_path):
    # As a user types it: the first lines, nothing else on the terminal.
    out = subprocess.run(
        f"{sys.executable} -m granjam.cli config | head -3", shell=True, cwd=tmp_path, capture_output=True,
        text=True, timeout=50, env={**os.environ},
    )  # fmt: skip
    assert out.returncode == 0 and out.stderr == "" and len(out.stdout.splitlines()) == 3
