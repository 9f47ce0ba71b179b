"""Record hashes of today's results for fixed seeds (run on main before the Model refactor).

ARCHIVED: kept as the record of how tests/data/golden_e6c568a.json was made, not to be
run. It was run once at commit e6c568a, before granjam.Model, with that commit's API
(``delta=``, ``kernel=``, ``move_order=`` ... as keywords of deposit, tap, steady_state,
discharge), which no longer exists: today it fails with a TypeError at its first call.
tests/test_golden.py recomputes the same hashes through the current API and checks them
against that file; it, not this script, is the living check.

    python lab/archive/record_golden_e6c568a.py OUT.json    # (at commit e6c568a only)
"""

import hashlib
import json
import sys

import numpy as np

import granjam


def h(*arrays):
    m = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        m.update(str(a.dtype).encode())
        m.update(str(a.shape).encode())
        m.update(a.tobytes())
    return m.hexdigest()[:16]


def hp(p):
    return h(p.positions, p.supports)


out = {}
pos = granjam.random_initial(200, 10.0, seed=11)
out["random_initial"] = h(pos)
for kernel in ["plain", "fast"]:
    out[f"deposit/{kernel}"] = hp(granjam.deposit(pos, 10.0, delta=0.02, seed=1, kernel=kernel))
out["deposit/plain/random"] = hp(granjam.deposit(pos, 10.0, delta=0.02, seed=1, kernel="plain", move_order="random"))
out["deposit/fast/fall"] = hp(granjam.deposit(pos, 10.0, delta=0.02, seed=1, kernel="fast", support_loss="fall"))
base = granjam.deposit(pos, 10.0, delta=0.02, seed=1, kernel="plain")
for kernel in ["plain", "fast"]:
    for g in [0.447, 1.0]:
        out[f"tap/{kernel}/{g}"] = hp(granjam.tap(base, gamma=g, delta=0.02, seed=5, kernel=kernel))
out["tap/fast/scale0.5/loops7"] = hp(
    granjam.tap(base, gamma=0.7, delta=0.02, seed=5, kernel="fast", scale_from=0.5, mc_loops=7)
)
for kernel in ["plain", "fast"]:
    ens = granjam.steady_state(
        0.6,
        n=150,
        width=8.0,
        delta=0.03,
        equilibration_taps=4,
        production_taps=6,
        save_every=3,
        replicas=2,
        seed=9,
        kernel=kernel,
        threads=2,
    )
    out[f"steady_state/{kernel}"] = h(
        *[p.positions for p in ens.packings],
        *[p.supports for p in ens.packings],
        ens.series[["phi", "arches", "moves"]].to_numpy(),
    )
tapped = granjam.tap(base, gamma=1.0, delta=0.02, seed=5, kernel="plain")
for kernel in ["plain", "fast"]:
    d = granjam.discharge(tapped, 2.5, delta=0.02, seed=3, kernel=kernel)
    out[f"discharge/{kernel}"] = h(d.packing.positions, d.packing.supports, d.exited, d.blocking_arch)
    t = granjam.discharges([base, tapped], [2.0, 2.75], delta=0.02, seed=4, kernel=kernel, threads=2)
    out[f"discharges/{kernel}"] = h(t[["s", "k", "moves"]].to_numpy(), t["span"].fillna(-1).to_numpy())
    rep = granjam.discharge_repeated(tapped, 2.0, 3, delta=0.02, seed=8, kernel=kernel)
    out[f"discharge_repeated/{kernel}"] = h(np.array([r.avalanche_size for r in rep]), rep[-1].packing.positions)
ens = granjam.steady_state(
    0.6,
    n=150,
    width=8.0,
    delta=0.03,
    equilibration_taps=4,
    production_taps=6,
    save_every=3,
    replicas=2,
    seed=9,
    kernel="fast",
    threads=2,
)
t = granjam.jamming(ensemble=ens, apertures=[2.0, 2.5], discharge_delta=0.05, seed=2)
out["jamming/fast/discharge_delta"] = h(t[["s", "k", "moves"]].to_numpy())
ref = granjam.reference.deposit(pos[:30], 10.0, 0.05, seed=2)
out["reference/deposit"] = h(np.round(ref.positions, 9), ref.supports)
json.dump(out, open(sys.argv[1], "w"), indent=1, sort_keys=True)
print(json.dumps(out, indent=1))
