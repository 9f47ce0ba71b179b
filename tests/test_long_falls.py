"""Issue 20, items 4 and 5: a free fall of any length costs the fast kernel O(1), and
the plain kernel refuses, before any work, a scene it would take more than its budget
of sweeps to settle (``docs/reference/limits.md``).

Before, a lazy fall of the fast kernel was at most one diameter long: a disk dropped
from y = 1e9 took 184-373 s, and a tap at Gamma = 1e3 of 200 disks was still running
after 90 s. The bounds below are CPU times far above what the calls take now (a few ms)
and far below what they took then, so load cannot make them flaky.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

import granjam
from granjam import Model, _core

# rust/kernel/fast.rs: LONG_FALL_ABOVE; rust/kernel/mod.rs: PLAIN_SWEEP_BUDGET.
LONG_FALL_ABOVE = 1024.0
PLAIN_SWEEP_BUDGET = 1e9


def cpu(f):
    t = time.process_time()
    out = f()
    return out, time.process_time() - t


@pytest.mark.timeout(60)
@pytest.mark.parametrize("height", [1e9, 1e12])
def test_a_disk_dropped_from_far_up_deposits_at_once(height):
    (p, info), seconds = cpu(lambda: granjam.deposit([[5.0, height]], 10.0, stats=True))
    assert p.positions[0, 0] == 5.0 and abs(p.positions[0, 1] - 0.5) <= 1e-12
    assert info["long_falls"] == 1 and info["moves"] < 10, info
    assert seconds < 5.0, f"{seconds:.2f} CPU-s"


@pytest.mark.timeout(60)
@pytest.mark.parametrize("gamma", [1e3, 1e6])
def test_a_tap_at_a_huge_gamma_finishes(gamma):
    base = granjam.deposit(granjam.random_initial(200, 10.0, seed=1), 10.0)
    p, seconds = cpu(lambda: granjam.tap(base, gamma=gamma, seed=2))
    p.check_deposited()
    assert len(p) == 200 and p.positions[:, 1].max() < 40.0
    assert seconds < 5.0, f"{seconds:.2f} CPU-s"


def test_the_plain_kernel_refuses_a_fall_beyond_its_budget_before_any_work():
    plain = Model(kernel="plain")
    t = time.process_time()
    # (1e9 - 0.5) / 0.0062 = 1.61e11 sweeps: days of work.
    with pytest.raises(ValueError, match=r"kernel='plain' would take about 1\.61e11 sweeps.*budget of 1e9 sweeps"):
        granjam.deposit([[5.0, 1e9]], 10.0, plain)
    # A tap whose expansion takes the pile that high: refused before the Monte Carlo loops.
    base = granjam.deposit(granjam.random_initial(200, 10.0, seed=1), 10.0)
    with pytest.raises(ValueError, match=r"kernel='plain' would take about .* sweeps"):
        granjam.tap(base, gamma=1e3, model=plain)
    assert time.process_time() - t < 2.0
    # The estimate is the height over the step: a larger step is refused just above the
    # budget, and a drop well inside it is taken.
    with pytest.raises(ValueError, match=r"about 1\.00e9 sweeps"):
        granjam.deposit([[5.0, 0.5 + PLAIN_SWEEP_BUDGET * 2.0 * 1.001]], 10.0, Model(kernel="plain", delta=2.0))
    p = granjam.deposit([[5.0, 0.5 + 1e5 * 0.5]], 10.0, Model(kernel="plain", delta=0.5))
    assert p.positions.tolist() == [[5.0, 0.5]]


def fast_stats(positions, width, model, seed):
    _, _, info = _core.deposit(
        np.asarray(positions, dtype=float), granjam.Scene(width).to_dict(), model.to_dict(), seed, None
    )
    return info


def test_ordinary_packings_never_take_the_long_path():
    # The golden scenes (tests/test_golden.py) and the paper's box (N = 1500, W = 24.78)
    # up to Gamma = 3, twice its strongest tap: every disk stays below LONG_FALL_ABOVE, so the fast kernel
    # runs exactly the code it ran before the long falls (the golden hashes hold it to
    # that, bit for bit), and no long fall starts.
    scenes = [(granjam.random_initial(200, 10.0, seed=11), 10.0, Model(delta=0.02), [0.447, 0.7, 1.0])]
    scenes.append((granjam.random_initial(1500, 24.78, seed=1), 24.78, Model(), [0.173, 0.447, 1.0, 1.414, 2.0, 3.0]))
    for positions, width, model, gammas in scenes:
        assert positions[:, 1].max() < LONG_FALL_ABOVE
        info = fast_stats(positions, width, model, 1)
        assert info["long_falls"] == 0 and info["lazy_falls"] > 0, info
        p = granjam.deposit(positions, width, model, seed=1)
        for g in gammas:
            # The highest centre after the expansion (scale_from = 0) bounds every fall.
            assert (1 + g * g) * p.positions[:, 1].max() < LONG_FALL_ABOVE
            _, _, info = _core.tap(p.positions, p.scene.to_dict(), 1 + g * g, model.to_dict(), 5)
            assert info["long_falls"] == 0 and info["lazy_falls"] > 0, (g, info)
