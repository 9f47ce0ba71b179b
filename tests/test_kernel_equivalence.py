"""The fast kernel is the plain kernel's physics at the paper's scale (a validation:
``pytest -m validation``; about 11 CPU-minutes).

Steady states of N = 1500 in the paper's box at δ = 0.0062 and Γ = 1.0, four chains per
kernel (30 equilibration + 100 production taps, a packing every 2 taps: 200 packings),
one discharge per packing at D = 2.5. The measures of ``docs/notebook/performance.md`` ("Is the
fast kernel the same physics?") must agree within three standard errors, the errors
taken from block means of 5 successive packings of a chain (successive packings are
correlated), and those errors must be small enough for the agreement to mean something.
``tests/test_fast_kernel.py`` is the same comparison at N = 150 on every run;
Γ ≤ 0.447, where chains are correlated over hundreds of taps, needs core-hours
(``docs/notebook/performance.md``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import granjam
from granjam import Model

# The limit only catches a hang: the module takes about 11 CPU-minutes (its fixture, in the
# first test), 25 min of wall time measured on the 2-core machine under a load of about 8.
pytestmark = [pytest.mark.validation, pytest.mark.timeout(3600)]

GAMMA = 1.0
APERTURE = 2.5
PROTOCOL = dict(n=1500, width=24.78, equilibration_taps=30, production_taps=100, save_every=2, replicas=4, seed=2026)
BLOCK = 5
# The resolution the comparison must have, about three times the standard errors of the
# 200-packing comparison at Γ = 1.0 in docs/notebook/performance.md (0.0003 in φ, 0.0005 in arches
# per particle, 0.002 in the mean arch size, 2 in ⟨s⟩): a wider error would let a real
# difference pass as agreement.
MAX_SEM = {"phi": 0.001, "arches_per_particle": 0.0015, "mean_arch_size": 0.006, "s": 5.0}


def z_score(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """(b − a) in units of its standard error, and that error (block means in, so
    the means' errors are those of near-independent values)."""
    sem = float(np.hypot(a.std(ddof=1) / np.sqrt(len(a)), b.std(ddof=1) / np.sqrt(len(b))))
    return float((b.mean() - a.mean()) / sem), sem


@pytest.fixture(scope="module")
def runs() -> dict[str, tuple[granjam.Ensemble, pd.DataFrame]]:
    """Per kernel, the ensemble and one row per saved packing (its series values and
    the avalanche size of its discharge under the same kernel)."""
    out = {}
    for kernel in ("plain", "fast"):
        model = Model(kernel=kernel)
        ens = granjam.steady_state(GAMMA, **PROTOCOL, model=model)
        rows = ens.saved.merge(ens.series, on=["replica", "tap"], how="left")
        rows["s"] = granjam.discharges(ens.packings, [APERTURE], model=model, seed=PROTOCOL["seed"])["s"].to_numpy()
        out[kernel] = (ens, rows)
    return out


@pytest.mark.parametrize("measure", list(MAX_SEM))
def test_the_kernels_agree_within_three_standard_errors(runs, measure):
    plain, fast = (granjam.block_means(runs[k][1], measure, BLOCK) for k in ("plain", "fast"))
    assert len(plain) == len(fast) == PROTOCOL["replicas"] * 50 // BLOCK
    z, sem = z_score(plain, fast)
    print(f"{measure}: plain {plain.mean():.5g}, fast {fast.mean():.5g}, difference {z:+.2f} σ (σ = {sem:.2g})")
    assert sem < MAX_SEM[measure], f"{measure}: σ = {sem:.2g}, too coarse to compare the kernels"
    assert abs(z) < 3.0, f"{measure}: fast − plain = {z:+.1f} standard errors"


def test_the_same_packings_discharge_alike_under_both_kernels(runs):
    # The discharge alone, paired: the fast kernel's packings discharged by each kernel
    # with the same seed; the difference of the avalanche sizes, packing by packing.
    ens, rows = runs["fast"]
    plain = granjam.discharges(ens.packings, [APERTURE], model=Model(kernel="plain"), seed=PROTOCOL["seed"])
    pairs = rows[["replica", "tap"]].assign(d=rows["s"].to_numpy() - plain["s"].to_numpy())
    d = granjam.block_means(pairs, "d", BLOCK)
    sem = d.std(ddof=1) / np.sqrt(len(d))
    print(f"paired ⟨s_fast − s_plain⟩ = {d.mean():+.2f} ± {sem:.2f}")
    assert sem < MAX_SEM["s"]
    assert abs(d.mean()) < 3.0 * sem, f"paired difference {d.mean():+.1f} ± {sem:.1f}"


def test_every_packing_of_both_kernels_is_a_valid_deposit(runs):
    for kernel in ("plain", "fast"):
        for p in runs[kernel][0].packings:
            p.check_deposited()
