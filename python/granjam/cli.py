"""The ``granjam`` command line."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

REPRODUCE_PRESET = "unac2012"
"""The preset ``granjam reproduce`` runs unless ``--model`` names another (issue 10)."""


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
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        return key.strip(), value
    return key.strip(), _no_underflow(parsed, value, f"--set {key.strip()}")


def _no_underflow(number: object, text: str, what: str) -> object:
    """``number`` unless it is a float that the text's nonzero value underflowed to 0
    (``1e-400``): a silent 0 would be refused as 'got 0.0', naming a value nobody typed."""
    if isinstance(number, float) and number == 0.0 and any(c in "123456789" for c in text.lower().split("e")[0]):
        raise argparse.ArgumentTypeError(f"{what}: {text} is below the smallest float64 (it would read as 0)")
    return number


def parse_step(text: str) -> float | str:
    """A δ on the command line: a number or an accuracy level name."""
    try:
        return _no_underflow(float(text), text, "the step")
    except ValueError:
        return text


def model_from_args(args: argparse.Namespace):
    """The one model a command runs: ``--model`` (a preset name or a TOML file; default:
    the command's preset), then each ``--set``, then the ``--delta``/``--discharge-delta``
    shorthands."""
    from .model import PRESETS, Model

    name = getattr(args, "model", None) or getattr(args, "default_model", "natural")
    if name in PRESETS:
        model = Model.preset(name)
    elif name.endswith(".toml") or Path(name).exists():
        model = Model.from_toml(Path(name).read_text())
    else:
        raise SystemExit(f"--model takes a preset name {tuple(PRESETS)} or a TOML file, got {name!r}")
    changes = dict(getattr(args, "set", None) or [])
    for name in ("delta", "discharge_delta"):
        if getattr(args, name, None) is not None:
            changes[name] = getattr(args, name)
    return model.replace(**changes) if changes else model


def add_model_options(parser: argparse.ArgumentParser, delta: bool = True, default: str = "natural") -> None:
    parser.set_defaults(default_model=default)
    parser.add_argument(
        "--model",
        metavar="PRESET|FILE.toml",
        help=f"the model (rules and steps): a preset name or a TOML file (default: the {default!r} preset)",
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
    ax = granjam.plots.plot_packing(packing, window=window, legend=True)
    ax.set_title(f"N={len(packing)}, delta={model.delta}, phi={phi:.4f}")
    ax.figure.savefig(args.out, dpi=150, bbox_inches="tight")
    plt.close(ax.figure)
    print(f"picture saved to {args.out}")
    return 0


def _client(args: argparse.Namespace):
    """The Dask client of ``--cluster local:N`` or ``--scheduler ADDRESS`` (or None)."""
    if not (args.cluster or args.scheduler):
        return None, None
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise SystemExit("--cluster and --scheduler need Dask: pip install 'granjam[dask]'") from None
    if args.scheduler:
        try:
            # A scheduler that does not answer in 10 s is named in one line, not a traceback.
            return Client(args.scheduler, timeout="10s"), None
        except (OSError, TimeoutError, ValueError) as exc:
            raise SystemExit(f"granjam reproduce: cannot reach the Dask scheduler {args.scheduler!r}: {exc}") from None
    kind, _, count = args.cluster.partition(":")
    if kind != "local" or not count.isdigit() or int(count) < 1:
        raise SystemExit(f"--cluster takes local:N (N worker processes), got {args.cluster!r}")
    cluster = LocalCluster(n_workers=int(count), threads_per_worker=1, processes=True, dashboard_address=None)
    return Client(cluster), cluster


def _spec(args: argparse.Namespace):
    from . import paper
    from .study import StudySpec

    overrides = dict(
        model=model_from_args(args), n=args.n, width=args.width,
        equilibration_taps=args.equilibration, production_taps=args.production, save_every=args.save_every,
        replicas=args.replicas, seed=args.seed, segment_taps=args.segment_taps, discharge_batch=args.discharge_batch,
    )  # fmt: skip
    if args.gammas is not None:
        overrides["gammas"] = paper.gammas(args.gammas)
    if args.apertures is not None:
        overrides["apertures"] = tuple(args.apertures)
    return StudySpec.at_scale(args.scale, **overrides)


def _reproduce(args: argparse.Namespace) -> int:
    from .study import run_study

    spec = _spec(args)
    if not args.quiet:
        print(
            f"study {args.out}: {spec.scale} scale, model {spec.model!r}"
            f"{' = preset ' + ' = '.join(spec.model.presets) if spec.model.presets else ''} (key {spec.model.key}), "
            f"{spec.units()} units",
            flush=True,
        )
    client, cluster = _client(args)
    start = time.perf_counter()
    try:
        run_study(args.out, spec, threads=args.threads, client=client, progress=False if args.quiet else None)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    if not args.quiet:
        print(f"done in {time.perf_counter() - start:.0f} s", flush=True)
    return _report(args)


def _report(args: argparse.Namespace) -> int:
    from . import reproduce
    from .study import StudyFileError

    try:
        result = reproduce.report(args.out, formats=tuple(getattr(args, "formats", None) or ("png",)))
    except (FileNotFoundError, StudyFileError) as exc:
        print(f"granjam report: {exc}", file=sys.stderr)
        return 2
    print(result.text)
    if result.html is not None:
        print(f"report: {result.html} (figures embedded) and {result.markdown}")
    return 0


def _animate(args: argparse.Namespace) -> int:
    import granjam

    model = model_from_args(args)
    if args.study:
        study = granjam.load(args.study)
        model = study.model if not (args.model or args.set or args.delta is not None) else model
        rows = study.packings[np.isclose(study.packings["gamma"], args.gamma)] if args.gamma else study.packings
        if not len(rows):
            print(f"granjam animate: no packing at gamma {args.gamma} in {args.study}", file=sys.stderr)
            return 2
        packing = study.packing(int(rows.index[min(args.index, len(rows) - 1)]))
    else:
        packing = granjam.deposit(
            granjam.random_initial(args.n, args.width, seed=args.seed), args.width, model, args.seed
        )
        for k in range(args.taps):
            packing = granjam.tap(packing, args.gamma or 1.0, model=model, seed=args.seed + 1 + k)
    frames = granjam.animation.discharge_frames(packing, args.aperture, model=model, seed=args.seed, every=args.every)
    path = granjam.animation.animate_discharge(frames, args.out, fps=args.fps, window=args.window)
    s = int(frames.exited_count[-1])
    print(f"{len(frames)} frames, s = {s}{' (jammed)' if len(frames.blocking_arch) else ''} -> {path}")
    return 0


def _print_model(args: argparse.Namespace) -> int:
    print(model_from_args(args).to_toml(), end="")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.run(args)


def build_parser() -> argparse.ArgumentParser:
    """The ``granjam`` command line: one subcommand per task."""
    from . import __version__, paper
    from .study import SCALES

    parser = argparse.ArgumentParser(
        prog="granjam", description=__doc__, formatter_class=argparse.ArgumentDefaultsHelpFormatter
    )
    parser.add_argument("--version", action="version", version=f"granjam {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    fmt = argparse.ArgumentDefaultsHelpFormatter
    demo = sub.add_parser(
        "demo",
        help="deposit disks from a random placement, print time and packing fraction, save a picture",
        formatter_class=fmt,
    )
    demo.add_argument("--n", type=int, default=paper.PROTOCOL.n, help="number of disks")
    demo.add_argument("--width", type=float, default=paper.WIDTH, help="box width, in disk diameters")
    add_model_options(demo)
    demo.add_argument("--seed", type=int, default=0, help="seed of the random streams")
    demo.add_argument("--out", default="packing.png", help="where to save the picture")
    demo.set_defaults(run=_demo)

    rep = sub.add_parser(
        "reproduce",
        help="the paper's study: steady states, discharges, Table 1 and figures; resumable (rerun the same command)",
        formatter_class=fmt,
    )
    rep.add_argument("--out", default="granjam-study", help="the study's folder (created, or resumed)")
    rep.add_argument(
        "--scale", choices=tuple(SCALES), default="paper",
        help="named protocol: 'paper' (1000 + 5000 taps, 500 packings per Γ: hours) or 'quick' (every Γ in minutes, reduced); the options below override it",
    )  # fmt: skip
    rep.add_argument(
        "--gammas",
        nargs="+",
        default=list(paper.GAMMAS),
        help="tap intensities Γ = sqrt(A - 1), or a named set: 'paper' (Table 1, the default), 'figures' (every Γ of the paper's figures)",
    )
    rep.add_argument(
        "--apertures", type=float, nargs="+", default=list(paper.APERTURES), help="opening widths D, in diameters"
    )
    rep.add_argument("--n", type=int, default=paper.PROTOCOL.n, help="number of disks")
    rep.add_argument("--width", type=float, default=paper.WIDTH, help="box width, in diameters")
    add_model_options(rep, default=REPRODUCE_PRESET)
    rep.add_argument(
        "--discharge-delta",
        type=parse_step,
        default=None,
        help="step of the discharges, in diameters or a level (default: the model's)",
    )
    rep.add_argument("--equilibration", type=int, default=None, help="taps before saving (default: the scale's)")
    rep.add_argument("--production", type=int, default=None, help="production taps (default: the scale's)")
    rep.add_argument(
        "--save-every",
        type=int,
        default=None,
        help="save a packing every this many production taps (default: the scale's)",
    )
    rep.add_argument("--replicas", type=int, default=None, help="independent chains per Γ (default: the scale's)")
    rep.add_argument("--seed", type=int, default=0, help="seed of the chains and the discharges")
    rep.add_argument("--threads", type=int, default=None, help="threads of the local executor (default: one per core)")
    rep.add_argument("--segment-taps", type=int, default=100, help="taps per unit of work (a checkpoint after each)")
    rep.add_argument("--discharge-batch", type=int, default=50, help="packings per unit of discharges")
    rep.add_argument(
        "--cluster", metavar="local:N", default=None, help="run the units on a Dask LocalCluster of N worker processes"
    )
    rep.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="run the units on an existing Dask scheduler (a shared folder)",
    )
    rep.add_argument("--quiet", action="store_true", help="no progress bar or messages, only the report")
    rep.add_argument("--formats", nargs="+", default=["png"], choices=["png", "svg", "pdf"], help="figure formats")
    rep.set_defaults(run=_reproduce)
    ani = sub.add_parser(
        "animate",
        help="a GIF or MP4 of one discharge: the opening, the bulk arches, the moving disks and the blocking arch",
        formatter_class=fmt,
    )
    ani.add_argument("--out", default="discharge.gif", help="the file to write (.gif, or .mp4 with ffmpeg)")
    ani.add_argument("--study", default=None, help="take the packing from this study folder (else a fresh one is made)")
    ani.add_argument(
        "--gamma",
        type=float,
        default=None,
        help="tap intensity Γ: of the study's packing, or of the fresh taps (default 1.0)",
    )
    ani.add_argument("--index", type=int, default=0, help="which of the study's packings at that Γ")
    ani.add_argument("--n", type=int, default=400, help="disks of a fresh packing")
    ani.add_argument("--width", type=float, default=12.0, help="box width of a fresh packing, in diameters")
    ani.add_argument("--taps", type=int, default=5, help="taps of a fresh packing before the discharge")
    ani.add_argument("--aperture", type=float, default=2.5, help="opening width D, in diameters")
    ani.add_argument("--every", type=int, default=20, help="sweeps between frames")
    ani.add_argument("--fps", type=int, default=15, help="frames per second")
    ani.add_argument("--window", type=float, default=8.0, help="height shown above the base, in diameters")
    ani.add_argument("--seed", type=int, default=0, help="seed of the packing and the discharge")
    add_model_options(ani)
    ani.set_defaults(run=_animate)
    mod = sub.add_parser(
        "model",
        help="print a model as TOML (the defaults, or --model PRESET|FILE with --set changes)",
        formatter_class=fmt,
    )
    add_model_options(mod, delta=False)
    mod.set_defaults(run=_print_model)
    r = sub.add_parser(
        "report", help="tables and figures of a study folder written by 'reproduce'", formatter_class=fmt
    )
    r.add_argument("out", help="the study's folder")
    r.add_argument("--formats", nargs="+", default=["png"], choices=["png", "svg", "pdf"], help="figure formats")
    r.set_defaults(run=_report)
    return parser


if __name__ == "__main__":
    sys.exit(main())
