"""Issue 11: never crash, hang or mislead at the extremes (the Rust core's part).

Every reproducer of failures F1-F4, F7 (which aborted the interpreter, hung, or passed an
input outside the box through) runs in its own interpreter with a timeout, so a
regression fails one test instead of killing the run; the result is checked independently
of the package's own checks. The Ctrl-C tests (F8, F9) send SIGINT to an interpreter
running a long call and expect KeyboardInterrupt within a second of its CPU time.

The limits these tests hold the core to are in ``docs/reference/limits.md``. The slow cases (a disk
dropped from 1e9, N = 2e4, the full placements) are the validation
``tests/test_extremes_slow.py`` (``pytest -m validation``), not here: this file runs in
about 30 s.
"""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
from processes import cpu_seconds

import granjam

# Runs first in every child: reports the outcome of one call as a JSON line, with the
# growth of the peak resident memory during the call.
PRELUDE = textwrap.dedent(
    """
    import json, resource, sys
    import numpy as np
    import granjam

    def peak_mb():
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    def outcome(f):
        before = peak_mb()
        try:
            r = f()
        except Exception as e:
            out = dict(error=type(e).__name__, message=str(e))
        else:
            out = dict(error=None)
            if isinstance(r, granjam.Packing):
                out.update(positions=r.positions.tolist(), supports=r.supports.tolist(), width=r.width)
            elif isinstance(r, np.ndarray):
                out.update(positions=r.tolist())
        out["extra_mb"] = peak_mb() - before
        print(json.dumps(out), flush=True)
    """
)

TIMEOUT = 30.0


def run_child(body: str, timeout: float = TIMEOUT) -> dict:
    """Runs ``body`` after PRELUDE in a fresh interpreter; the JSON line it printed."""
    try:
        proc = subprocess.run(
            [sys.executable, "-c", PRELUDE + textwrap.dedent(body)], capture_output=True, text=True, timeout=timeout
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"hung: no answer within {timeout} s")
    assert proc.returncode == 0, f"the interpreter died (code {proc.returncode}): {proc.stderr[-2000:]}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


def assert_valid(out: dict, n: int, width: float) -> np.ndarray:
    """Checks a deposited result independently of the package: every centre inside the
    box exactly, no two closer than 1 - 1e-9, every disk with a support. Returns the
    centres."""
    assert out["error"] is None, out
    pos = np.array(out["positions"], dtype=float).reshape(-1, 2)
    assert pos.shape == (n, 2)
    assert np.all(np.isfinite(pos))
    assert np.all(pos[:, 0] >= 0.5) and np.all(pos[:, 0] <= width - 0.5), pos
    assert np.all(pos[:, 1] >= 0.5), pos
    if n > 1:
        d = np.hypot(*(pos[:, None, :] - pos[None, :, :]).transpose(2, 0, 1))
        d[np.diag_indices(n)] = np.inf
        assert d.min() >= 1.0 - 1e-9, d.min()
    if "supports" in out:
        sup = np.array(out["supports"]).reshape(-1, 2)
        assert np.all(sup[:, 0] != -1), sup
    return pos


def assert_refused(out: dict, *words: str) -> None:
    """A ValueError whose message names every one of ``words``."""
    assert out["error"] == "ValueError", out
    for w in words:
        assert w in out["message"], (w, out["message"])


# --- Memory at a tiny δ (F1: the fast kernel's wake queue took 24/δ bytes whatever N).


def test_a_delta_below_the_zero_move_is_refused():
    out = run_child("outcome(lambda: granjam.deposit(np.array([[5.0, 1.5]]), 10.0, granjam.Model(delta=1e-13)))")
    assert_refused(out, "1e-13", "ZERO_MOVE")


@pytest.mark.parametrize("delta", [1e-9, 1e-12])
def test_a_tiny_delta_costs_the_fast_kernel_no_memory(delta):
    # At 1e-9 the wake queue alone was 24 GB; at 1e-12, 24 TB.
    out = run_child(
        f"outcome(lambda: granjam.deposit(np.array([[5.0, 1.5], [2.0, 3.0]]), 10.0, granjam.Model(delta={delta}, kernel='fast'), stats=False))"
    )
    pos = assert_valid(out, 2, 10.0)
    assert np.all(np.abs(pos[:, 1] - 0.5) <= 1e-12)
    assert out["extra_mb"] < 50, out["extra_mb"]


