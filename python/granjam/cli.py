"""The ``granjam`` command line."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib


def parse_setting(text: str) -> tuple[str, object]:
    """``key=value`` of ``--set``: the value is read as a TOML value (numbers, quoted
    strings, ``true``) or, failing that, taken as a bare string; ``none`` is None."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise argparse.ArgumentTypeError(f"--set takes key=value, got {text!r}")
    value = value.strip()
    if value.lower() == "none":
        return key.strip(), None
    try:
        return key.strip(), tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        return key.strip(), value


def parse_step(text: str) -> float | str:
    """A δ on the command line: a number or an accuracy level name."""
    try:
        return float(text)
    except ValueError:
        return text


def model_from_args(args: argparse.Namespace):
    """The one model a command runs: ``--model FILE.toml``, then each ``--set``, then
    the ``--delta``/``--discharge-delta`` shorthands."""
    from .model import Model

    model = Model.from_toml(Path(args.model).read_text()) if getattr(args, "model", None) else Model()
    changes = dict(getattr(args, "set", None) or [])
    for name in ("delta", "discharge_delta"):
        if getattr(args, name, None) is not None:
            changes[name] = getattr(args, name)
    return model.replace(**changes) if changes else model


def add_model_options(parser: argparse.ArgumentParser, delta: bool = True) -> None:
    parser.add_argument(
        "--model", metavar="FILE.toml", help="the model (rules and steps) as TOML; default: granjam.Model()"
    )
    parser.add_argument(
        "--set",
        metavar="KEY=VALUE",
        type=parse_setting,
        action="append",
        help="change one model field (repeatable), e.g. --set kernel=plain --set mc_loops=40",
    )
    if delta:
        parser.add_argument(
            "--delta",
            type=parse_step,
            default=None,
            help="the step δ in diameters, or an accuracy level (draft, standard, paper, fine)",
        )


def _demo(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import granjam

    model = model_from_args(args)
    positions = granjam.random_initial(args.n, args.width, seed=args.seed)
    start = time.perf_counter()
    packing, info = granjam.deposit(positions, args.width, model, seed=args.seed, stats=True)
    elapsed = time.perf_counter() - start
    packing.check_deposited()
    window = granjam.bulk_window(packing)
    phi = granjam.packing_fraction(packing)
    print(f"deposited {len(packing)} disks in a box {args.width} wide, {model}: {elapsed:.3f} s")
    print(f"moves: {info['moves']:,} ({info['falls']:,} falls, {info['rolls']:,} rolls, {info['sweeps']:,} sweeps)")
    print(
        f"packing fraction in the bulk window x=[{window[0]:.2f}, {window[1]:.2f}] y=[{window[2]:.2f}, {window[3]:.2f}]: {phi:.4f}"
    )
    ax = granjam.plots.plot_packing(packing, window=window)
    ax.set_title(f"N={len(packing)}, delta={model.delta}, phi={phi:.4f}")
    ax.figure.savefig(args.out, dpi=150, bbox_inches="tight")
    plt.close(ax.figure)
    print(f"picture saved to {args.out}")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from . import reproduce

    model = model_from_args(args)
    print(f"model: {model} (key {model.key})", flush=True)
    for g in args.gammas:
        t = time.perf_counter()
        folder = reproduce.run_gamma(
            g,
            args.out,
            apertures=args.apertures,
            model=model,
            n=args.n,
            width=args.width,
            equilibration_taps=args.equilibration,
            production_taps=args.production,
            save_every=args.save_every,
            replicas=args.replicas,
            seed=args.seed,
            threads=args.threads,
        )
        print(f"gamma={g:g}: {time.perf_counter() - t:.0f} s -> {folder}", flush=True)
    return _report(args)


def _report(args: argparse.Namespace) -> int:
    import pandas as pd

    from . import reproduce

    tables = reproduce.report(args.out)
    with pd.option_context("display.width", 200, "display.max_columns", 30):
        for name, table in tables.items():
            print(f"\n== {name} ==")
            print(table.to_string(index=False))
    return 0


def _print_model(args: argparse.Namespace) -> int:
    print(model_from_args(args).to_toml(), end="")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="granjam", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser(
        "demo", help="deposit disks from a random placement, print time and packing fraction, save a picture"
    )
    demo.add_argument("--n", type=int, default=1500)
    demo.add_argument("--width", type=float, default=24.78)
    add_model_options(demo)
    demo.add_argument("--seed", type=int, default=0)
    demo.add_argument("--out", default="packing.png")
    demo.set_defaults(run=_demo)
    from .discharging import PAPER_APERTURES
    from .reproduce import PAPER_GAMMAS

    rep = sub.add_parser(
        "reproduce",
        help="the paper's study: steady states, discharges, Table 1 and figures (paper protocol by default)",
    )
    rep.add_argument("--out", default="granjam-study")
    rep.add_argument("--gammas", type=float, nargs="+", default=list(PAPER_GAMMAS))
    rep.add_argument("--apertures", type=float, nargs="+", default=list(PAPER_APERTURES))
    rep.add_argument("--n", type=int, default=1500)
    rep.add_argument("--width", type=float, default=24.78)
    add_model_options(rep)
    rep.add_argument(
        "--discharge-delta", type=parse_step, default=None, help="step of the discharges (default: the model's δ)"
    )
    rep.add_argument("--equilibration", type=int, default=1000)
    rep.add_argument("--production", type=int, default=5000)
    rep.add_argument("--save-every", type=int, default=10)
    rep.add_argument("--replicas", type=int, default=1)
    rep.add_argument("--seed", type=int, default=0)
    rep.add_argument("--threads", type=int, default=None)
    rep.set_defaults(run=_reproduce)
    mod = sub.add_parser("model", help="print a model as TOML (the defaults, or --model FILE with --set changes)")
    add_model_options(mod, delta=False)
    mod.set_defaults(run=_print_model)
    r = sub.add_parser("report", help="tables and figures of a study folder written by 'reproduce'")
    r.add_argument("out")
    r.set_defaults(run=_report)
    args = parser.parse_args(argv)
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
