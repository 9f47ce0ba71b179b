"""The ``granjam`` command line: one subcommand per task.

Every command first builds its whole job from the options (the model, the scene, the
protocol, the study) and checks its outputs (files, folders, formats), through the
library's own values and their ValueError/TypeError messages; only then does it run. A
user's mistake is one line ``granjam COMMAND: error: ...`` on stderr and exit status 2,
mapped in one place (:func:`main`); any other exception is a bug of granjam and keeps its
traceback.
"""

from __future__ import annotations

import argparse
import inspect
import os
import sys
import textwrap
import time
from collections.abc import Iterable
from pathlib import Path

# The model's options are granjam.options' (the lab's scripts build theirs there too);
# parse_setting stays importable from here.
from .options import add_model_options, model_from_args, parse_step
from .options import parse_setting as parse_setting

REPRODUCE_PRESET = "unac2012"
"""The preset ``granjam reproduce`` runs unless ``--model`` names another (issue 10)."""

DEFAULT_SCALE = "quick"
"""The scale ``granjam reproduce`` runs unless ``--scale`` or ``--config`` says otherwise:
minutes, not the paper's hours (issue 21)."""

PAPER_SCALE_TIME = "37 minutes of wall time on 2 cores with --cluster local:2, 1.12 core-hours, measured 2026-12-17"
"""What the paper's scale cost, as ``--help`` and the README say it (one run of 36 min 42 s,
``docs/notebook/performance.md``; ``tests/test_readme.py`` checks the README says the same)."""

EXIT_USAGE = 2
"""A mistake in what was asked (argparse's status for a bad option, and ours)."""
EXIT_NOT_WRITTEN = 1
"""The work was done but its report's files could not be written (a read-only or full
disk): the tables are printed, nothing was saved."""
EXIT_INTERRUPTED = 130
"""Ctrl-C: 128 + SIGINT, what a shell reports for a command stopped by it."""
EXIT_CLOSED_PIPE = 141
"""The reader of stdout went away (``| head``): 128 + SIGPIPE, what a shell reports for a
command killed by it, so that ``set -o pipefail`` sees the output was cut short."""

DESCRIPTION = """\
Tapped 2D granular packings and their jamming through a small opening, simulated with
the Manna-Khakhar pseudo-dynamics as in Unac, Vidales & Pugnaloni (2012).

  granjam reproduce --out study   the paper's study at the quick scale (minutes); rerun to resume
  granjam report study            its tables (Table 1 side by side) and figures again
  granjam verify study            check its files; --repair rebuilds a lost manifest from them
  granjam config > study.toml     the whole study as one commented file (--config study.toml)
  granjam model > model.toml      the model (rules and steps) as a commented file (--model model.toml)
  granjam demo                    one deposit: time, packing fraction, a picture
  granjam animate                 a GIF of one discharge
  granjam flow                    one sequence of avalanches (flow, jam, unjam, flow on)

Lengths are in disk diameters. A mistake in the options is one line
'granjam COMMAND: error: ...' and exit status 2; Ctrl-C stops with status 130."""


_STUDY_PRECEDENCE = (
    "What wins: the --scale (default quick) or the --config file, then every option given explicitly (as --set "
    "overrides --model)."
)
DESCRIPTIONS = {
    "reproduce": "The paper's study: steady states at each Γ, a discharge of every saved packing through each "
    "opening, Table 1 and the figures, in the folder --out. Resumable: rerun the same command after Ctrl-C, a "
    "killed job or a reboot. " + _STUDY_PRECEDENCE + " The folder keeps the study as study.toml and a log of its "
    "units as study.log.",
    "config": "Print a study as a commented TOML file: the default study of 'granjam reproduce', or the one the "
    "options make; 'granjam reproduce --config FILE' reads it. " + _STUDY_PRECEDENCE,
}
"""The commands' own descriptions in ``--help`` (the others repeat their one-line help)."""


# -- the parser: one-line errors, each default said once -------------------------


