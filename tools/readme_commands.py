"""Run every command of README.md's code blocks as written, from a fresh copy of the
checkout (CI runs this: ``.ci/run``).

Each line of a ```` ```bash ```` block is a command, run by bash in one temporary folder
that holds a copy of the checkout's tracked files (what a fresh clone holds), in the
README's order: the study the first command makes is the one later commands read. Each
has a time limit. A line whose comment ends in a marker is not run as written:

- ``ci: dry-run``: checked by the tool's own dry run, because it takes hours, needs a
  cluster, or would install over the running granjam: ``granjam reproduce --dry-run``
  (builds the whole study, checks its folder and executor, prints the plan, writes
  nothing), ``pip install --dry-run``, ``cargo test --no-run``, ``pytest
  --collect-only``, ``python SCRIPT --help``;
- ``ci: .ci/run``: the line is one CI runs itself; checked to be in ``.ci/run``, verbatim;
- ``ci: skip (why)``: not run, for the reason given.

A ```` ```python ```` block runs as written (``python -c``) unless an HTML comment
``<!-- ci: skip (why) -->`` stands on the line before it.

Usage: ``python tools/readme_commands.py [--list] [--keep] [--timeout SECONDS]``
(``--folder DIR --from-line N`` goes on in a kept folder from a given line).
Prints one line per command with its wall time; stops at the first failure, printing
its output.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"

MARKER = re.compile(r"(?:#|;)\s*ci:\s*(dry-run|\.ci/run|skip\b.*)$")
SKIP = re.compile(r"<!--\s*ci:\s*skip\b.*-->")

DRY_RUNS = {
    # A command's first words -> what makes it a dry run (appended to it).
    ("granjam", "reproduce"): "--dry-run",
    ("pip", "install"): "--dry-run",
    ("cargo", "test"): "--no-run",
    ("pytest",): "--collect-only -q",
    ("python",): "--help",
}
"""How each tool is asked to check a command without running it."""


@dataclass
class Command:
    """One command of the README: its line, its language, how CI checks it."""

    text: str
    line: int
    language: str  # "bash" or "python"
    mode: str  # "run", "dry-run", ".ci/run" or "skip"


def commands(readme: str) -> list[Command]:
    """The README's commands, in order."""
    out = []
    lines = readme.splitlines()
    i = 0
    while i < len(lines):
        fence = lines[i].strip()
        if fence in ("```bash", "```python"):
            language = fence[3:]
            skipped = i > 0 and SKIP.search(lines[i - 1]) is not None
            start = i + 1
            i = start
            while lines[i].strip() != "```":
                i += 1
            body = lines[start:i]
            if language == "python":
                out.append(Command("\n".join(body), start + 1, "python", "skip" if skipped else "run"))
            else:
                for k, text in enumerate(body):
                    if text.strip() and not text.lstrip().startswith("#"):
                        marker = MARKER.search(text)
                        mode = marker.group(1).strip() if marker else "run"
                        out.append(Command(text.strip(), start + k + 1, "bash", "skip" if skipped else mode))
        i += 1
    return out


def strip_comment(text: str) -> str:
    """The command without its trailing comment (a ``#`` outside quotes)."""
    quote = None
    for k, c in enumerate(text):
        if quote:
            quote = None if c == quote else quote
        elif c in "'\"":
            quote = c
        elif c == "#" and (k == 0 or text[k - 1].isspace()):
            return text[:k].rstrip()
    return text.rstrip()


def dry(command: str) -> str:
    """``command`` (one or more joined by ``&&``) with each part made a dry run."""
    parts = []
    for part in strip_comment(command).split("&&"):
        words = part.split()
        flag = next((f for lead, f in DRY_RUNS.items() if tuple(words[: len(lead)]) == lead), None)
        if flag is None:
            raise ValueError(f"no dry run known for {part.strip()!r}; add it to DRY_RUNS or run it")
        parts.append(f"{part.strip()} {flag}")
    return " && ".join(parts)


def fresh_copy(into: Path) -> None:
    """The checkout's tracked files, as they are in the work tree, copied into ``into``."""
    listed = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    for name in listed.decode().split("\0"):
        if name and (ROOT / name).is_file():
            target = into / name
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, target)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--list", action="store_true", help="print the commands and how each is checked; run nothing")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder (its path is printed)")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds each command may take (default: 900)")
    ap.add_argument("--folder", type=Path, help="run in this folder (one kept by --keep), not in a fresh copy")
    ap.add_argument("--from-line", type=int, default=0, help="start at the command on this README line")
    args = ap.parse_args()
    found = commands(README.read_text())
    ci_run = (ROOT / ".ci" / "run").read_text().splitlines()
    if args.list:
        for c in found:
            shown = c.text if c.language == "bash" else f"[python block, {len(c.text.splitlines())} lines]"
            print(f"README.md:{c.line}  {c.mode:8}  {shown}")
        return 0
    found = [c for c in found if c.line >= args.from_line]
    if args.folder is None:
        folder = Path(tempfile.mkdtemp(prefix="granjam-readme-"))
        print(f"README.md's commands, in a fresh copy of the checkout: {folder}", flush=True)
        fresh_copy(folder)
    else:
        folder, args.keep = args.folder, True
        print(f"README.md's commands from line {args.from_line}, in {folder}", flush=True)
    env = {**os.environ, "MPLBACKEND": "Agg"}
    total = time.perf_counter()
    try:
        for c in found:
            where = f"README.md:{c.line}"
            if c.mode.startswith("skip"):
                print(f"{where}  {c.mode if c.mode != 'skip' else 'skipped (marked)'}: {c.text.splitlines()[0][:60]}")
                continue
            if c.mode == ".ci/run":
                command = strip_comment(c.text)
                if not any(command in line for line in ci_run):
                    print(f"{where}  FAILED: marked 'ci: .ci/run' but .ci/run does not run {command!r}")
                    return 1
                print(f"{where}  in .ci/run  {command}", flush=True)
                continue
            if c.language == "python":
                argv, shown = [sys.executable, "-c", c.text], f"[python block, {len(c.text.splitlines())} lines]"
            else:
                command = dry(c.text) if c.mode == "dry-run" else strip_comment(c.text)
                argv, shown = ["bash", "-e", "-o", "pipefail", "-c", command], command
            start = time.perf_counter()
            try:
                out = subprocess.run(argv, cwd=folder, env=env, capture_output=True, text=True, timeout=args.timeout)
            except subprocess.TimeoutExpired:
                print(f"{where}  FAILED: no end after {args.timeout:.0f} s: {shown}")
                return 1
            took = time.perf_counter() - start
            if out.returncode != 0:
                print(f"{where}  FAILED (exit {out.returncode}, {took:.1f} s): {shown}")
                print(out.stdout[-4000:], out.stderr[-4000:], sep="\n")
                return 1
            print(f"{where}  ok {took:6.1f} s  {shown}", flush=True)
        print(f"all {len(found)} commands of README.md checked in {time.perf_counter() - total:.0f} s")
        return 0
    finally:
        if args.keep:
            print(f"kept {folder}")
        else:
            shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
