"""Run only the tapping chains of a paper-scale study (1000 + 5000 taps per Γ, a packing
every 10), resumably, into a study folder; the discharges are run afterwards by
``scripts/table1_discharges.py`` under any discharge rules.

    python scripts/paper_chains.py FOLDER [--gammas 0.173,...] [--threads 1]

The chains depend only on the model's tap rules and on the seed, so one set of chains
serves every model that shares those rules (``scripts/table1_discharges.py`` checks it).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import granjam
from granjam.study import SCALES, StudySpec
from granjam.study.runner import run_chain


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folder")
    ap.add_argument("--gammas", default=None, help="comma-separated; default: Table 1's")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--model", default="natural", help="a preset name")
    args = ap.parse_args()
    kwargs = dict(SCALES["paper"])
    if args.gammas:
        kwargs["gammas"] = tuple(float(g) for g in args.gammas.split(","))
    spec = StudySpec(model=granjam.Model.preset(args.model), scale="paper", **kwargs)
    # The chains' model, for scripts/table1_discharges.py to check its tap rules against.
    Path(args.folder).mkdir(parents=True, exist_ok=True)
    (Path(args.folder) / "chains.json").write_text(json.dumps({"model": spec.model.to_dict()}))
    for gamma in spec.gammas:
        t0 = time.perf_counter()
        n = run_chain(args.folder, spec, gamma, 0, threads=args.threads)
        print(f"gamma {gamma:g}: {n} segments in {time.perf_counter() - t0:.0f} s", flush=True)


if __name__ == "__main__":
    main()
