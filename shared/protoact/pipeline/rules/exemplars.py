"""Using ProtoRAG's retrieved chunks as exemplars: object naming learned from annotated examples.

rule exemplar_naming. For each retrieved example we parse the example's own protocol with these
rules, map that parse to a program, and align it (by action sequence) with the example's annotated
program. Where an aligned action names an object / liquid / container differently from the
annotation ("cryovials" vs "cell cryopreservation tubes", "cck-8 solution" vs "cck8"), and does so
every time that wording occurs in the example, the pair (rules wording -> annotated wording) enters
the lexicon. `apply_names` then rewrites the same wording in a new Y0, one pair at a time, and keeps
a pair only if the program's action sequence is unchanged by it (a rename never changes what the
robot does, only what it names).

Where an example comes from: a chunk's metadata names its example (`entry_id`, `source`). If
`source` is a readable BioP2E folder, the whole example is read from it (protocol, annotation and,
if present, the annotated JSON program); otherwise the chunks of that example are joined and split
at "Parsing Result:" (protocol + annotation only, the annotation's own mapping is then the target).
Chunks holding only part of an example, or plain-text references without both parts, teach nothing.
"""

from __future__ import annotations

import difflib
import json
import re
from collections import Counter, defaultdict
from collections.abc import Callable
from dataclasses import replace
from functools import lru_cache
from pathlib import Path
from typing import Any

from protoact.ir import IntermediateParse, parse_ir
from protoact.pipeline.types import Reference

PROTOCOL_HEADING = "Original Procedure:"
PARSE_HEADING = "Parsing Result:"
PROTOCOL_FILE = "original_protocol.txt"
IR_FILE = "monitor_subtask_annotation.txt"
PROGRAM_FILE = "action_function_annotation.json"
NAME_KEYS = ("object", "source", "target", "container", "liquid", "diluent")
MAX_EXAMPLE_CHARS = 200_000

Parse = Callable[[str], IntermediateParse]
Program = Callable[[IntermediateParse], dict[str, Any]]


# ------------------------------------------------------------------ examples from references
def _examples(references: list[Reference]) -> list[tuple[str, str, dict[str, Any] | None]]:
    """(protocol, annotation text, annotated program or None) per distinct example."""
    groups: dict[str, list[Reference]] = defaultdict(list)
    for ref in references:
        meta = ref.metadata or {}
        key = str(meta.get("entry_id") or meta.get("source") or ref.source or ref.id)
        groups[key].append(ref)
    out = []
    for refs in groups.values():
        got = _from_folder(refs) or _from_chunks(refs)
        if got is not None:
            out.append(got)
    return out


def _from_folder(refs: list[Reference]) -> tuple[str, str, dict[str, Any] | None] | None:
    for ref in refs:
        src = (ref.metadata or {}).get("source") or ref.source
        if not src or len(str(src)) > 4096:
            continue
        folder = Path(str(src))
        try:
            if not (folder.is_dir() and (folder / PROTOCOL_FILE).is_file() and (folder / IR_FILE).is_file()):
                continue
            protocol = (folder / PROTOCOL_FILE).read_text(encoding="utf-8")[:MAX_EXAMPLE_CHARS]
            ir_text = (folder / IR_FILE).read_text(encoding="utf-8")[:MAX_EXAMPLE_CHARS]
            program = None
            if (folder / PROGRAM_FILE).is_file():
                loaded = json.loads((folder / PROGRAM_FILE).read_text(encoding="utf-8"))
                if isinstance(loaded, dict) and isinstance(loaded.get("stages"), list):
                    program = loaded
        except (OSError, UnicodeDecodeError, ValueError):
            continue
        return protocol, ir_text, program
    return None


def _from_chunks(refs: list[Reference]) -> tuple[str, str, None] | None:
    ordered = sorted(refs, key=lambda r: int((r.metadata or {}).get("chunk", 0) or 0))
    text = ""
    for ref in ordered:
        piece = ref.text or ""
        # chunks overlap: drop the longest prefix of this chunk already at the end of the text
        overlap = next((n for n in range(min(len(text), len(piece), 400), 0, -1) if text.endswith(piece[:n])), 0)
        text += ("" if overlap or not text else "\n") + piece[overlap:]
    if PROTOCOL_HEADING not in text or PARSE_HEADING not in text:
        return None
    protocol, _, ir_text = text.partition(PARSE_HEADING)
    protocol = protocol.split(PROTOCOL_HEADING, 1)[1].strip()
    if not protocol or "Monitor Condition" not in ir_text:
        return None
    return protocol[:MAX_EXAMPLE_CHARS], ir_text.strip()[:MAX_EXAMPLE_CHARS], None


# ------------------------------------------------------------------ learning the lexicon
def _norm(name: str) -> str:
    return re.sub(r"\s+", " ", name.replace("_", " ")).strip().lower()


def _flat(program: dict[str, Any]) -> list[dict[str, Any]]:
    out = []
    for stage in program.get("stages") or []:
        if isinstance(stage, dict):
            out.extend(a for a in stage.get("subtasks") or [] if isinstance(a, dict))
    return out


