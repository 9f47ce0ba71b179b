"""Commented TOML of the job's values (``granjam model``, ``granjam config`` and a study
folder's ``study.toml``).

Every comment comes from a source the code already has, never from a second list: a
field's meaning and unit from the "Parameters" section of its class's NumPy docstring
(:func:`field_docs`), and a rule's choices from the core (:data:`granjam.model.CHOICES`).
Comments change nothing in what the file reads back as: TOML ignores them.
"""

from __future__ import annotations

import inspect
import json
import math
import re
import sys
import textwrap
from collections.abc import Iterable, Mapping
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "MAX_TOML_DEPTH",
    "comment",
    "field_docs",
    "flow_lines",
    "load_toml",
    "read_toml",
    "refuse_empty_study",
    "toml_depth",
    "study_toml",
    "toml_line",
    "toml_literal",
    "value_lines",
]

WIDTH = 88
"""The width comments are wrapped to."""

_ROLE = re.compile(r":(?:func|class|data|meth|attr|mod):`~?([^`]+)`")
_LITERAL = re.compile(r"``([^`]+)``")


def field_docs(cls: type) -> dict[str, str]:
    """Each parameter's description in the "Parameters" section of ``cls``'s NumPy
    docstring, by name, as one paragraph with the reST roles and literals turned into
    plain text (``a, b : int`` gives both names the same text)."""
    doc = inspect.cleandoc(cls.__doc__ or "")
    module = inspect.getmodule(cls)
    lines = doc.splitlines()
    try:
        start = next(i for i in range(len(lines) - 1) if lines[i] == "Parameters" and set(lines[i + 1]) == {"-"})
    except StopIteration:
        return {}
    out: dict[str, str] = {}
    names: list[str] = []
    text: list[str] = []

    def close() -> None:
        for name in names:
            out[name] = _plain(" ".join(text), module)

    for i in range(start + 2, len(lines)):
        line = lines[i]
        if line and not line.startswith(" "):
            if i + 1 < len(lines) and lines[i + 1] and set(lines[i + 1]) == {"-"}:
                break  # the next section
            close()
            names = [n.strip().lstrip("*") for n in line.partition(" : ")[0].split(",")]
            text = []
        elif line.strip():
            text.append(line.strip())
    close()
    return out


def _plain(text: str, module: object) -> str:
    # Roles name what they point to; a literal that names a number of the class's module
    # (``MAX_MC_LOOPS``) is given its value, so that the file says the bound itself.
    text = _ROLE.sub(lambda m: m.group(1), text)

    def literal(m: re.Match) -> str:
        name = m.group(1)
        value = getattr(module, name, None) if name.isidentifier() else None
        number = isinstance(value, (int, float)) and not isinstance(value, bool)
        return f"{name} = {value}" if number else name

    return _LITERAL.sub(literal, text)


def comment(text: str, indent: str = "") -> list[str]:
    """``text`` as ``# `` comment lines wrapped to :data:`WIDTH`."""
    return [f"{indent}# {line}" for line in textwrap.wrap(text, WIDTH - 2 - len(indent), break_on_hyphens=False)] or [
        f"{indent}#"
    ]


def toml_literal(value: Any) -> str:
    """A TOML literal of a plain value (number, string, bool, list or mapping of them)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k} = {toml_literal(v)}" for k, v in value.items()) + "}"
    if isinstance(value, Iterable):
        return "[" + ", ".join(toml_literal(v) for v in value) + "]"
    raise TypeError(f"no TOML literal for {type(value).__name__}")


def toml_line(name: str, value: Any, doc: str | None, choices: Iterable[str] | None = None) -> list[str]:
    """One field: its comment (``doc``, then its choices), then ``name = value``; a field
    that is ``None`` is a commented-out line (TOML has no null: leaving it out is None)."""
    lines = comment(doc) if doc else []
    if choices:
        lines.append(f"# choices: {', '.join(json.dumps(c) for c in choices)}")
    lines.append(f"# {name} = (not set)" if value is None else f"{name} = {toml_literal(value)}")
    return lines


def value_lines(value: Any, fields: Iterable[str] | None = None) -> list[str]:
    """The fields of one of the job's values (a :class:`granjam.Model`,
    :class:`granjam.Protocol` or :class:`granjam.Scene`), each with its comment, a blank
    line between fields. ``fields`` chooses and orders them (default: all)."""
    from .model import CHOICES, Model

    docs = field_docs(type(value))
    data = value.to_dict()
    out: list[str] = []
    # Every field, those a value leaves out of its dict when unset (a protocol's sizes)
    # as commented-out lines, so that a printed value shows what can be set.
    for name in fields if fields is not None else value.field_names():
        if out:
            out.append("")
        choices = CHOICES.get(name) if isinstance(value, Model) else None
        out += toml_line(name, data.get(name), docs.get(name), choices)
    return out


MAX_TOML_DEPTH = 32
"""The deepest nesting granjam reads in a TOML document: open brackets and braces plus
the dots of a dotted key, at any point (a study file needs 4: ``[[scene.walls]]`` and
``a = [x, y]``). Deeper text is refused before it is parsed: Python's TOML parser
recurses into brackets (100 000 of them end in RecursionError) and builds a dotted key
in time and memory quadratic in its length (10 000 dots took 0.6 s and 400 MB; 100 000
were killed for want of memory; docs/reference/limits.md, "TOML")."""

_TOML_TOKEN = re.compile(r"""\"\"\"|'''|["'#\[\]{}.=,\n]""")
_STRING_END = {
    '"': re.compile(r'(?:[^"\\\n]|\\.)*"'),  # a basic string: escapes, no newline
    "'": re.compile(r"[^'\n]*'"),  # a literal string
    '"""': re.compile(r'(?:[^"\\]|\\.|"(?!""))*"""', re.DOTALL),  # multi-line basic
    "'''": re.compile(r"(?:[^']|'(?!''))*'''", re.DOTALL),  # multi-line literal
}


