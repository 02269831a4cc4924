"""Brat standoff: reading gold `.ann` files (entities and relations) and writing predicted entities.

`T` lines (entities) are read and written; `E` and `R` lines are read as `Relation`s
(`parse_relations`); `A` and `#` lines are skipped. Offsets are character offsets into the `.txt` as given, end exclusive. Discontinuous
spans (`Type 0 5;9 12`) are read as the span from the first start to the last end.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import NamedTuple

from protoact.errors import InputFileError


class Entity(NamedTuple):
    type: str
    start: int
    end: int
    text: str


def parse_ann(content: str, text: str | None = None, *, source: str = "<ann>") -> list[Entity]:
    """Entities of an `.ann` file's content; with `text`, each span is checked against it."""
    entities = []
    for number, line in enumerate(content.splitlines(), 1):
        if not line.startswith("T"):
            continue
        fields = line.split("\t", 2)
        try:
            entity_type, spans = fields[1].split(" ", 1)
            pieces = [tuple(int(x) for x in piece.split()) for piece in spans.split(";")]
            start, end = pieces[0][0], pieces[-1][1]
        except (IndexError, ValueError):
            raise InputFileError(f"line {number}: not a brat entity line: {line[:60]!r}", source=source) from None
        if not 0 <= start < end or (text is not None and end > len(text)):
            raise InputFileError(f"line {number}: span {start}-{end} is outside the text", source=source)
        surface = text[start:end] if text is not None else (fields[2] if len(fields) > 2 else "")
        entities.append(Entity(entity_type, start, end, surface))
    return entities


def read_ann(path: Path, text: str | None = None) -> list[Entity]:
    return parse_ann(Path(path).read_text(encoding="utf-8"), text, source=str(path))


def format_ann(entities: Iterable[Entity]) -> str:
    """`T` lines, numbered in text order; line breaks or tabs inside an entity's text become spaces."""
    lines = []
    for number, e in enumerate(sorted(entities, key=lambda e: (e.start, e.end, e.type)), 1):
        surface = e.text.replace("\r", " ").replace("\n", " ").replace("\t", " ")
        lines.append(f"T{number}\t{e.type} {e.start} {e.end}\t{surface}\n")
    return "".join(lines)


def write_ann(path: Path, entities: Iterable[Entity]) -> None:
    Path(path).write_text(format_ann(entities), encoding="utf-8")


class Relation(NamedTuple):
    """A typed link from a head entity to an argument (brat `E` roles and `R` relations alike).

    For an event (`E` line) the head is the Action trigger and the argument a role filler (role name
    without its number: Acts-on2 -> Acts-on); for an `R` line the head is Arg1 and the argument Arg2.
    """

    type: str
    head: Entity
    argument: Entity


def parse_relations(content: str, text: str | None = None, *, source: str = "<ann>") -> list[Relation]:
    """The relations of an `.ann` file's content (links to unknown ids are skipped)."""
    entities = {}
    for line in content.splitlines():
        if line.startswith("T"):
            entities[line.split("\t", 1)[0]] = parse_ann(line, text, source=source)[0]
    triggers = {}
    events = []
    for line in content.splitlines():
        if line.startswith("E"):
            event_id, _, body = line.partition("\t")
            parts = [p.split(":", 1) for p in body.split() if ":" in p]
            if parts:
                triggers[event_id] = parts[0][1]
                events.append(parts)
    relations = []
    for parts in events:
        head = entities.get(parts[0][1])
        for role, target in parts[1:]:
            argument = entities.get(triggers.get(target, target))
            if head is not None and argument is not None:
                relations.append(Relation(role.rstrip("0123456789"), head, argument))
    for line in content.splitlines():
        if line.startswith("R"):
            fields = line.split("\t")[1].split() if "\t" in line else []
            if len(fields) == 3:
                args = dict(f.split(":", 1) for f in fields[1:] if ":" in f)
                head = entities.get(triggers.get(args.get("Arg1", ""), args.get("Arg1", "")))
                argument = entities.get(triggers.get(args.get("Arg2", ""), args.get("Arg2", "")))
                if head is not None and argument is not None:
                    relations.append(Relation(fields[0], head, argument))
    return relations