# --- Memory of a wide or tall box (F2: the dense cell grid took width x height cells).


@pytest.mark.parametrize(
    "call",
    [
        "granjam.deposit([[1, 0.5], [3, 2]], 1e12)",
        "granjam.random_initial(2, 1e12)",
        "granjam.Packing([[1, 0.5]], [[granjam.BASE, granjam.NONE]], 1e12)",
        "granjam.deposit([[1, 0.5]], 8192.5)",
    ],
    ids=["deposit", "random_initial", "Packing", "just-over-the-cap"],
)
def test_a_width_beyond_the_cap_is_refused(call):
    assert_refused(run_child(f"outcome(lambda: {call})"), "width", "8192")


def test_a_delta_rounded_away_at_the_disks_height_is_refused():
    # At y = 1e14 the float64 spacing is 0.0156: delta = 0.0062 cannot move the disk.
    assert_refused(run_child("outcome(lambda: granjam.deposit([[5, 1e14]], 10.0))"), "delta", "1e14")


@pytest.mark.parametrize("kernel, height", [("fast", 1e6), ("plain", 3e4)])
def test_a_tall_drop_costs_memory_for_the_disk_not_the_box(kernel, height):
    # One disk at y = 1e6 in W = 10 took 330 MB (peak RSS of the whole interpreter:
    # 337 MB before, 73 MB after, of which 72 MB is the import).
    out = run_child(
        f"outcome(lambda: granjam.deposit(np.array([[5.0, {height}]]), 10.0, granjam.Model(kernel='{kernel}')))"
    )
    pos = assert_valid(out, 1, 10.0)
    assert pos.tolist() == [[5.0, 0.5]]
    assert out["extra_mb"] < 50, out["extra_mb"]


def test_a_wide_box_costs_memory_for_the_disks_not_the_box():
    w = 8192.0
    out = run_child(
        f"outcome(lambda: granjam.deposit(np.array([[5.0, 3.0], [{w} - 3.0, 7.0], [{w} - 2.7, 9.0]]), {w}))"
    )
    assert_valid(out, 3, w)
    assert out["extra_mb"] < 50, out["extra_mb"]


def test_a_strong_tap_in_a_wide_box_costs_memory_for_the_disks():
    # Gamma = 100 in W = 1000: the expanded pile is 1e4 high; the dense grid took 2.3 GB
    # for N = 2000 (76 MB now), 780 MB in the case.
    out = run_child(
        """
        p = granjam.deposit(granjam.random_initial(100, 1000.0, seed=1), 1000.0)
        outcome(lambda: granjam.tap(p, gamma=100.0, seed=2))
        """
    )
    assert_valid(out, 100, 1000.0)
    assert out["extra_mb"] < 50, out["extra_mb"]


# --- A huge n (F3: random_initial aborted on allocation). -------------------------


def test_a_huge_n_is_refused_before_allocating():
    out = run_child("outcome(lambda: granjam.random_initial(300_000_000, 10.0))")
    assert_refused(out, "300000000", "16777216")
    assert out["extra_mb"] < 50


# --- A δ below the zero move (F4: it hung the plain kernel). ----------------------


def test_the_plain_kernel_refuses_a_delta_below_the_zero_move():
    out = run_child(
        "outcome(lambda: granjam.deposit(np.array([[5.0, 1.5]]), 10.0, granjam.Model(delta=1e-13, kernel='plain')))"
    )
    assert_refused(out, "1e-13", "ZERO_MOVE")


def test_a_tap_refuses_a_delta_too_fine_for_the_expanded_heights():
    # A disk at 1e3 tapped at A = 1e4 goes to 1e7 (float64 spacing 1.9e-9): refused
    # before the Monte Carlo loops (the most a model allows, 100 000 of them).
    out = run_child(
        """
        p = granjam.Packing([[5.0, 1000.0]], [[granjam.NONE, granjam.NONE]], 10.0)
        outcome(lambda: granjam.tap(p, amplitude=1e4, model=granjam.Model(delta=5e-10, mc_loops=granjam.model.MAX_MC_LOOPS)))
        """
    )
    assert_refused(out, "delta = 5e-10", "1e7")


