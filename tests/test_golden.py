"""The Model refactor changed nothing: with the default rules, deposits, taps, steady
states and discharges for fixed seeds reproduce, bit for bit, the hashes recorded on
commit e6c568a before it (``lab/archive/record_golden_e6c568a.py`` wrote
``tests/data/golden_e6c568a.json`` with the old keyword API; these are the same calls
through ``model=``).

Later files record the cases a change moved by design, and only those; each case is
checked against the newest file that has it (``FILES``, oldest first), every other case
still against e6c568a. ``golden_streams.json`` (``tools/record_golden_streams.py``):
discharges draw the stream of their identity, not of their place in a list (issue 21),
which moved the discharge cases; the old scheme, kept for the studies recorded with it,
still reproduces their e6c568a values (``test_the_by_index_streams_are_those_of_e6c568a``).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

import granjam
from granjam import Model

DATA = Path(__file__).parent / "data"
FILES = ["golden_e6c568a.json", "golden_streams.json"]
"""The golden files, oldest first; a later file overrides the cases it records."""


def read_golden(name: str) -> dict[str, str]:
    """The hashes of one golden file (keys starting with ``_`` say how it was made)."""
    return {k: v for k, v in json.loads((DATA / name).read_text()).items() if not k.startswith("_")}


GOLDEN = {case: value for name in FILES if (DATA / name).exists() for case, value in read_golden(name).items()}
E6C568A = read_golden(FILES[0])


def digest(*arrays) -> str:
    m = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        m.update(str(a.dtype).encode())
        m.update(str(a.shape).encode())
        m.update(a.tobytes())
    return m.hexdigest()[:16]


def of_packing(p) -> str:
    return digest(p.positions, p.supports)


def current() -> dict[str, str]:
    out = {}
    pos = granjam.random_initial(200, 10.0, seed=11)
    out["random_initial"] = digest(pos)
    m = {k: Model(delta=0.02, kernel=k) for k in ("plain", "fast")}
    for kernel in ["plain", "fast"]:
        out[f"deposit/{kernel}"] = of_packing(granjam.deposit(pos, 10.0, m[kernel], seed=1))
    out["deposit/plain/random"] = of_packing(
        granjam.deposit(pos, 10.0, m["plain"].replace(move_order="random"), seed=1)
    )
    out["deposit/fast/fall"] = of_packing(granjam.deposit(pos, 10.0, m["fast"].replace(support_loss="fall"), seed=1))
    base = granjam.deposit(pos, 10.0, m["plain"], seed=1)
    for kernel in ["plain", "fast"]:
        for g in [0.447, 1.0]:
            out[f"tap/{kernel}/{g}"] = of_packing(granjam.tap(base, gamma=g, model=m[kernel], seed=5))
    out["tap/fast/scale0.5/loops7"] = of_packing(
        granjam.tap(base, gamma=0.7, model=m["fast"].replace(scale_from=0.5, mc_loops=7), seed=5)
    )
    for kernel in ["plain", "fast"]:
        ens = granjam.steady_state(
            0.6,
            n=150,
            width=8.0,
            equilibration_taps=4,
            production_taps=6,
            save_every=3,
            replicas=2,
            seed=9,
            model=Model(delta=0.03, kernel=kernel),
            threads=2,
        )
        out[f"steady_state/{kernel}"] = digest(
            *[p.positions for p in ens.packings],
            *[p.supports for p in ens.packings],
            ens.series[["phi", "arches", "moves"]].to_numpy(),
        )
    tapped = granjam.tap(base, gamma=1.0, model=m["plain"], seed=5)
    for kernel in ["plain", "fast"]:
        d = granjam.discharge(tapped, 2.5, model=m[kernel], seed=3)
        out[f"discharge/{kernel}"] = digest(d.packing.positions, d.packing.supports, d.exited, d.blocking_arch)
        t = granjam.discharges([base, tapped], [2.0, 2.75], model=m[kernel], seed=4, threads=2)
        out[f"discharges/{kernel}"] = digest(t[["s", "k", "moves"]].to_numpy(), t["span"].fillna(-1).to_numpy())
        rep = granjam.discharge_repeated(tapped, 2.0, 3, model=m[kernel], seed=8)
        out[f"discharge_repeated/{kernel}"] = digest(
            np.array([r.avalanche_size for r in rep]), rep[-1].packing.positions
        )
    ens = granjam.steady_state(
        0.6,
        n=150,
        width=8.0,
        equilibration_taps=4,
        production_taps=6,
        save_every=3,
        replicas=2,
        seed=9,
        model=Model(delta=0.03, kernel="fast", discharge_delta=0.05),
        threads=2,
    )
    t = granjam.jamming(ensemble=ens, apertures=[2.0, 2.5], seed=2)
    out["jamming/fast/discharge_delta"] = digest(t[["s", "k", "moves"]].to_numpy())
    ref = granjam.reference.deposit(pos[:30], 10.0, Model(delta=0.05, kernel="plain"), seed=2)
    out["reference/deposit"] = digest(np.round(ref.positions, 9), ref.supports)
    return out


@pytest.fixture(scope="module")
def hashes() -> dict[str, str]:
    return current()


@pytest.mark.parametrize("case", sorted(GOLDEN))
def test_defaults_reproduce_the_hashes_recorded_before_the_refactor(hashes, case):
    assert hashes[case] == GOLDEN[case]


def by_index() -> dict[str, str]:
    """The discharge cases of :func:`current` with the streams of e6c568a: a single
    discharge's stream started from its seed (``stream=seed``), a batch's pair ``k``
    from stream ``k`` (``streams="by_index"``)."""
    out = {}
    pos = granjam.random_initial(200, 10.0, seed=11)
    m = {k: Model(delta=0.02, kernel=k) for k in ("plain", "fast")}
    base = granjam.deposit(pos, 10.0, m["plain"], seed=1)
    tapped = granjam.tap(base, gamma=1.0, model=m["plain"], seed=5)
    for kernel in ["plain", "fast"]:
        d = granjam.discharge(tapped, 2.5, model=m[kernel], stream=3)
        out[f"discharge/{kernel}"] = digest(d.packing.positions, d.packing.supports, d.exited, d.blocking_arch)
        t = granjam.discharges([base, tapped], [2.0, 2.75], model=m[kernel], seed=4, threads=2, streams="by_index")
        out[f"discharges/{kernel}"] = digest(t[["s", "k", "moves"]].to_numpy(), t["span"].fillna(-1).to_numpy())
        # discharge_repeated, avalanche i from stream seed + i as then.
        current, remove, sizes = tapped, (), []
        for i in range(3):
            r = granjam.discharge(current, 2.0, model=m[kernel], stream=8 + i, remove=remove)
            sizes.append(r.avalanche_size)
            current, remove = r.packing, r.blocking_arch
            if not r.jammed:
                break
        out[f"discharge_repeated/{kernel}"] = digest(np.array(sizes), current.positions)
    ens = granjam.steady_state(
        0.6, n=150, width=8.0, equilibration_taps=4, production_taps=6, save_every=3, replicas=2, seed=9,
        model=Model(delta=0.03, kernel="fast", discharge_delta=0.05), threads=2,
    )  # fmt: skip
    t = granjam.discharges(ens.packings, [2.0, 2.5], model=ens.model, seed=2, streams="by_index")
    out["jamming/fast/discharge_delta"] = digest(t[["s", "k", "moves"]].to_numpy())
    return out


def test_the_by_index_streams_are_those_of_e6c568a():
    old = by_index()
    assert set(old) == set(read_golden(FILES[1])), "every case the streams moved is checked with the old streams"
    assert old == {case: E6C568A[case] for case in old}
