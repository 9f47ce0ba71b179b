"""Issue 23, the bidisperse study: do tapped bidisperse packings, which cannot form the
equal disks' crystal, keep the paper's findings — an order–disorder drop of φ(Γ), a
minimum of φ(Γ), and deposits of equal φ made at different Γ that give different ⟨s⟩
(Table 1's question)?

The paper's scene and protocol with one change: the disks are a bidisperse mixture
(``granjam.Bidisperse(ratio)``: small disks of diameter 1, the length unit, and large
ones of diameter ``ratio``, in equal numbers). Each Γ runs the paper's protocol, one
chain of 1000 + 5000 taps with every 10th production tap saved (500 packings); each saved
packing is discharged once through the paper's openings D = 2, 2.25, 2.5 and 2.75 (in
small diameters), in the middle of the base. The monodisperse run it is compared with is
``docs/data/paper_natural`` (the paper's full protocol, fast kernel, the same model).

One study folder per (ratio, Γ) (``r1.4_g0.173``, ...), each a ``granjam`` study read
with ``granjam.load``; OUT is not committed. The kernel: ``plain`` for Γ below
``FAST_FROM`` (there a tap costs about what the fast kernel's does, and the plain kernel
is the reference kernel's bits), ``fast`` from it on (``--kernel`` overrides). ``run``
resumes where it stopped, taking Γ in the order given and every ratio at one Γ before the
next. ``report`` writes ``summary.csv`` (φ, arches, ⟨s⟩ per D with block errors),
``discharges.csv.gz``, ``series.csv.gz``, ``p_arch.csv`` and ``report.txt`` under
``--data``, and the figure.

    python lab/bidisperse_study.py run OUT [--ratios 1.4 1.2] [--gammas 0.173 ...] [--threads 1]
    python lab/bidisperse_study.py report OUT --data docs/data/bidisperse \\
        --figure docs/figures/bidisperse.png
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import granjam
from granjam import Bidisperse, Model, Protocol, Scene
from granjam.paper import APERTURES, GAMMAS

WIDTH = 24.78
N = 1500
RATIOS = (1.4, 1.2)
FAST_FROM = 0.4
MODEL = Model(discharge_delta="standard")  # the model of docs/data/paper_natural
SEED = 2323


def folder_name(ratio: float, gamma: float) -> str:
    return f"r{ratio:g}_g{gamma:g}"


def kernel_for(gamma: float, override: str | None) -> str:
    return override or ("plain" if gamma < FAST_FROM else "fast")


def spec_of(ratio: float, gamma: float, kernel: str) -> granjam.StudySpec:
    protocol = Protocol.paper().replace(n=N, seed=SEED, sizes=Bidisperse(ratio))
    return granjam.StudySpec(
        model=MODEL.replace(kernel=kernel), scene=Scene(WIDTH), protocol=protocol, gammas=(gamma,),
        openings=APERTURES, segment_taps=100, discharge_batch=50,
    )  # fmt: skip


def cmd_run(args: argparse.Namespace) -> None:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for gamma in (float(g) for g in args.gammas):
        for ratio in (float(r) for r in args.ratios):
            name = folder_name(ratio, gamma)
            start = time.time()
            spec = spec_of(ratio, gamma, kernel_for(gamma, args.kernel))
            granjam.study.run_study(out / name, spec, threads=args.threads, progress=False)
            print(f"{name}: done in {time.time() - start:.0f} s ({spec.model.kernel} kernel)", flush=True)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run (or resume) the study folders under OUT")
    run.add_argument("out")
    run.add_argument("--threads", type=int, default=1)
    run.add_argument("--ratios", nargs="+", default=[f"{r:g}" for r in RATIOS])
    run.add_argument("--gammas", nargs="+", default=[f"{g:g}" for g in GAMMAS])
    run.add_argument("--kernel", choices=("plain", "fast"), default=None, help="one kernel for every Γ")
    args = parser.parse_args(argv)
    {"run": cmd_run}[args.command](args)


if __name__ == "__main__":
    main()