def _pairs(pred: dict[str, Any], gold: dict[str, Any]) -> list[tuple[str, str]]:
    """(rules name, annotated name) for each name slot of aligned actions with the same primitive."""
    a, b = _flat(pred), _flat(gold)
    sm = difflib.SequenceMatcher(a=[x.get("action") for x in a], b=[x.get("action") for x in b], autojunk=False)
    pairs = []
    for tag, i1, i2, j1, j2 in sm.get_opcodes():
        if tag != "equal":
            continue
        for x, y in zip(a[i1:i2], b[j1:j2], strict=True):
            for key in NAME_KEYS:
                u, v = x.get(key), y.get(key)
                if isinstance(u, str) and isinstance(v, str) and u.strip() and v.strip() and "," not in u + v:
                    pairs.append((_norm(u), _norm(v)))
    return pairs


def lexicon_from(references: list[Reference], parse: Parse, to_program: Program) -> dict[str, str]:
    """rules wording -> annotated wording, learned from the retrieved examples (see the module doc)."""
    votes: dict[str, Counter[str]] = defaultdict(Counter)
    for protocol, ir_text, program in _examples(references):
        for u, v in _cached_pairs(protocol, ir_text, json.dumps(program) if program else "", parse, to_program):
            votes[u][v] += 1
    lexicon = {}
    for u, counts in votes.items():
        (v, n), = counts.most_common(1)
        # consistent: the wording is always annotated this one other way, never kept as it is
        if v != u and n == sum(counts.values()) and _plausible(u, v):
            lexicon[u] = v
    return lexicon


@lru_cache(maxsize=256)
def _cached_pairs(protocol: str, ir_text: str, program_json: str, parse: Parse, to_program: Program
                  ) -> tuple[tuple[str, str], ...]:
    try:
        pred = to_program(parse(protocol))
        gold = json.loads(program_json) if program_json else to_program(parse_ir(ir_text, strict=False))
    except Exception:  # an example the rules cannot read teaches nothing
        return ()
    used = _all_names(gold)  # a wording the annotation itself also uses is not renamed by it
    said = re.sub(r"\s+", " ", protocol.replace("_", " ")).lower()
    # the annotated wording must be the annotator's, not another thing the protocol names itself
    return tuple((u, v) for u, v in _pairs(pred, gold)
                 if u not in used and not re.search(rf"(?<![\w-]){re.escape(v)}(?![\w-])", said))


def _all_names(program: dict[str, Any]) -> set[str]:
    """Every comma-separated item of every string value in the program (monitors included)."""
    out: set[str] = set()
    for stage in program.get("stages") or []:
        if not isinstance(stage, dict):
            continue
        for item in list(stage.get("monitor") or []) + list(stage.get("subtasks") or []):
            if isinstance(item, dict):
                for value in item.values():
                    if isinstance(value, str):
                        out.update(_norm(part) for part in value.split(","))
    return out


_ARTICLE = re.compile(r"^(?:the|a|an|new|another|original|each|all)\s+")


def _plausible(u: str, v: str) -> bool:
    """A rename, not a different object: same thing with another wording. Rejects positional
    differences ("centrifuge tube" vs "new centrifuge tube") and context phrases ("cells in ...")."""
    if _ARTICLE.sub("", u) == _ARTICLE.sub("", v) or _ARTICLE.match(v):
        return False
    context = r"\b(?:in|with|containing|at|from|per)\b"
    return len(v) <= 60 and not (re.search(context, v) and not re.search(context, u))


# ------------------------------------------------------------------ applying it
def _signature(program: dict[str, Any]) -> list[Any]:
    """What the program does, names aside: per stage, each monitor's type and keys, each action and keys."""
    return [([(str(m.get("type")), tuple(sorted(m))) for m in stage.get("monitor") or [] if isinstance(m, dict)],
             [(str(a.get("action")), tuple(sorted(a))) for a in stage.get("subtasks") or [] if isinstance(a, dict)])
            for stage in program.get("stages") or [] if isinstance(stage, dict)]


def _rename(y0: IntermediateParse, old: str, new: str) -> IntermediateParse:
    pat = re.compile(rf"(?<![\w-]){re.escape(old)}(?![\w-])", re.I)
    blocks = tuple(replace(b, monitor=pat.sub(new, b.monitor),
                           subtasks=tuple(replace(s, text=pat.sub(new, s.text)) for s in b.subtasks))
                   for b in y0.blocks)
    return replace(y0, blocks=blocks)


def apply_names(y0: IntermediateParse, lexicon: dict[str, str], to_program: Program
                ) -> tuple[IntermediateParse, list[str]]:
    """Y0 with the lexicon's names, and one line per rename made."""
    if not lexicon:
        return y0, []
    program = to_program(y0)
    present = {_norm(a[k]) for a in _flat(program) for k in NAME_KEYS if isinstance(a.get(k), str)}
    signature = _signature(program)
    made = []
    for old in sorted(lexicon, key=len, reverse=True):  # longer wordings first
        if old not in present:
            continue
        candidate = _rename(y0, old, lexicon[old])
        if candidate == y0:
            continue
        renamed = to_program(candidate)
        if _signature(renamed) != signature:
            continue
        names = {_norm(a[k]) for a in _flat(renamed) for k in NAME_KEYS if isinstance(a.get(k), str)}
        if lexicon[old] not in names:
            continue
        y0 = candidate
        made.append(f"exemplar_naming: {old!r} -> {lexicon[old]!r}")
    return y0, made