# --- Centres outside the box by less than the contact tolerance (F7). -------------


@pytest.mark.parametrize(
    "centre, expected",
    [((9.5 + 5e-10, 3.0), (9.5, 0.5)), ((5.0, 0.5 - 5e-10), (5.0, 0.5)), ((0.5 - 5e-10, 0.5 - 5e-10), (0.5, 0.5))],
    ids=["right-wall", "base", "corner"],
)
def test_centres_at_the_tolerance_edge_are_clamped_into_the_box(centre, expected):
    out = run_child(f"outcome(lambda: granjam.deposit(np.array([{list(centre)}]), 10.0))")
    pos = assert_valid(out, 1, 10.0)
    assert tuple(pos[0]) == expected


def test_a_packing_at_the_tolerance_edge_taps_into_the_box():
    out = run_child(
        """
        p = granjam.Packing([[9.5 + 5e-10, 0.5], [8.5, 0.5 - 5e-10]], [[granjam.BASE, granjam.NONE]] * 2, 10.0)
        p.check_deposited()
        outcome(lambda: granjam.tap(p, gamma=0.5, seed=1))
        """
    )
    assert_valid(out, 2, 10.0)


@pytest.mark.parametrize("centre", [(9.5 + 5e-9, 3.0), (5.0, 0.5 - 5e-9), (0.5 - 5e-9, 3.0)])
def test_centres_beyond_the_tolerance_are_refused(centre):
    assert_refused(run_child(f"outcome(lambda: granjam.deposit(np.array([{list(centre)}]), 10.0))"), "outside the box")


# --- The ranges users push, at small N: each case gives a valid deposit. -----------


def test_ranges_of_width_delta_and_n_give_valid_deposits():
    out = run_child(
        """
        rows = []
        for width in [1.0, 1.0 + 1e-7, 1.5, 1000.0]:
            for n in [0, 1, 2, 12]:
                pos = granjam.random_initial(n, width, seed=3, packing=0.2)
                for delta in [1e-5, 0.0062, 5.0]:
                    for kernel in ["fast", "plain"]:
                        if delta == 1e-5 and kernel == "plain" and n > 2:
                            continue  # 1e5 moves per diameter: seconds, kept for the slow script
                        p = granjam.deposit(pos, width, granjam.Model(delta=delta, kernel=kernel), seed=1)
                        p.check_deposited()
                        rows.append(dict(width=width, n=n, delta=delta, kernel=kernel, positions=p.positions.tolist(),
                                         supports=p.supports.tolist()))
        print(json.dumps(rows))
        """,
        timeout=60,
    )
    assert len(out) > 80
    for row in out:
        assert_valid(dict(row, error=None), row["n"], row["width"])


# --- Ctrl-C answered within a second of work by every long call (F8, F9). ---------

INTERRUPTED_CHILD = textwrap.dedent(
    """
    import os, time
    import numpy as np
    import granjam
    {setup}
    print("ready", flush=True)
    try:
        {call}
    except KeyboardInterrupt:
        print("interrupted", time.process_time(), flush=True)
    else:
        print("finished", flush=True)
    """
)


def readline_within(proc: subprocess.Popen, timeout: float) -> str:
    ready, _, _ = select.select([proc.stdout], [], [], timeout)
    return proc.stdout.readline().strip() if ready else ""