class _Parser(argparse.ArgumentParser):
    """argparse, with its errors in one line (``granjam demo: error: ...``, status 2)
    rather than the usage followed by the error."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class _Help(argparse.RawDescriptionHelpFormatter):
    """Help that says each option's default once: ``(default: X)`` is added to an
    option whose help does not say its default already, and whose default is a value
    (not None, not a flag's False)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if "default" in text or default is None or default is False or default is argparse.SUPPRESS:
            return text
        shown = " ".join(map(str, default)) if isinstance(default, (list, tuple)) else str(default)
        return f"{text} (default: {shown.replace('%', '%%')})"


# -- values from the options -----------------------------------------------------


def parse_bidisperse(text: str):
    """``--bidisperse RATIO[,FRACTION]``: a :class:`granjam.Bidisperse` mixture (small
    disks of diameter 1, large ones of diameter RATIO, FRACTION of them by number)."""
    from .sizes import Bidisperse

    parts = text.split(",")
    try:
        values = [float(v) for v in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected RATIO or RATIO,FRACTION (numbers), got {text!r}") from None
    if len(values) not in (1, 2):
        raise argparse.ArgumentTypeError(f"expected RATIO or RATIO,FRACTION, got {text!r}")
    try:
        return Bidisperse(*values)
    except (TypeError, ValueError) as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def check_output_file(path: str | os.PathLike, formats: Iterable[str], option: str = "--out") -> Path:
    """A file a command will write, checked before any work: its suffix names one of
    ``formats``, it is not a folder, and its folder exists and can be written."""
    out = Path(path)
    formats = tuple(formats)
    suffix = out.suffix.lower().lstrip(".")
    if suffix not in formats:
        raise ValueError(
            f"{option} {path}: the suffix names the format, one of {', '.join('.' + f for f in formats)}; "
            f"got {out.suffix or 'no suffix'}"
        )
    if out.is_dir():
        raise ValueError(f"{option} {path}: a folder, not a file")
    folder = out.parent
    if not folder.is_dir():
        raise ValueError(f"{option} {path}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK) or (out.exists() and not os.access(out, os.W_OK)):
        raise ValueError(f"{option} {path}: cannot be written (permission denied)")
    return out


FIGURES_OPTION = {
    "choices": ["study", "paper"],
    "default": "study",
    "help": "the figures' style: 'study' burns the provenance into each figure; 'paper' draws them for print "
    "(no band, 300 dpi PNG, vector PDF/SVG; the provenance in each file's metadata and the report)",
}
"""``--figures`` of ``granjam reproduce`` and ``granjam report``."""

ANIMATION_FORMATS = ("gif", "mp4")
"""What :func:`granjam.animation.animate_discharge` writes."""


def check_animation_file(path: str | os.PathLike, option: str = "--out") -> Path:
    """:func:`check_output_file` for an animation: a .gif, or a .mp4 if ffmpeg is there."""
    out = check_output_file(path, ANIMATION_FORMATS, option)
    if out.suffix.lower() == ".mp4":
        from matplotlib import animation

        if not animation.writers.is_available("ffmpeg"):
            raise ValueError(f"{option} {path}: an .mp4 needs ffmpeg, which is not installed; write a .gif")
    return out


# -- granjam demo ------------------------------------------------------------------


def _picture_formats() -> tuple[str, ...]:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    return tuple(Figure().canvas.get_supported_filetypes())


def _demo(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import granjam

    from ._checks import as_count

    # The whole job, then its output, before any work.
    model = model_from_args(args)
    scene = granjam.Scene(args.width)
    n = as_count(args.n, "--n", minimum=1)
    out = check_output_file(args.out, _picture_formats())
    _begin(args)
    positions = granjam.random_initial(n, scene, seed=args.seed)
    start = time.perf_counter()
    packing, info = granjam.deposit(positions, scene, model, seed=args.seed, stats=True)
    elapsed = time.perf_counter() - start
    packing.check_deposited()
    window = granjam.bulk_window(packing)
    phi = granjam.packing_fraction(packing)
    print(f"deposited {len(packing)} disks in a box {scene.width:g} wide, {model}: {elapsed:.3f} s")
    print(f"moves: {info['moves']:,} ({info['falls']:,} falls, {info['rolls']:,} rolls, {info['sweeps']:,} sweeps)")
    print(
        f"packing fraction in the bulk window x=[{window[0]:.2f}, {window[1]:.2f}] y=[{window[2]:.2f}, {window[3]:.2f}]: {phi:.4f}"
    )
    ax = granjam.plots.plot_packing(packing, window=window, legend=True)
    ax.set_title(f"N={len(packing)}, delta={model.delta}, phi={phi:.4f}")
    ax.figure.savefig(out, dpi=150, bbox_inches="tight")
    plt.close(ax.figure)
    print(f"picture saved to {out}")
    return 0


# -- granjam flow: one sequence of avalanches ----------------------------------------

FLOW_TABLE_FORMATS = ("csv", "parquet")
"""What ``granjam flow --out`` writes: the avalanches' table."""


def _flow(args: argparse.Namespace) -> int:
    import granjam

    from ._checks import as_count
    from .flowing import REFILL_RULES, UNJAM_RULES, checked_flow_arguments
    from .progress import progress_bar, show_progress

    # The whole job, then its output, before any work.
    model = model_from_args(args)
    scene = scene_from_file(args.scene)
    if scene is None:
        scene = granjam.Scene(10.0 if args.width is None else args.width)
    elif args.width is not None:
        raise ValueError("give the box's width as --width or in the --scene file, not both")
    if args.aperture is None and not scene.openings:
        args.aperture = 3.0
    n = as_count(args.n, "--n", minimum=1)
    taps = as_count(args.taps, "--taps")
    if args.unjam not in UNJAM_RULES or args.refill not in REFILL_RULES:  # argparse's choices say it first
        raise ValueError(f"--unjam must be one of {UNJAM_RULES} and --refill one of {REFILL_RULES}")
    for name in ("avalanches", "disks"):
        value = getattr(args, name)
        if value is not None:
            as_count(value, f"--{name}", minimum=1)
    if args.refill == "continuous" and args.disks is None:
        raise ValueError(
            "--refill continuous needs --disks N: a silo refilled while it flows may never jam at a wide opening, "
            "and its flow stops (the openings close) once N disks are out"
        )
    if args.avalanches is None and args.disks is None:
        args.avalanches = 100
    out = None if args.out is None else check_output_file(args.out, FLOW_TABLE_FORMATS)
    options = dict(
        unjam=args.unjam,
        refill=args.refill,
        avalanches=args.avalanches,
        disks=args.disks,
        model=model,
        seed=args.seed,
        remove=args.remove,
        blast_radius=args.blast_radius,
        blast_strength=args.blast_strength,
        gamma=args.gamma,
    )
    try:
        checked_flow_arguments(scene, args.aperture, **options)
    except (TypeError, ValueError) as exc:
        raise ValueError(_flow_option_named(str(exc))) from None
    _begin(args)
    start = time.process_time()
    packing = granjam.deposit(granjam.random_initial(n, scene, seed=args.seed), scene, model, seed=args.seed)
    for t in range(taps):
        packing = granjam.tap(packing, args.tap_gamma, model=model, seed=args.seed + 1 + t)
    total, unit = (args.avalanches, "avalanche") if args.avalanches is not None else (args.disks, "disk")
    bar_shown = False if args.quiet else (True if args.progress else show_progress(None))
    with progress_bar(total, unit, "flow", bar_shown) as bar:
        done = [0, 0]

        def advance(avalanches: int, disks: int) -> None:
            step = avalanches - done[0] if unit == "avalanche" else min(disks, total) - done[1]
            bar.update(step)
            done[:] = [avalanches, min(disks, total)]

        f = granjam.flow(packing, args.aperture, **options, progress=advance)
    cpu = time.process_time() - start
    mean, sem = f.mean_avalanche(block=max(1, min(20, len(f.steady) // 5)))
    if not args.quiet:
        print(f"{f}")
        print(
            f"<s> after the transient ({f.transient} avalanches): {mean:.2f} +- {sem:.2f} (block error); "
            f"{int((f.avalanches['ended'] == 'ran_out').sum())} ran out"
            + (f", {int((f.avalanches['ended'] == 'stopped').sum())} stopped" if args.refill == "continuous" else "")
            + f"; {cpu:.1f} s CPU"
        )
    if out is not None:
        table = f.avalanches.copy()
        if out.suffix.lower() == ".csv":
            table["members"] = [" ".join(map(str, m)) for m in table["members"]]
            table.to_csv(out, index=False)
        else:
            table["members"] = [list(map(int, m)) for m in table["members"]]
            table.to_parquet(out, index=False)
        if not args.quiet:
            print(f"avalanches written to {out}")
    return 0


_FLOW_OPTIONS = {
    "unjam": "--unjam",
    "refill": "--refill",
    "remove": "--remove",
    "blast_radius": "--blast-radius",
    "blast_strength": "--blast-strength",
    "gamma": "--gamma",
    "aperture": "--aperture",
    "seed": "--seed",
}


def _flow_option_named(message: str) -> str:
    """A flow's message with its argument named as the command's option."""
    for name, option in _FLOW_OPTIONS.items():
        if message.startswith(name + " "):
            return option + message[len(name) :]
    return message


# -- granjam reproduce and granjam config: one study from the options ---------------

_PROTOCOL_OPTIONS = {
    # option dest -> Protocol field
    "n": "n",
    "equilibration": "equilibration_taps",
    "production": "production_taps",
    "save_every": "save_every",
    "replicas": "replicas",
    "seed": "seed",
}
_UNIT_OPTIONS = {name: name for name in ("segment_taps", "discharge_batch", "discharge_delta")}
"""Study fields set by an option of the same name with dashes (``--segment-taps``)."""


def spec_from_args(args: argparse.Namespace):
    """The study the options describe. The base is ``--config FILE`` (its model, scene,
    protocol, Γ list and openings) or the named ``--scale`` (default :data:`DEFAULT_SCALE`,
    with the :data:`REPRODUCE_PRESET` model); every option given explicitly overrides the
    base, as ``--set`` overrides ``--model``.

    A mistake names where it is: a bad value of the ``--config`` file is refused as the
    file's (checked alone, before any option applies), one of an option by the option that
    sets it (:func:`_naming_options`), and an opening wider than the box by its source."""
    from .study import StudySpec

    overrides = {field: getattr(args, dest) for dest, field in _PROTOCOL_OPTIONS.items()}
    overrides.update(width=args.width, segment_taps=args.segment_taps, discharge_batch=args.discharge_batch)
    overrides["sizes"] = getattr(args, "bidisperse", None)
    if args.gammas is not None:
        from . import paper

        overrides["gammas"] = paper.gammas(args.gammas)
    if args.apertures is not None:
        overrides["openings"] = tuple(args.apertures)
    scene = scene_from_file(args.scene)
    if scene is not None and scene.openings and args.apertures is None:
        overrides["openings"] = scene.openings  # the scene file's own openings, one at a time
    overrides = {k: v for k, v in overrides.items() if v is not None}
    if args.config is None:
        try:
            spec = StudySpec.at_scale(
                args.scale or DEFAULT_SCALE, model=model_from_args(args), scene=scene, **overrides
            )
        except (TypeError, ValueError) as exc:
            raise _naming_options(exc, args) from None
        return _openings_fit(spec, args, scene)
    from ._config import read_toml, refuse_empty_study
    from .model import Model

    data = read_toml(Path(args.config).read_text(), f"study ({args.config})")
    refuse_empty_study(data, f"--config {args.config}")
    try:  # the file alone: its own mistakes are the file's, whatever the options
        StudySpec.from_dict(data)
    except (TypeError, ValueError) as exc:
        raise (TypeError if isinstance(exc, TypeError) else ValueError)(f"--config {args.config}: {exc}") from None
    try:
        model = model_from_args(args, base=Model.from_dict(data.get("model", {})))
        if "openings" in overrides:
            data.pop("apertures", None)  # the flat form's name for the openings
        if scene is not None:
            data.pop("width", None)  # the flat form's width: the --scene file's replaces it
            overrides["scene"] = scene.to_dict()
        # The file's scale label, relabelled "custom" when its taps are not that scale's.
        spec = StudySpec.from_dict({**data, "model": model.to_dict(), **overrides}).relabelled()
    except (TypeError, ValueError) as exc:
        raise _naming_options(exc, args) from None
    return _openings_fit(spec, args, scene)


def _naming_options(exc: BaseException, args: argparse.Namespace) -> BaseException:
    """``exc`` (a ValueError or TypeError of the study the options make) with the options
    that set the fields it is about, when their names differ (``save_every`` is set by
    ``--save-every``): "... (option --save-every)".

    A field is what the message is about when its name stands bare; quoted, it is one of
    a list of choices ("the fields are ('delta', 'discharge_delta', ...)") and names no
    option. A message that starts with an option or a file (``--model m.toml: ...``)
    names its source already, and a field the user set by its own name (``--set
    discharge_delta=...``) needs no other. With ``--config``, a field the options did not
    set holds the file's value, so the file is named beside the options."""
    import re

    text = str(exc)
    if text.startswith("--"):
        return exc
    typed = {key for key, _ in getattr(args, "set", None) or []}
    matched = [
        (dest, field)
        for dest, field in {**_PROTOCOL_OPTIONS, **_UNIT_OPTIONS}.items()
        if dest.replace("_", "-") != field
        and field not in typed
        and re.search(rf"(?<![\w'\"]){field}(?![\w'\"])", text.replace("--", ""))
    ]
    if not matched:
        return exc
    given = [f"--{dest.replace('_', '-')}" for dest, _ in matched if getattr(args, dest, None) is not None]
    if args.config is None:
        sources = [f"--{dest.replace('_', '-')}" for dest, _ in matched]
        said = f"option{'s' if len(sources) > 1 else ''} {', '.join(sources)}"
    else:
        sources = given + ([f"--config {args.config}"] if len(given) < len(matched) else [])
        said = f"from {' and '.join(sources)}"
    if all(source in text for source in sources):
        return exc  # said already
    return (TypeError if isinstance(exc, TypeError) else ValueError)(f"{text} ({said})")


def _openings_fit(spec, args: argparse.Namespace, scene_file) -> object:
    """``spec``, unless one of its openings is wider than its box: a scene accepts it (it
    opens the whole base, ``docs/reference/limits.md``), but in a study it is most likely a
    slip (``--apertures 30`` for 3.0) that would discharge every packing through the whole
    base. Refused, naming the option or file the opening came from."""
    width = spec.scene.width
    for item in spec.openings:
        for opening in item if isinstance(item, tuple) else (item,):
            if opening.width <= width:
                continue
            source = (
                "--apertures" if args.apertures is not None
                else f"--scene {args.scene}" if scene_file is not None and scene_file.openings
                else f"--config {args.config}" if args.config is not None
                else "the default openings"
            )  # fmt: skip
            box = f"{width:g} wide{' (--width)' if args.width is not None else ''}"
            raise ValueError(
                f"{source}: the opening D = {opening.width:g} is wider than the box, {box}; an opening as wide as "
                "the box already opens its whole base"
            )
    return spec


def scene_from_file(path: str | None):
    """The scene of a ``--scene FILE.toml`` (as ``granjam scene`` prints), or None."""
    if path is None:
        return None
    from .scene import Scene

    try:
        return Scene.from_toml(Path(path).read_text())
    except ValueError as exc:
        raise ValueError(f"--scene {path}: {exc}") from None


def add_study_options(parser: argparse.ArgumentParser) -> None:
    """The options that make a study (``granjam reproduce``, ``granjam config``)."""
    from . import paper
    from .study import SCALES, StudySpec

    def per_scale(field: str) -> str:
        return ", ".join(f"{name} {values[field]}" for name, values in SCALES.items())

    base = parser.add_mutually_exclusive_group()
    base.add_argument(
        "--config", metavar="FILE.toml",
        help="a study file, as 'granjam config' prints: its model, scene, protocol, Γ list and openings; "
        "every option below given explicitly overrides the file's value (default: none, the --scale)",
    )  # fmt: skip
    base.add_argument(
        "--scale", choices=tuple(SCALES),
        help=f"a named protocol: 'quick' (every Γ of Table 1 in minutes, reduced; the report says so) or 'paper' "
        f"(1000 + 5000 taps, 500 packings per Γ: {PAPER_SCALE_TIME}); every option "
        f"below given explicitly overrides it (default: {DEFAULT_SCALE}, unless --config)",
    )  # fmt: skip
    parser.add_argument(
        "--gammas", nargs="+", metavar="Γ",
        help=f"tap intensities Γ = sqrt(A - 1), A the tap's expansion factor (dimensionless), or a named set: "
        f"{', '.join(repr(name) for name in paper.GAMMA_SETS)} ('figures': every Γ of the paper's figures) "
        f"(default: the paper's Table 1, {' '.join(map(str, paper.GAMMAS))})",
    )  # fmt: skip
    parser.add_argument(
        "--apertures", type=float, nargs="+", metavar="D",
        help=f"opening widths D, in diameters, each in the middle of the base "
        f"(default: the paper's, {' '.join(map(str, paper.APERTURES))})",
    )  # fmt: skip
    parser.add_argument("--n", type=int, help=f"disks per packing (default: {paper.PROTOCOL.n}, the paper's)")
    parser.add_argument("--width", type=float, help=f"box width, in diameters (default: {paper.WIDTH}, the paper's)")
    parser.add_argument(
        "--bidisperse", type=parse_bidisperse, metavar="RATIO[,FRACTION]",
        help="disks of two sizes: small ones of diameter 1 (the length unit) and large ones of diameter RATIO "
        "(1 < RATIO <= 10), FRACTION of them by number (0.5 when left out) "
        "(default: the paper's equal disks, or --config's sizes)",
    )  # fmt: skip
    parser.add_argument(
        "--scene", metavar="FILE.toml",
        help="a scene file, as 'granjam scene' prints: the box and its obstacles (and openings, used when "
        "--apertures is not given); --width overrides its width (default: the scale's or --config's scene)",
    )  # fmt: skip
    add_model_options(parser, default=REPRODUCE_PRESET)
    parser.add_argument(
        "--discharge-delta", type=parse_step, metavar="DELTA",
        help="the step of the discharges, in diameters, or an accuracy level "
        f"(default: the model's; at the quick scale {SCALES['quick']['discharge_delta']!r} unless the model sets it)",
    )  # fmt: skip
    parser.add_argument(
        "--equilibration",
        type=int,
        metavar="TAPS",
        help=f"taps before saving starts (default: the scale's, {per_scale('equilibration_taps')})",
    )
    parser.add_argument(
        "--production",
        type=int,
        metavar="TAPS",
        help=f"taps of production (default: the scale's, {per_scale('production_taps')})",
    )
    parser.add_argument(
        "--save-every",
        type=int,
        metavar="TAPS",
        help=f"save a packing every this many production taps (default: the scale's, {per_scale('save_every')})",
    )
    parser.add_argument(
        "--replicas",
        type=int,
        help=f"independent chains per Γ (default: the scale's, {per_scale('replicas')})",
    )
    parser.add_argument(
        "--seed", type=int, help=f"seed of the chains and the discharges (default: {paper.PROTOCOL.seed})"
    )
    defaults = inspect.signature(StudySpec).parameters
    parser.add_argument(
        "--segment-taps", type=int, metavar="TAPS",
        help=f"taps per unit of work, a checkpoint after each (default: {defaults['segment_taps'].default})",
    )  # fmt: skip
    parser.add_argument(
        "--discharge-batch", type=int, metavar="PACKINGS",
        help=f"packings per unit of discharges (default: {defaults['discharge_batch'].default})",
    )  # fmt: skip


def _print_config(args: argparse.Namespace) -> int:
    from . import __version__

    spec = spec_from_args(args)
    header = [
        f"# A granjam study (granjam {__version__}, study key {spec.key}). Run or resume it with",
        "#     granjam reproduce --config FILE.toml --out FOLDER",
        "# where options given explicitly override the file's values. A field left out takes",
        "# granjam's default (the paper's); lengths are in disk diameters.",
    ]
    print(spec.to_toml(header), end="")
    return 0


def _executor(args: argparse.Namespace) -> str:
    """Where the units will run, with ``--cluster``/``--scheduler`` checked (not yet
    started or reached)."""
    if not (args.cluster or args.scheduler):
        from .threads import get_num_threads, threads_for

        threads = threads_for(args.threads)
        if threads:
            return f"this process, {threads} thread(s)"
        # 0 (given, or the default) is one per core (docs/reference/limits.md): said, with the count.
        if args.threads == 0:
            return f"this process, {os.cpu_count() or 1} thread(s) (--threads 0: one per core)"
        return f"this process, {get_num_threads()} thread(s) (one per core)"
    if args.cluster and args.scheduler:
        raise ValueError("give --cluster or --scheduler, not both")
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise ValueError("--cluster and --scheduler need Dask: pip install 'granjam[dask]'") from None
    if args.scheduler:
        return f"the Dask scheduler {args.scheduler}"
    kind, _, count = args.cluster.partition(":")
    if kind != "local" or not count.isdigit() or int(count) < 1:
        raise ValueError(f"--cluster takes local:N (N worker processes), got {args.cluster!r}")
    return f"a Dask LocalCluster of {int(count)} worker processes"


def _client(args: argparse.Namespace):
    """The Dask client of ``--cluster local:N`` or ``--scheduler ADDRESS`` (or None)."""
    if not (args.cluster or args.scheduler):
        return None, None
    from distributed import Client, LocalCluster

    if args.scheduler:
        try:
            # A scheduler that does not answer in 10 s is named in one line, not a traceback.
            return Client(args.scheduler, timeout="10s"), None
        except (OSError, TimeoutError, ValueError) as exc:
            raise ValueError(f"cannot reach the Dask scheduler {args.scheduler!r}: {exc}") from None
    count = int(args.cluster.partition(":")[2])
    cluster = LocalCluster(n_workers=count, threads_per_worker=1, processes=True, dashboard_address=None)
    return Client(cluster), cluster


def _plan(spec, folder: Path, recorded: int | None, executor: str) -> list[str]:
    """What a study will do, for ``--dry-run``."""
    p = spec.protocol
    presets = f" = preset {' = '.join(spec.model.presets)}" if spec.model.presets else ""
    per_gamma = p.packings * len(spec.openings)
    taps = len(spec.gammas) * p.replicas * (p.total_taps + 1)
    state = "new" if recorded is None else f"resumes: {recorded} of {spec.units()} units recorded"
    flows = spec.flows
    said_flows = (
        []
        if flows is None
        else [
            f"  flows per Γ: {len(spec.sequences())} sequence(s) of {flows.avalanches} avalanches (from "
            + ("every packing" if flows.every == 1 else f"packings 0, {flows.every}, {2 * flows.every}, ...")
            + f", through each opening), unjam = {flows.unjam}, refill = {flows.refill}, segments of {flows.segment}"
            + ("" if flows.disks is None else f", each stopped at {flows.disks} disks out")
        ]
    )
    return [
        f"study {folder} ({state}): {spec.described_scale} scale, study key {spec.key}",
        f"  model {spec.model!r}{presets} (key {spec.model.key}), discharges at δ = {spec.model.discharge_step:g}",
        f"  {len(spec.gammas)} Γ: {' '.join(f'{g:g}' for g in spec.gammas)}",
        f"  openings D = {' '.join(f'{d:g}' for d in spec.apertures)} in a box {spec.scene.width:g} wide{_fixed_bodies_said(spec.scene)}, N = {p.n}",
        f"  per Γ: {p.replicas} chain(s) of {p.equilibration_taps} + {p.production_taps} taps, a packing every "
        f"{p.save_every} ({p.packings} packings), {per_gamma} discharges",
        *said_flows,
        f"  in all: {taps} deposits and taps, {per_gamma * len(spec.gammas)} discharges, {spec.units()} units "
        f"(segments of {spec.segment_taps} taps, batches of {spec.discharge_batch} packings)",
        f"  on {executor}",
        "dry run: nothing was written",
    ]


def _fixed_bodies_said(scene) -> str:
    """The scene's fixed bodies as the plan says them: " with 2 walls and 1 obstacle" (and
    its polygons: " and 1 polygon")."""
    parts = [
        f"{n} {name}{'s' if n > 1 else ''}"
        for n, name in (
            (len(scene.walls), "wall"),
            (len(scene.obstacles), "obstacle"),
            (len(scene.polygons), "polygon"),
        )
        if n
    ]
    return f" with {' and '.join(parts)}" if parts else ""


def _recorded_streams(spec, folder: Path, args: argparse.Namespace):
    """``spec`` with the discharge-stream scheme of the study recorded in ``folder``, when
    that study differs from ``spec`` in the scheme only: a folder written before the
    streams by identity (0.2) continues as it began, bit for bit, when the same command
    is run again, rather than being refused."""
    from .study.runner import _record_of
    from .study.spec import StudySpec

    record = _record_of(folder) if folder.is_dir() else None
    if record is None:
        return spec
    # A study recorded before labels described their values continues under its label.
    spec = spec.with_recorded_label(StudySpec.from_dict(record["spec"]))
    recorded = StudySpec.from_dict(record["spec"]).discharge_streams
    if recorded == spec.discharge_streams:
        return spec
    adopted = spec.replace(discharge_streams=recorded)
    if StudySpec.from_dict(record["spec"]).key != adopted.key:
        return spec  # it differs in more than the scheme: check_folder names the differences
    if not args.quiet:
        print(f"{folder}: recorded with discharge streams {recorded!r}; it continues with them", flush=True)
    return adopted


def _reproduce(args: argparse.Namespace) -> int:
    from .study import run_study
    from .study.runner import check_folder

    # The whole job, then its outputs, then where it runs: before any work.
    spec = spec_from_args(args)
    folder = Path(args.out)
    parent = folder.absolute().parent
    if not parent.is_dir():
        # The study's folder is made, not its parents: a typo in the path would otherwise
        # start hours of work in a tree of new folders nobody meant.
        what = f"{folder.parent} is not a folder" if parent.exists() else f"the folder {folder.parent} does not exist"
        raise ValueError(f"--out {args.out}: {what} (only the study's own folder is created)")
    spec = _recorded_streams(spec, folder, args)
    recorded = check_folder(folder, spec)
    executor = _executor(args)
    if args.dry_run:
        print("\n".join(_plan(spec, folder, recorded, executor)))
        return 0
    if not args.quiet:
        presets = f" = preset {' = '.join(spec.model.presets)}" if spec.model.presets else ""
        print(
            f"study {folder}: {spec.described_scale} scale, model {spec.model!r}{presets} (key {spec.model.key}), "
            f"study key {spec.key}, {spec.units()} units",
            flush=True,
        )
    client, cluster = _client(args)
    start = time.perf_counter()
    _begin(args)
    try:
        run_study(
            folder, spec, threads=args.threads, client=client, progress=False if args.quiet else None,
            verbose=args.verbose,
        )  # fmt: skip
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    if args.quiet:
        return _report(args, quiet=True)
    print(f"done in {time.perf_counter() - start:.0f} s", flush=True)
    return _report(args)


# -- granjam report, verify, animate, model ------------------------------------------


def _report(args: argparse.Namespace, quiet: bool = False) -> int:
    """Write the report of the study in ``args.out`` and print it (unless ``quiet``); a
    report whose files could not be written is said on stderr, with exit status
    :data:`EXIT_NOT_WRITTEN`: its tables are printed, but nothing was saved."""
    import warnings

    from . import reproduce

    with warnings.catch_warnings():
        # Said once, below, as the command's error (not also as a warning).
        warnings.filterwarnings("ignore", message=".*the report's files were not written", category=RuntimeWarning)
        result = reproduce.report(
            args.out,
            formats=tuple(getattr(args, "formats", None) or ("png",)),
            figure_style=getattr(args, "figures", None) or "study",
        )
    if not quiet:
        print(result.text)
        if result.html is not None:
            print(f"report: {result.html} (figures embedded) and {result.markdown}")
    error = getattr(result, "error", None)
    if error:
        sys.stdout.flush()
        print(f"{args.command_parser.prog}: error: {' '.join(error.split())}", file=sys.stderr)
        return EXIT_NOT_WRITTEN
    return 0


def _verify(args: argparse.Namespace) -> int:
    """``granjam verify``: the folder's check (and repair) as lines; status 0 when it is
    sound, 1 when something is left (named, with what to do)."""
    from .study import verify

    check = verify(args.out, repair=args.repair)
    print("\n".join(check.lines()))
    return 0 if check.sound else 1


def _animate(args: argparse.Namespace) -> int:
    import granjam
    from granjam.study import StudyFileError

    def fail(message: str, code: int = 2) -> int:
        print(f"granjam animate: error: {message}", file=sys.stderr)
        return code

    # Everything the command is given is checked before any simulation runs.
    check_animation_file(args.out)
    if args.every < 1:
        return fail(f"--every must be >= 1, got {args.every}")
    if args.study:
        fresh = {"--model": args.model, "--set": args.set, "--delta": args.delta, "--seed": args.seed,
                 "--n": args.n, "--width": args.width, "--taps": args.taps}  # fmt: skip
        given = [flag for flag, value in fresh.items() if value is not None]
        if given:
            return fail(
                f"--study replays the study's own discharge (its packing, model and seed); {', '.join(given)} "
                "make a fresh packing, without --study"
            )
        if args.flow is not None or args.avalanche is not None:
            return _animate_avalanche(args, fail)
        if args.row is not None and (args.gamma, args.index, args.aperture) != (None, None, None):
            return fail("name the discharge by --row, or by --gamma, --index and --aperture, not both")
        try:
            study = granjam.load(args.study)
            replayed = granjam.animation.replay(
                study, args.row, gamma=args.gamma, index=args.index, aperture=args.aperture, every=args.every
            )
        except (FileNotFoundError, StudyFileError, ValueError) as exc:
            return fail(f"{args.study}: {exc}")
        _begin(args)
        print(replayed.describe())
        if replayed.differences:
            return fail(f"the replay is not the recorded discharge: {'; '.join(replayed.differences)}", code=1)
        frames = replayed.frames
    else:
        if args.row is not None or args.index is not None:
            return fail("--row and --index name a discharge of a study: give --study")
        if args.flow is not None or args.avalanche is not None:
            return fail("--flow and --avalanche name an avalanche of a study's flow sequence: give --study")
        n, width, taps, seed = (
            400 if args.n is None else args.n, 12.0 if args.width is None else args.width,
            5 if args.taps is None else args.taps, 0 if args.seed is None else args.seed,
        )  # fmt: skip
        model = model_from_args(args)
        _begin(args)
        try:
            packing = granjam.deposit(granjam.random_initial(n, width, seed=seed), width, model, seed)
            for k in range(taps):
                packing = granjam.tap(
                    packing, 1.0 if args.gamma is None else args.gamma, model=model, seed=seed + 1 + k
                )
            aperture = 2.5 if args.aperture is None else args.aperture
            frames = granjam.animation.discharge_frames(packing, aperture, model=model, seed=seed, every=args.every)
        except (TypeError, ValueError) as exc:
            return fail(str(exc))
    path = granjam.animation.animate_discharge(frames, args.out, fps=args.fps, window=args.window)
    s = frames.discharge.avalanche_size
    print(f"{len(frames)} frames, s = {s}{' (jammed)' if frames.discharge.jammed else ''} -> {path}")
    return 0


def _animate_avalanche(args: argparse.Namespace, fail) -> int:
    """``granjam animate --study DIR --flow GAMMA PACKING ITEM --avalanche I``: one
    avalanche of a study's flow sequence, replayed and checked against the study's table
    (:func:`granjam.animation.replay_avalanche`)."""
    import granjam
    from granjam.study import StudyFileError

    if args.flow is None or args.avalanche is None:
        return fail("an avalanche of a flow sequence is named by --flow GAMMA PACKING ITEM and --avalanche I, both")
    given = [flag for flag, value in (("--row", args.row), ("--gamma", args.gamma), ("--index", args.index),
                                      ("--aperture", args.aperture)) if value is not None]  # fmt: skip
    if given:
        return fail(f"{', '.join(given)} name a discharge of the study; --flow names the sequence, not both")
    gamma, packing, item = args.flow
    try:
        packing, item = _whole(packing, "--flow PACKING"), _whole(item, "--flow ITEM")
        replayed = granjam.animation.replay_avalanche(
            granjam.load(args.study), args.avalanche, gamma=float(gamma), packing=packing, item=item, every=args.every
        )
    except (FileNotFoundError, StudyFileError, TypeError, ValueError) as exc:
        return fail(f"{args.study}: {exc}")
    _begin(args)
    print(replayed.describe())
    if replayed.differences:
        return fail(f"the replay is not the recorded avalanche: {'; '.join(replayed.differences)}", code=1)
    if replayed.frames is None:
        return fail(
            f"avalanche {args.avalanche}: the study's model moves disks in random order, which has no sweeps to "
            "snapshot (its replay above is checked)",
            code=1,
        )
    frames = replayed.frames
    path = granjam.animation.animate_discharge(frames, args.out, fps=args.fps, window=args.window)
    s = frames.discharge.avalanche_size
    print(f"{len(frames)} frames, s = {s}{' (jammed)' if frames.discharge.jammed else ''} -> {path}")
    return 0


def _whole(text: str, name: str) -> int:
    """A whole number of the command line, or a ValueError naming the option."""
    try:
        value = int(text)
    except ValueError:
        raise ValueError(f"{name} must be a whole number, got {text!r}") from None
    return value


def _print_scene(args: argparse.Namespace) -> int:
    from . import paper
    from ._config import obstacle_tables, opening_tables, polygon_tables, value_lines, wall_tables
    from .scene import Scene

    def fail(message: str, code: int = 2) -> int:
        print(f"granjam scene: error: {message}", file=sys.stderr)
        return code

    width = paper.WIDTH if args.width is None else args.width
    obstacles: list[object] = [tuple(o) for o in args.obstacle or ()]
    obstacles += [_polygon_option(numbers) for numbers in args.polygon or ()]
    if args.hopper is None:
        if args.hopper_right is not None or args.opening is not None:
            return fail("--hopper-right and --opening shape a hopper: give --hopper ANGLE too")
        scene = Scene(width, obstacles=obstacles)
        what = "the box and its fixed obstacles"
    else:
        angle = args.hopper if args.hopper_right is None else (args.hopper, args.hopper_right)
        try:
            scene = Scene.hopper(
                angle, opening=2.5 if args.opening is None else args.opening, width=width, obstacles=obstacles
            )
        except (TypeError, ValueError) as exc:
            return fail(str(exc))
        what = (
            f"a hopper of {args.hopper:g}{'' if args.hopper_right is None else f' and {args.hopper_right:g}'} degrees"
        )
    header = [
        f"# A granjam scene (key {scene.key}): {what}.",
        "# Read by 'granjam reproduce --scene FILE.toml'; lengths in disk diameters.",
        "",
    ]
    print(
        "\n".join(
            header
            + value_lines(scene, ["width"])
            + opening_tables(scene)
            + obstacle_tables(scene)
            + wall_tables(scene)
            + polygon_tables(scene)
        )
    )
    return 0


def _polygon_option(numbers: list[str]):
    """The :class:`granjam.Polygon` of one ``--polygon X1 Y1 X2 Y2 ...``: the numbers
    taken in pairs as its vertices, in order. A ValueError names the option and what is
    wrong (a word that is no number, an odd count, fewer than three vertices); the
    polygon's own checks (and the scene's) name the rest."""
    from .scene import Polygon

    said = " ".join(numbers)
    said = said if len(said) <= 60 else said[:57] + "..."
    values = []
    for i, text in enumerate(numbers):
        try:
            values.append(float(text))
        except ValueError:
            axis = "xy"[i % 2]
            raise ValueError(
                f"--polygon {said}: {text[:20]!r} is not a number (the {axis} of vertex {i // 2})"
            ) from None
    if len(values) % 2:
        raise ValueError(
            f"--polygon {said}: {len(values)} numbers, an odd count: a polygon is its vertices X1 Y1 X2 Y2 ... in pairs"
        )
    if len(values) < 6:
        raise ValueError(f"--polygon {said}: {len(values) // 2} vertices, and a polygon has at least 3")
    return Polygon(list(zip(values[::2], values[1::2])))


def _print_model(args: argparse.Namespace) -> int:
    from ._config import value_lines

    model = model_from_args(args)
    header = [
        f"# A granjam model (key {model.key}): every rule and numerical choice of the dynamics.",
        "# Read by --model FILE.toml; a field left out takes its default. Lengths in disk diameters.",
        "",
    ]
    print("\n".join(header + value_lines(model)))
    return 0


# -- main: the one place errors become one line ---------------------------------------


def _begin(args: argparse.Namespace) -> None:
    """Mark the start of a command's work. Everything the user gave has been checked by
    now, so a ValueError or TypeError from here on is a bug of granjam and keeps its
    traceback; a damaged or locked study and a failing disk stay one line."""
    args.began = True


def _message(exc: BaseException) -> str:
    """The exception as one line (the options a study's message is about are named where
    the study is made, :func:`_naming_options`)."""
    if isinstance(exc, OSError) and exc.filename is not None and exc.strerror:
        text = f"{exc.filename}: {exc.strerror}"
    else:
        text = str(exc) or type(exc).__name__
    return " ".join(text.split())  # one line


def _closed_pipe() -> int:
    # The reader of stdout went away (`granjam reproduce ... | head -3`). Pointing stdout at
    # /dev/null keeps Python's flush at exit from reporting the broken pipe again (the way
    # the Python documentation gives: "Note on SIGPIPE" in the signal module).
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # stdout is not a file (a test's capture)
        pass
    return EXIT_CLOSED_PIPE


def main(argv: list[str] | None = None) -> int:
    """Run ``granjam ARGS`` and return its exit status: 0, 1 when the report's files could
    not be written, 2 for a user's mistake (one line on stderr), 130 after Ctrl-C, 141
    when stdout was closed."""
    from .study import StudyFileError
    from .study.runner import StudyInterrupted

    args = build_parser().parse_args(argv)
    prog = args.command_parser.prog
    try:
        status = args.run(args)
        sys.stdout.flush()  # here, where a closed pipe is caught, not at exit
        return status
    except StudyInterrupted as exc:
        print(f"{prog}: interrupted: {exc}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        return _closed_pipe()
    except (ValueError, TypeError, OSError) as exc:
        if getattr(args, "began", False) and not isinstance(exc, (StudyFileError, OSError)):
            raise
        print(f"{prog}: error: {_message(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except SystemExit as exc:
        if not isinstance(exc.code, str):
            raise
        print(f"{prog}: error: {_message(exc)}", file=sys.stderr)
        return EXIT_USAGE


def build_parser() -> argparse.ArgumentParser:
    """The ``granjam`` command line: one subcommand per task."""
    from . import __version__, paper

    parser = _Parser(prog="granjam", description=DESCRIPTION, formatter_class=_Help)
    parser.add_argument("--version", action="version", version=f"granjam {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    fmt = _Help
    demo = sub.add_parser(
        "demo",
        help="deposit disks from a random placement, print time and packing fraction, save a picture",
        formatter_class=fmt,
    )
    demo.add_argument("--n", type=int, default=paper.PROTOCOL.n, help="number of disks")
    demo.add_argument("--width", type=float, default=paper.WIDTH, help="box width, in diameters")
    add_model_options(demo)
    demo.add_argument("--seed", type=int, default=0, help="seed of the random streams")
    demo.add_argument(
        "--out", default="packing.png", help="the picture's file; its suffix names the format (.png, .pdf, .svg, ...)"
    )
    demo.set_defaults(run=_demo)

    rep = sub.add_parser(
        "reproduce",
        help="the paper's study: steady states, discharges, Table 1 and figures; resumable (rerun the same command)",
        formatter_class=fmt,
    )
    rep.add_argument("--out", default="granjam-study", help="the study's folder (created, or resumed)")
    add_study_options(rep)
    rep.add_argument("--threads", type=int, help="threads of the local executor (default: one per core)")
    rep.add_argument(
        "--cluster", metavar="local:N",
        help="run the units on a Dask LocalCluster of N worker processes (default: in this process, on --threads)",
    )  # fmt: skip
    rep.add_argument(
        "--scheduler", metavar="ADDRESS",
        help="run the units on an existing Dask scheduler, whose workers share the folder (default: none)",
    )  # fmt: skip
    rep.add_argument("--formats", nargs="+", default=["png"], choices=["png", "svg", "pdf"], help="figure formats")
    rep.add_argument("--figures", **FIGURES_OPTION)
    rep.add_argument(
        "--dry-run", action="store_true",
        help="check everything (options, folder, executor) and print the plan (units, taps, discharges); write nothing",
    )  # fmt: skip
    talk = rep.add_mutually_exclusive_group()
    talk.add_argument(
        "-v", "--verbose", action="store_true",
        help="print each line of the folder's study.log (a unit done: its time, host and pid; start, resume, stop)",
    )  # fmt: skip
    talk.add_argument("--quiet", action="store_true", help="print nothing but errors (the files are written as usual)")
    rep.set_defaults(run=_reproduce)
    conf = sub.add_parser(
        "config",
        help="print a study as a commented TOML file (the default study, or the one the options make)",
        formatter_class=fmt,
    )
    add_study_options(conf)
    conf.set_defaults(run=_print_config)
    ani = sub.add_parser(
        "animate",
        help="a GIF or MP4 of one discharge: the opening, the bulk arches, the moving disks and the blocking arch",
        formatter_class=fmt,
    )
    ani.add_argument("--out", default="discharge.gif", help="the file to write (.gif, or .mp4 with ffmpeg)")
    ani.add_argument(
        "--study", default=None,
        help="replay exactly a discharge of this study folder (its packing, model, seed and stream), named by --row "
        "or by --gamma, --index and --aperture; the replay is checked against the study's table",
    )  # fmt: skip
    ani.add_argument(
        "--row", type=int, default=None,
        help="with --study: the row of the study's discharges table (granjam.load(DIR).discharges)",
    )  # fmt: skip
    ani.add_argument(
        "--gamma", type=float, default=None,
        help="tap intensity Γ: of the study's discharge (needed if it has several), or of the fresh taps (1.0)",
    )  # fmt: skip
    ani.add_argument("--index", type=int, default=None, help="with --study: the packing's index at that Γ (0)")
    ani.add_argument(
        "--aperture", type=float, default=None,
        help="opening width D, in diameters: of the study's discharge (needed if it has several), or 2.5",
    )  # fmt: skip
    ani.add_argument(
        "--flow", nargs=3, metavar=("GAMMA", "PACKING", "ITEM"), default=None,
        help="with --study and --avalanche: the flow sequence of the study from packing PACKING (its index at Γ) of "
        "GAMMA through opening ITEM (its index in the study's openings); its avalanche is replayed exactly and "
        "checked against the study's avalanches table",
    )  # fmt: skip
    ani.add_argument("--avalanche", type=int, default=None, help="with --flow: the avalanche's index in the sequence")
    ani.add_argument("--n", type=int, default=None, help="disks of a fresh packing (400)")
    ani.add_argument("--width", type=float, default=None, help="box width of a fresh packing, in diameters (12)")
    ani.add_argument("--taps", type=int, default=None, help="taps of a fresh packing before the discharge (5)")
    ani.add_argument("--every", type=int, default=20, help="sweeps between frames")
    ani.add_argument("--fps", type=int, default=15, help="frames per second")
    ani.add_argument("--window", type=float, default=8.0, help="height shown above the base, in diameters")
    ani.add_argument("--seed", type=int, default=None, help="seed of a fresh packing and its discharge (0)")
    add_model_options(ani)
    ani.set_defaults(run=_animate)
    sce = sub.add_parser(
        "scene",
        help="print a scene as commented TOML (the paper's box, with --width, --obstacle, --polygon and --hopper "
        "changes)",
        formatter_class=fmt,
    )
    sce.add_argument("--width", type=float, help=f"box width, in diameters (default: {paper.WIDTH}, the paper's)")
    sce.add_argument(
        "--obstacle", type=float, nargs=3, action="append", metavar=("X", "Y", "R"),
        help="a fixed circular obstacle of radius R centred at (X, Y), in diameters; repeat for more (default: none)",
    )  # fmt: skip
    sce.add_argument(
        "--polygon", nargs="+", action="append", metavar=("X1 Y1 X2 Y2 X3 Y3", "X Y"),
        help="a fixed polygonal obstacle or insert: its vertices X1 Y1 X2 Y2 X3 Y3 ... in order (at least 3, "
        "convex or not, either orientation), in diameters; repeat for more (default: none)",
    )  # fmt: skip
    sce.add_argument(
        "--hopper", type=float, metavar="ANGLE",
        help="a hopper: two inclined walls at ANGLE degrees from the horizontal, from the opening's edges up to the "
        "box's walls (90: the flat silo; default: none, the box)",
    )  # fmt: skip
    sce.add_argument(
        "--hopper-right",
        type=float,
        metavar="ANGLE",
        help="the right wall's angle of an asymmetric hopper (default: --hopper's)",
    )
    sce.add_argument("--opening", type=float, metavar="D", help="the hopper's opening, in diameters (default: 2.5)")
    sce.set_defaults(run=_print_scene)
    mod = sub.add_parser(
        "model",
        help="print a model as commented TOML (the defaults, or --model PRESET|FILE with --set changes)",
        formatter_class=fmt,
    )
    add_model_options(mod, delta=False)
    mod.set_defaults(run=_print_model)
    flo = sub.add_parser(
        "flow",
        help="one sequence of avalanches: flow until a jam, put the disks back, break the jam, flow on "
        "(granjam.flow); a progress bar, the avalanches' table as CSV or Parquet",
        formatter_class=fmt,
    )
    flo.add_argument("--n", type=int, default=300, help="disks in the silo")
    flo.add_argument("--width", type=float, default=None, help="box width, in diameters (default: 10, or --scene's)")
    flo.add_argument("--scene", default=None, help="the scene as TOML ('granjam scene' prints one; default: the box)")
    flo.add_argument(
        "--aperture", type=float, default=None,
        help="opening width D, centred (default: the --scene's openings, else 3)",
    )  # fmt: skip
    flo.add_argument("--unjam", choices=["remove", "blast", "tap"], default="remove", help="how a jam is broken")
    flo.add_argument(
        "--refill", choices=["recirculate", "continuous", "none"], default="recirculate",
        help="put the disks out back above the free surface between avalanches, or each the moment it leaves "
        "while the silo flows (continuous: needs --disks), or let the silo empty",
    )  # fmt: skip
    flo.add_argument(
        "--avalanches", type=int, default=None, help="stop after this many (default: 100, or none with --disks)"
    )
    flo.add_argument(
        "--disks", type=int, default=None,
        help="stop once this many disks are out (with --refill continuous the openings close at it; default: none)",
    )  # fmt: skip
    flo.add_argument(
        "--remove", choices=["over_opening", "lowest", "arch"], default="over_opening",
        help="with --unjam remove: the lowest disk over the opening, the arch's lowest disk, or the whole arch",
    )  # fmt: skip
    flo.add_argument(
        "--blast-radius", type=float, default=None,
        help="with --unjam blast: the jet's region about the lowest disk over the opening (default: 1.5)",
    )  # fmt: skip
    flo.add_argument(
        "--blast-strength", type=float, default=1.0,
        help="with --unjam blast: the probability that the jet lifts each disk of its region",
    )  # fmt: skip
    flo.add_argument("--gamma", type=float, default=1.0, help="with --unjam tap: the tap's Γ")
    flo.add_argument("--taps", type=int, default=0, help="taps of the fresh deposit before the flow")
    flo.add_argument("--tap-gamma", type=float, default=1.0, help="Γ of those taps")
    add_model_options(flo)
    flo.add_argument("--seed", type=int, default=0, help="seed of the deposit and of every stream of the flow")
    flo.add_argument("--out", default=None, help="write the avalanches' table here (.csv or .parquet; default: none)")
    flo.add_argument(
        "--progress", action="store_true",
        help="draw the progress bar even when stderr is not a terminal (default: on a terminal only)",
    )  # fmt: skip
    flo.add_argument("--quiet", action="store_true", help="print nothing but errors, draw no bar")
    flo.set_defaults(run=_flow)
    r = sub.add_parser(
        "report", help="tables and figures of a study folder written by 'reproduce'", formatter_class=fmt
    )
    # The folder is STUDY in the help; its attribute stays `out`, the name reproduce gives it.
    r.add_argument("out", metavar="STUDY", help="the study's folder")
    r.add_argument("--formats", nargs="+", default=["png"], choices=["png", "svg", "pdf"], help="figure formats")
    r.add_argument("--figures", **FIGURES_OPTION)
    r.set_defaults(run=_report)
    ver = sub.add_parser(
        "verify",
        help="check every file of a study folder against its manifest; --repair rebuilds a lost or damaged manifest "
        "from the files (status 1 while something is left to do)",
        formatter_class=fmt,
    )
    ver.add_argument("out", metavar="STUDY", help="the study's folder")
    ver.add_argument(
        "--repair", action="store_true",
        help="rebuild the records of the units whose files prove what they are (checksums, study key, name, rows); "
        "the rest is named, for the study's command to run again",
    )  # fmt: skip
    ver.set_defaults(run=_verify)
    for listed in sub._choices_actions:
        command = sub.choices[listed.dest]
        # main() names the command in its one-line errors.
        command.set_defaults(command_parser=command)
        text = DESCRIPTIONS.get(listed.dest, listed.help[0].upper() + listed.help[1:] + ".")
        command.description = command.description or textwrap.fill(text, 88)
    return parser


if __name__ == "__main__":
    sys.exit(main())
