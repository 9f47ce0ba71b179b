"""The slow extremes of issue 11 (a validation: ``pytest -m validation``; about 5.5
CPU-minutes, one case at a time): the cases ``tests/test_extremes.py`` leaves out for
their cost, held to the limits of ``docs/reference/limits.md``.

Each case runs in its own interpreter (a crash or a hang fails that case, not the run),
writes its result to a file and reports the growth of its peak resident memory during
the call (the import of granjam, numpy and pandas is not counted). The result is checked
independently of the package (every centre in the box, no overlap beyond ``CONTACT_TOL``,
every disk supported) and by ``Packing.check_deposited``; the memory against the limits
the page states: a few disks cost no memory for the box (under 50 MB, whatever the
height or the width), and a large scene at most 500 bytes per disk.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from scipy.spatial import cKDTree

import granjam

pytestmark = [pytest.mark.validation, pytest.mark.timeout(1800)]

CHILD = textwrap.dedent(
    """
    import json, resource, sys, time
    import numpy as np
    import granjam
    from granjam import Model

    def peak_mb():
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    {setup}
    before, start = peak_mb(), time.perf_counter()
    r = {call}
    seconds, extra_mb = time.perf_counter() - start, peak_mb() - before
    if isinstance(r, granjam.Packing):
        np.savez(sys.argv[1], positions=r.positions, supports=r.supports)
    else:
        np.savez(sys.argv[1], positions=np.asarray(r))
    print(json.dumps(dict(seconds=seconds, extra_mb=extra_mb)))
    """
)

PAPER = "p = granjam.deposit(granjam.random_initial(1500, 24.78, seed=1), 24.78)"

# name -> (setup, call, N, W, the cost docs/reference/limits.md quotes in s, or None).
# Case names in ASCII: they are the test ids (`-k`).
CASES = {
    # Heights: one disk dropped (fast kernel: one long lazy fall, issue 20; plain: one move
    # per δ). Before the long falls, 1e8 took 16 s and 1e9 184 s.
    "drop from 1e8, fast": ("", "granjam.deposit([[5, 1e8]], 10.0, Model(kernel='fast'))", 1, 10.0, None),
    "drop from 1e9, W = 1000 (F2, F9)": ("", "granjam.deposit([[5, 1e9]], 1000.0)", 1, 1000.0, None),
    "drop from 1e6, plain": ("", "granjam.deposit([[5, 1e6]], 10.0, Model(kernel='plain'))", 1, 10.0, None),
    # Widths: three disks in the widest box, and a heap against its right wall, where the
    # round-off of x is largest (the reason for the width cap).
    "three disks, W = 2^13": ("", "granjam.deposit([[2, 3], [8000, 7], [8000.3, 9]], 2.0**13)", 3, 8192.0, None),
    "heap of 1500 at x ~ 8180, W = 2^13": (
        "pos = granjam.random_initial(1500, 24.78, seed=1) + [8192 - 24.78, 0]",
        "granjam.deposit(pos, 8192.0)",
        1500,
        8192.0,
        None,
    ),
    # N at the paper's aspect.
    "N = 150 000, W = 2478, fast": (
        "pos = granjam.random_initial(150000, 2478.0, seed=1)",
        "granjam.deposit(pos, 2478.0)",
        150000,
        2478.0,
        16,
    ),
    "N = 15 000, W = 247.8, plain": (
        "pos = granjam.random_initial(15000, 247.8, seed=1)",
        "granjam.deposit(pos, 247.8, Model(kernel='plain'))",
        15000,
        247.8,
        13.7,
    ),
    # N = 2e4 in W = 100 (issue 11's benchmark size): a deposit and a tap of it.
    "N = 2e4, W = 100: deposit": (
        "pos = granjam.random_initial(20000, 100.0, seed=1)",
        "granjam.deposit(pos, 100.0)",
        20000,
        100.0,
        1.7,
    ),
    "N = 2e4, W = 100: tap at gamma = 1": (
        "p = granjam.deposit(granjam.random_initial(20000, 100.0, seed=1), 100.0)",
        "granjam.tap(p, gamma=1.0)",
        20000,
        100.0,
        1.7,
    ),
    # δ: 200 disks in W = 10, down to the finest steps the page quotes.
    "delta = 1e-5, fast": (
        "pos = granjam.random_initial(200, 10.0, seed=1)",
        "granjam.deposit(pos, 10.0, Model(delta=1e-5, kernel='fast'))",
        200,
        10.0,
        2.7,
    ),
    "delta = 1e-4, plain": (
        "pos = granjam.random_initial(200, 10.0, seed=1)",
        "granjam.deposit(pos, 10.0, Model(delta=1e-4, kernel='plain'))",
        200,
        10.0,
        2.1,
    ),
    # Strong taps: the deposit after the expansion falls from A times the heights.
    "tap at gamma = 30, paper box (F9)": (PAPER, "granjam.tap(p, gamma=30.0)", 1500, 24.78, 16),
    "tap at gamma = 100, N = 2000, W = 1000 (F2)": (
        "p = granjam.deposit(granjam.random_initial(2000, 1000.0, seed=1), 1000.0)",
        "granjam.tap(p, gamma=100.0)",
        2000,
        1000.0,
        13,
    ),
    # The placement near its highest packing (F8's call): not a deposit, a placement.
    "random_initial(200000, 10, packing=0.5)": (
        "",
        "granjam.random_initial(200000, 10.0, packing=0.5)",
        200000,
        10.0,
        6.9,
    ),
}


def run_child(setup: str, call: str, out: str, timeout: float) -> dict:
    code = CHILD.format(setup=setup, call=call)
    try:
        proc = subprocess.run([sys.executable, "-c", code, out], capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        pytest.fail(f"hung: no answer within {timeout} s")
    assert proc.returncode == 0, f"the interpreter died (code {proc.returncode}): {proc.stderr[-2000:]}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


def assert_inside_and_apart(pos: np.ndarray, n: int, width: float) -> None:
    """Every centre in the box, no two closer than 1 − CONTACT_TOL (a k-d tree: the
    pairwise distances of 2e5 disks do not fit in memory)."""
    assert pos.shape == (n, 2)
    assert np.all(np.isfinite(pos))
    assert np.all(pos[:, 0] >= 0.5) and np.all(pos[:, 0] <= width - 0.5)
    assert np.all(pos[:, 1] >= 0.5)
    close = cKDTree(pos).query_pairs(1.0 - 1e-9)
    assert not close, f"{len(close)} overlapping pairs, e.g. {sorted(close)[:3]}"


@pytest.mark.parametrize("name", list(CASES))
def test_slow_extreme_case_is_valid_within_the_memory_limit(name, tmp_path):
    setup, call, n, width, quoted = CASES[name]
    # Ten times the cost the page quotes, or 10 minutes: a hang, not a slow machine.
    out = run_child(setup, call, str(tmp_path / "result.npz"), timeout=max(600.0, 10 * (quoted or 0)))
    print(
        f"{name}: {out['seconds']:.3g} s (docs/reference/limits.md: {quoted} s), {out['extra_mb']:.1f} MB extra peak RSS"
    )
    with np.load(tmp_path / "result.npz") as f:
        arrays = dict(f)
    pos = arrays["positions"].reshape(-1, 2)
    assert_inside_and_apart(pos, n, width)
    if "supports" in arrays:
        sup = arrays["supports"]
        assert np.all(sup[:, 0] != granjam.NONE), "a disk without a support"
        granjam.Packing(pos, sup, width).check_deposited()
    if n == 1:
        # A disk dropped from any height lands exactly on the base, below where it fell.
        assert pos.tolist() == [[5.0, 0.5]]
    # docs/reference/limits.md: memory follows N, not the box: a few disks take no memory for a tall
    # or wide box (under 50 MB, against GB before issue 11), a large scene at most 500
    # bytes per disk (arrays in and out included).
    limit = 50.0 if n < 10_000 else 500e-6 * n
    assert out["extra_mb"] < limit, f"{out['extra_mb']:.1f} MB over the call (limit {limit:.0f} MB)"