def vm_hwm_mb(pid: int) -> float | None:
    """Peak resident memory of a running process, from /proc (None off Linux)."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        return None
    return None


LONG_CALLS = {
    # F8: 25 s of placement attempts, which ignored the interrupt and lost the Ctrl-C.
    "random_initial": ("", "granjam.random_initial(200000, 10.0, packing=0.5)"),
    # F9: a deposit that is mostly lazy wakes (2e7 of them, and 2e6 moves, 7 s): 20 000
    # lone disks in rows below LONG_FALL_ABOVE, each falling lazily a diameter at a time.
    # (A lone disk from 1e9, the case of F9, is now one long lazy fall: a millisecond.)
    "deposit": (
        "x = np.arange(4000) * 2 + 1.0; pos = np.concatenate([np.column_stack([x, np.full(4000, 1000.0 - 3 * k)]) for k in range(5)])",
        "granjam.deposit(pos, 8001.0)",
    ),
    # F9: a tap of the paper's box at a fine step (its rolls cost 1/δ), about 6 s. (The
    # strong tap at Γ = 30 this was, 17 s, is 0.3 s since the long lazy falls.)
    "tap": (
        "p = granjam.deposit(granjam.random_initial(1500, 24.78, seed=1), 24.78)",
        "granjam.tap(p, gamma=1.0, model=granjam.Model(delta=1e-4))",
    ),
    "steady_state": (
        "",
        "granjam.steady_state(1.0, n=1500, width=24.78, equilibration_taps=100000, production_taps=10, save_every=10, threads=1, progress=False)",
    ),
    "discharges": (
        "p = granjam.deposit(granjam.random_initial(100, 10.0, seed=1), 10.0)",
        "granjam.discharges([p] * 4, [3.0], model=granjam.Model(delta=1e-5, kernel='plain'), threads=1)",
    ),
    # A sequence of avalanches (issue 32): discharges, refills and taps in the core, the
    # loop between them in Python; each must answer, and so must the loop.
    "flow": (
        "p = granjam.deposit(granjam.random_initial(200, 8.0, seed=1), 8.0)",
        "granjam.flow(p, 3.0, unjam='tap', avalanches=10**6, model=granjam.Model(delta=0.02))",
    ),
}


@pytest.mark.skipif(os.name != "posix", reason="sends SIGINT")
@pytest.mark.parametrize("name", list(LONG_CALLS))
def test_ctrl_c_is_answered_within_a_second(name):
    setup, call = LONG_CALLS[name]
    code = INTERRUPTED_CHILD.format(setup=setup, call=call)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert readline_within(proc, TIMEOUT) == "ready", proc.stderr.read() if proc.poll() is not None else ""
        # Well into the call: half a second of the child's own CPU time after "ready" (the
        # call is all it does then), which a loaded machine cannot cut short as it can a
        # sleep. Off Linux, a sleep.
        ready = cpu_seconds(proc.pid)
        if ready is None:
            time.sleep(0.7)
        else:
            deadline = time.monotonic() + TIMEOUT
            while (cpu_seconds(proc.pid) or 0.0) - ready < 0.5:
                assert proc.poll() is None and time.monotonic() < deadline, "the call ended or stalled"
                time.sleep(0.01)
        assert proc.poll() is None
        peak = vm_hwm_mb(proc.pid)
        cpu_sent, sent = cpu_seconds(proc.pid), time.monotonic()
        proc.send_signal(signal.SIGINT)
        line = readline_within(proc, TIMEOUT)  # a bound on a hang only
        wall = time.monotonic() - sent
        assert line.startswith("interrupted"), (line, proc.stderr.read() if proc.poll() is not None else "")
        # The latency in the child's CPU time (the work it did before answering): what
        # the core controls, and what load does not stretch. No bound on the wall time: a
        # few seconds of it were a race on a loaded machine (off Linux, where the child's
        # CPU time is not read, the wall time stands in).
        latency = float(line.split()[1]) - cpu_sent if cpu_sent is not None else wall
        print(f"{name}: KeyboardInterrupt {latency * 1000:.0f} ms of CPU, {wall * 1000:.0f} ms wall after SIGINT")
        assert latency < 1.0, f"KeyboardInterrupt {latency:.2f} CPU-s after SIGINT"
        if peak is not None:
            assert peak < 300, f"{peak:.0f} MB resident while running"
        assert proc.wait(timeout=10.0) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()  # unclosed pipes are a ResourceWarning, an error in this suite
        proc.stderr.close()


# --- mc_loops beyond its range: a ValueError naming it, not an OverflowError (F5). --


@pytest.mark.parametrize("loops", [2**32, 10**6, -1])
def test_mc_loops_out_of_range_is_a_value_error(loops):
    with pytest.raises(ValueError, match="mc_loops must be in"):
        granjam.Model(mc_loops=loops)


# --- φ that cannot be measured is reported, not silently NaN (F6). ----------------


def test_a_steady_state_in_a_box_too_small_for_phi_warns():
    with pytest.warns(RuntimeWarning, match="phi could not be measured"):
        ens = granjam.steady_state(
            1.0, n=10, width=5.0, equilibration_taps=2, production_taps=4, save_every=2, model=granjam.Model(delta=0.05)
        )
    assert ens.series["phi"].isna().all()