def toml_depth(text: str, limit: int = MAX_TOML_DEPTH) -> tuple[int, int]:
    """The nesting of a TOML document, as ``(depth, line)`` of its deepest point: open
    brackets and braces plus the dots of a dotted key (strings and comments skipped; a
    number adds at most one dot). The scan stops at the first point deeper than
    ``limit``, so that a hostile file costs no more than its first ``limit`` levels, and
    at text that stops being TOML (an unterminated string), which the parser names."""
    depth = dots = 0
    worst = (0, 1)
    line, pos, end = 1, 0, len(text)
    while pos < end:
        match = _TOML_TOKEN.search(text, pos)
        if match is None:
            break
        token, pos = match.group(), match.end()
        if token == "\n":
            line, dots = line + 1, 0
        elif token == "#":
            newline = text.find("\n", pos)
            pos = end if newline < 0 else newline
        elif token in _STRING_END:
            closed = _STRING_END[token].match(text, pos)
            if closed is None:
                break
            stop = closed.end()
            if len(token) == 3:  # a multi-line string may end in up to two more quotes
                while stop < end and stop - closed.end() < 2 and text[stop] == token[0]:
                    stop += 1
            line += text.count("\n", pos, stop)
            pos = stop
        elif token in "[{":
            depth, dots = depth + 1, 0
        elif token in "]}":
            depth, dots = max(0, depth - 1), 0
        elif token in "=,":
            dots = 0
        else:  # a dot: of a dotted key, or of a number
            dots += 1
        if depth + dots > worst[0]:
            worst = (depth + dots, line)
            if worst[0] > limit:
                break
    return worst


def load_toml(text: object, what: str) -> dict[str, Any]:
    """The mapping of a TOML document. Text that is not TOML, or that nests deeper than
    :data:`MAX_TOML_DEPTH` (refused before it is parsed, with the line and the field),
    is a ValueError naming ``what`` it should have been, never a RecursionError."""
    if not isinstance(text, str):
        raise TypeError(f"a TOML {what} is read from text, got {type(text).__name__}")
    depth, line = toml_depth(text)
    if depth > MAX_TOML_DEPTH:
        start = 0
        for _ in range(line - 1):
            start = text.find("\n", start) + 1
        field = text[start : start + 80].partition("=")[0].strip()[:40]
        raise ValueError(
            f"not a TOML {what}: line {line} (field {field!r}) nests more than {MAX_TOML_DEPTH} levels deep, "
            f'the most granjam reads (docs/reference/limits.md, "TOML")'
        )
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"not a TOML {what}: {exc}") from None
    except RecursionError:  # the scan above refuses such text first; never a RecursionError
        raise ValueError(f"not a TOML {what}: nested too deeply") from None


def refuse_empty_study(data: Mapping[str, Any], what: str) -> None:
    """Refuse a study file that sets no field (empty, only comments, or only empty
    tables): every field would take its default, which is the paper's whole study (1000 +
    5000 taps per Γ at eight Γ: 1.1 core-hours, measured 2026-12-17), started by a file
    that says nothing of it. A ValueError naming ``what``, saying how to write a study."""

    def sets_nothing(table: Mapping[str, Any]) -> bool:
        return all(isinstance(v, Mapping) and sets_nothing(v) for v in table.values())

    if sets_nothing(data):
        raise ValueError(
            f"{what} sets no field: with every field at its default it would be the paper's whole study (1000 + 5000 "
            "taps per Γ at 8 Γ, about 1.1 core-hours); write the study to run with 'granjam config > FILE' (the quick "
            "scale) or 'granjam config --scale paper > FILE' (the paper's), and edit it"
        )


