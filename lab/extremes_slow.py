"""The slow extremes of issue 11, and the cost measurements of docs/reference/limits.md.

Each case runs in its own interpreter (a crash fails that case, not the script) with a
timeout, and reports its wall time and the growth of its peak resident memory during
the call (the import of granjam, numpy and pandas is about 72 MB and is not counted).
Results are checked with ``check_deposited``. Prints a Markdown table, one row per case:
an exception that granjam raises on purpose (a ValueError for a refused input, say) is
the case's outcome, but a TypeError is a wrong call, a bug of this script (a keyword
granjam no longer has): the script stops with exit status 1 and prints no row for it.

    python lab/extremes_slow.py            # everything, about 10 minutes
    python lab/extremes_slow.py drop tap   # the cases whose name contains a word
    python lab/extremes_slow.py --list     # the cases' names and calls, nothing run
    python lab/extremes_slow.py --check    # bind every call to granjam's signatures, nothing run

Not part of CI: ``tests/test_extremes.py`` runs the fast cases (``tests/test_lab.py``
runs ``--check``).
"""

from __future__ import annotations

import argparse
import ast
import inspect
import json
import subprocess
import sys
import textwrap

PRELUDE = textwrap.dedent(
    """
    import json, resource, sys, time
    import numpy as np
    import granjam

    def peak_mb():
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    def call_error(e):
        # A wrong call, not an outcome: reported apart, so that it cannot become a row.
        print(json.dumps(dict(call_error=f"{type(e).__name__}: {e}")))
        sys.exit(3)

    def measure(f):
        before, t = peak_mb(), time.perf_counter()
        try:
            r = f()
            out = "valid"
            if isinstance(r, granjam.Packing):
                r.check_deposited()
            elif isinstance(r, tuple):
                r[0].check_deposited()
                out = f"valid, {r[1]['moves']} moves, {r[1]['lazy_falls']} lazy fall steps"
        except TypeError as e:
            call_error(e)
        except Exception as e:
            out = f"{type(e).__name__}: {e}"
        print(json.dumps(dict(seconds=time.perf_counter() - t, extra_mb=peak_mb() - before, outcome=out)))
    """
)

PAPER = "p = granjam.deposit(granjam.random_initial(1500, 24.78, seed=1), 24.78)"

# name -> (setup, call)
CASES = {
    # Heights: one disk dropped in W = 10 (fast kernel: one lazy fall per diameter; plain:
    # one move per delta).
    "drop 1e3 fast": ("", "granjam.deposit([[5, 1e3]], 10.0, model=granjam.Model(kernel='fast'), stats=True)"),
    "drop 1e6 fast": ("", "granjam.deposit([[5, 1e6]], 10.0, model=granjam.Model(kernel='fast'), stats=True)"),
    "drop 1e8 fast": ("", "granjam.deposit([[5, 1e8]], 10.0, model=granjam.Model(kernel='fast'), stats=True)"),
    "drop 1e9 fast, W = 1000 (F2)": ("", "granjam.deposit([[5, 1e9]], 1000.0, stats=True)"),
    "drop 1e3 plain": ("", "granjam.deposit([[5, 1e3]], 10.0, model=granjam.Model(kernel='plain'), stats=True)"),
    "drop 1e6 plain": ("", "granjam.deposit([[5, 1e6]], 10.0, model=granjam.Model(kernel='plain'), stats=True)"),
    # Widths: three disks in boxes from 10 to the cap.
    "wide W = 10": ("", "granjam.deposit([[2, 3], [5, 7], [5.3, 9]], 10.0, stats=True)"),
    "wide W = 1e3": ("", "granjam.deposit([[2, 3], [500, 7], [500.3, 9]], 1e3, stats=True)"),
    "wide W = 2^13": ("", "granjam.deposit([[2, 3], [8000, 7], [8000.3, 9]], 2.0**13, stats=True)"),
    # A heap against the right wall of the widest box, open on the left (MAX_WIDTH is the
    # round-off limit of x).
    "heap of 1500 at x ~ 8180, W = 2^13, fast": (
        "pos = granjam.random_initial(1500, 24.78, seed=1) + [8192 - 24.78, 0]",
        "granjam.deposit(pos, 8192.0, stats=True)",
    ),
    # N at the paper's aspect (height of the placement ~136 d): cost per disk.
    "N = 1500, W = 24.78 fast": (
        "pos = granjam.random_initial(1500, 24.78, seed=1)",
        "granjam.deposit(pos, 24.78, stats=True)",
    ),
    "N = 15000, W = 247.8 fast": (
        "pos = granjam.random_initial(15000, 247.8, seed=1)",
        "granjam.deposit(pos, 247.8, stats=True)",
    ),
    "N = 150000, W = 2478 fast": (
        "pos = granjam.random_initial(150000, 2478.0, seed=1)",
        "granjam.deposit(pos, 2478.0, stats=True)",
    ),
    "N = 1500, W = 24.78 plain": (
        "pos = granjam.random_initial(1500, 24.78, seed=1)",
        "granjam.deposit(pos, 24.78, model=granjam.Model(kernel='plain'), stats=True)",
    ),
    "N = 15000, W = 247.8 plain": (
        "pos = granjam.random_initial(15000, 247.8, seed=1)",
        "granjam.deposit(pos, 247.8, model=granjam.Model(kernel='plain'), stats=True)",
    ),
    # N = 2e4 (issue 11's benchmark size), W = 100.
    "N = 2e4, W = 100: random_initial": ("", "granjam.random_initial(20000, 100.0, seed=1)"),
    "N = 2e4, W = 100: deposit fast": (
        "pos = granjam.random_initial(20000, 100.0, seed=1)",
        "granjam.deposit(pos, 100.0, stats=True)",
    ),
    "N = 2e4, W = 100: tap fast, gamma 1": (
        "p = granjam.deposit(granjam.random_initial(20000, 100.0, seed=1), 100.0)",
        "granjam.tap(p, gamma=1.0)",
    ),
    # delta: 200 disks in W = 10.
    **{
        f"delta = {d} {k}": (
            "pos = granjam.random_initial(200, 10.0, seed=1)",
            f"granjam.deposit(pos, 10.0, model=granjam.Model(delta={d}, kernel='{k}'), stats=True)",
        )
        for d in ["1e-5", "1e-4", "1e-3", "0.0062", "0.1", "1.0", "5.0"]
        for k in ["fast", "plain"]
        if not (d == "1e-5" and k == "plain")
    },
    # Strong taps.
    "tap gamma = 30, paper box (F9)": (PAPER, "granjam.tap(p, gamma=30.0)"),
    "tap gamma = 100, N = 2000, W = 1000 (F2)": (
        "p = granjam.deposit(granjam.random_initial(2000, 1000.0, seed=1), 1000.0)",
        "granjam.tap(p, gamma=100.0)",
    ),
    # The placement near its highest packing (F8's call).
    "random_initial(200000, 10, packing=0.5)": ("", "granjam.random_initial(200000, 10.0, packing=0.5)"),
}


