"""Annotated protocols (a `.txt` beside a brat `.ann`) as token sequences with BIO labels."""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from protoact.nlp.brat import Entity, Relation, parse_ann, parse_relations
from protoact.nlp.tokenize import Token, segments, tokenize

OUTSIDE = "O"


@dataclass(frozen=True)
class Document:
    name: str
    text: str
    entities: list[Entity]
    relations: list[Relation] = field(default_factory=list)


@dataclass(frozen=True)
class Sentence:
    """One segment of a document: its tokens and their gold labels."""

    document: str
    tokens: list[Token]
    labels: list[str]


def text_digest(text: str) -> str:
    """The first 16 hex digits of the SHA-256 of a protocol's text (UTF-8): how a model's meta.json
    records which texts it was trained on, so that a benchmark can tell a scored protocol it has seen."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def folder_label(folder: Path) -> str:
    """`wlp/train` for `.../wlp/train`: the data folder as meta.json names it."""
    folder = Path(folder).resolve()
    return f"{folder.parent.name}/{folder.name}"


def read_folder(folder: Path, names: Iterable[str] | None = None) -> list[Document]:
    """Every `NAME.txt` with a `NAME.ann` in `folder` (sorted by name), or only `names`."""
    folder = Path(folder)
    wanted = sorted(p.stem for p in folder.glob("*.ann")) if names is None else list(names)
    docs = []
    for name in wanted:
        text = (folder / f"{name}.txt").read_text(encoding="utf-8")
        path = folder / f"{name}.ann"
        content = path.read_text(encoding="utf-8")
        docs.append(Document(name, text, parse_ann(content, text, source=str(path)),
                             parse_relations(content, text, source=str(path))))
    return docs


def bio_labels(tokens: Sequence[Token], entities: Sequence[Entity]) -> list[str]:
    """B-/I- labels of tokens under `entities`; a token cut by an entity edge goes with the entity."""
    labels = [OUTSIDE] * len(tokens)
    spans = sorted(entities, key=lambda e: e.start)
    k = 0
    for i, token in enumerate(tokens):
        while k < len(spans) and spans[k].end <= token.start:
            k += 1
        if k < len(spans) and spans[k].start < token.end:
            e = spans[k]
            inside = i > 0 and labels[i - 1] != OUTSIDE and tokens[i - 1].end > e.start
            labels[i] = ("I-" if inside else "B-") + e.type
    return labels


def sentences(doc: Document, types: set[str] | None = None) -> list[Sentence]:
    entities = [e for e in doc.entities if types is None or e.type in types]
    out = []
    for start, end in segments(doc.text):
        tokens = tokenize(doc.text, start, end)
        if tokens:
            inside = [e for e in entities if e.start < end and e.end > start]
            out.append(Sentence(doc.name, tokens, bio_labels(tokens, inside)))
    return out


def spans_from_labels(tokens: Sequence[Token], labels: Sequence[str], text: str) -> list[Entity]:
    """Entities read off a BIO label sequence (an I- after a different type starts a new one)."""
    out: list[Entity] = []
    current: tuple[str, int, int] | None = None
    for token, label in zip(tokens, labels, strict=True):
        if label == OUTSIDE:
            if current:
                out.append(current)
            current = None
            continue
        prefix, entity_type = label[:2], label[2:]
        if current and prefix == "I-" and current[0] == entity_type:
            current = (entity_type, current[1], token.end)
        else:
            if current:
                out.append(current)
            current = (entity_type, token.start, token.end)
    if current:
        out.append(current)
    return [Entity(t, s, e, text[s:e]) for t, s, e in out]


def relation_examples(doc: Document) -> list[tuple[list[Entity], list[Token], list[Relation]]]:
    """Per segment of `doc`: its entities, tokens and the relations between two of its entities."""
    relations = doc.relations
    out = []
    for start, end in segments(doc.text):
        inside = sorted((e for e in doc.entities if e.start >= start and e.end <= end), key=lambda e: e.start)
        if len(inside) < 2:
            continue
        members = set(inside)
        links = [r for r in relations if r.head in members and r.argument in members]
        out.append((inside, tokenize(doc.text, start, end), links))
    return out