def read_toml(text: object, what: str) -> dict[str, Any]:
    """The mapping of a TOML document (:func:`load_toml`); text that is not TOML is a
    ValueError naming ``what`` it should have been."""
    return load_toml(text, what)


def study_toml(spec: Any, header: Iterable[str] = ()) -> str:
    """A :class:`granjam.StudySpec` as a commented TOML document: the Γ list, the
    openings, the units and the scale label at the top, then the model, the scene and
    the protocol as tables. Centred openings are written as bare widths, so that an
    edited ``[scene] width`` keeps them in the middle."""
    from .study.spec import StudySpec

    docs = field_docs(StudySpec)
    lines = [*header]
    middle = spec.scene.width / 2
    centred = not spec.has_groups and all(o.center == middle for o in spec.openings)

    def item(o: Any) -> Any:
        # A group of openings opened at once is a list of them.
        if isinstance(o, tuple):
            return [{"width": x.width, "center": x.center} for x in o]
        return o.width if centred else {"width": o.width, "center": o.center}

    openings = [item(o) for o in spec.openings]
    top = {"gammas": list(spec.gammas), "openings": openings, "segment_taps": spec.segment_taps}
    top.update(discharge_batch=spec.discharge_batch, scale=spec.scale, discharge_streams=spec.discharge_streams)
    said = None
    for name, value in top.items():
        doc = docs.get(name)
        new = doc != said  # segment_taps and discharge_batch share one text: said once
        lines += ([""] if lines and new else []) + toml_line(name, value, doc if new else None)
        said = doc
    for name, fields in (("model", None), ("scene", ["width"]), ("protocol", None)):
        lines += ["", *comment(docs[name]), f"[{name}]"]
        lines += value_lines(getattr(spec, name), fields)
        if name == "scene":
            lines += obstacle_tables(spec.scene, "scene.obstacles") + wall_tables(spec.scene, "scene.walls")
            lines += polygon_tables(spec.scene, "scene.polygons")
    if spec.flows is not None:
        lines += ["", *comment(docs["flows"]), "[flows]", *flow_lines(spec.flows)]
    return "\n".join(lines) + "\n"


def flow_lines(flows: Any) -> list[str]:
    """The fields of a :class:`granjam.FlowSpec` (a study's ``[flows]`` table), each with
    its comment and, for the rules, their choices (the flow's own lists)."""
    from .flowing import REFILL_RULES, REMOVE_CHOICES, UNJAM_RULES

    choices = {"unjam": UNJAM_RULES, "refill": REFILL_RULES, "remove": REMOVE_CHOICES}
    docs = field_docs(type(flows))
    data = flows.to_dict()
    out: list[str] = []
    # A field recorded only when set (disks) is a commented-out line when it is not.
    for name in flows.field_names():
        out += ([""] if out else []) + toml_line(name, data.get(name), docs.get(name), choices.get(name))
    return out


def opening_tables(scene: Any, table: str = "openings") -> list[str]:
    """The openings of ``scene`` as commented ``[[table]]`` tables (none without them)."""
    if not scene.openings:
        return []
    lines = ["", *comment(field_docs(type(scene))["openings"])]
    for o in scene.openings:
        lines += [f"[[{table}]]", f"width = {o.width!r}", f"center = {o.center!r}"]
    return lines


def wall_tables(scene: Any, table: str = "walls") -> list[str]:
    """The walls of ``scene`` as commented ``[[table]]`` tables (none without them)."""
    if not scene.walls:
        return []
    lines = ["", *comment(field_docs(type(scene))["walls"])]
    for w in scene.walls:
        lines += [f"[[{table}]]", f"a = [{w.a[0]!r}, {w.a[1]!r}]", f"b = [{w.b[0]!r}, {w.b[1]!r}]"]
    return lines


def obstacle_tables(scene: Any, table: str = "obstacles") -> list[str]:
    """The obstacles of ``scene`` as commented ``[[table]]`` tables (none without them)."""
    if not scene.obstacles:
        return []
    lines = ["", *comment(field_docs(type(scene))["obstacles"])]
    for b in scene.obstacles:
        lines += [f"[[{table}]]", f"x = {b.x!r}", f"y = {b.y!r}", f"radius = {b.radius!r}"]
    return lines


def polygon_tables(scene: Any, table: str = "polygons") -> list[str]:
    """The polygons of ``scene`` as commented ``[[table]]`` tables, each its ``vertices``
    (none without them)."""
    if not scene.polygons:
        return []
    lines = ["", *comment(field_docs(type(scene))["polygons"])]
    for p in scene.polygons:
        lines += [f"[[{table}]]", "vertices = [" + ", ".join(f"[{x!r}, {y!r}]" for x, y in p.vertices) + "]"]
    return lines