class CallError(Exception):
    """A case's code calls granjam wrongly (a TypeError: a removed keyword, say)."""


def run(name: str, setup: str, call: str, timeout: float = 1800.0) -> dict:
    """Run one case in a fresh interpreter: its seconds, extra peak MB and outcome.

    Raises
    ------
    CallError
        If the setup or the call raises a TypeError.
    """
    guarded = textwrap.indent(setup or "pass", "    ")
    code = PRELUDE + f"try:\n{guarded}\nexcept TypeError as e:\n    call_error(e)\nmeasure(lambda: {call})\n"
    try:
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return dict(seconds=timeout, extra_mb=float("nan"), outcome="TIMEOUT")
    last = proc.stdout.strip().splitlines()[-1:] or [""]
    if proc.returncode == 3 and last[0].startswith("{"):
        raise CallError(f"{name}: {json.loads(last[0])['call_error']}")
    if proc.returncode != 0:
        return dict(
            seconds=float("nan"), extra_mb=float("nan"), outcome=f"DIED ({proc.returncode}): {proc.stderr[-300:]}"
        )
    return json.loads(last[0])


def check_calls(cases: dict[str, tuple[str, str]]) -> list[str]:
    """Bind the arguments of every ``granjam.NAME(...)`` call of every case to NAME's
    signature, without running anything: the problems found, as ``case: message``."""
    import granjam

    problems = []
    for name, (setup, call) in cases.items():
        for node in ast.walk(ast.parse(setup + "\n" + call)):
            if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)):
                continue
            owner = node.func.value
            if not (isinstance(owner, ast.Name) and owner.id == "granjam"):
                continue
            target = getattr(granjam, node.func.attr, None)
            if target is None:
                problems.append(f"{name}: granjam has no {node.func.attr}")
                continue
            try:
                inspect.signature(target).bind(*node.args, **{k.arg: k.value for k in node.keywords if k.arg})
            except TypeError as e:
                problems.append(f"{name}: granjam.{node.func.attr}: {e}")
    return problems


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("words", nargs="*", help="run only the cases whose name contains one of these words")
    ap.add_argument("--timeout", type=float, default=1800.0, help="seconds per case (default 1800)")
    ap.add_argument("--list", action="store_true", help="print the cases' names and calls; run nothing")
    ap.add_argument("--check", action="store_true", help="bind every call to granjam's signatures; run nothing")
    args = ap.parse_args(argv)
    cases = {n: c for n, c in CASES.items() if not args.words or any(w in n for w in args.words)}
    if args.list:
        for name, (setup, call) in cases.items():
            print(f"{name}: {setup + '; ' if setup else ''}{call}")
        return
    if args.check:
        problems = check_calls(cases)
        for p in problems:
            print(p, file=sys.stderr)
        print(f"{len(cases)} cases, {len(problems)} wrong calls")
        sys.exit(1 if problems else 0)
    print("| case | time (s) | extra peak RSS (MB) | outcome |")
    print("|---|---|---|---|")
    for name, (setup, call) in cases.items():
        try:
            r = run(name, setup, call, args.timeout)
        except CallError as e:
            sys.exit(f"extremes_slow: a wrong call, not a result: {e}")
        print(f"| {name} | {r['seconds']:.3g} | {r['extra_mb']:.1f} | {r['outcome']} |", flush=True)


if __name__ == "__main__":
    main()
