"""Protocol steps, and which subtasks of a parse came from which step.

Reviewers address notes to protocol steps ("In Step (2)", "at the end of step c"). A subtask's step
is known exactly when the parser recorded where its items were read from (their source spans).
Otherwise it is estimated: every subtask is given to one step so that the steps seldom go back
(a parse follows the protocol's order) and the words they share, weighted by how rare each word is
among the steps, are as many as possible (an alignment by dynamic programming in which going back to an earlier step costs).
"""

from __future__ import annotations

import math
import re
from collections import Counter
from dataclasses import dataclass

from protoact.refine import compose
from protoact.refine.draft import Draft

_MARKER = re.compile(
    r"^[ \t]*(?:step[ \t]*)?(?:\((?P<p>\d{1,2}|[a-z])\)|(?P<d>\d{1,2})[.)](?!\d)|(?P<l>[a-z])[.)])[ \t]+"
    r"|^[ \t]*step[ \t]+(?P<s>\d{1,2}|[a-z])\b[ \t]*[:.)-]?[ \t]*", re.I | re.M)
_WORD = re.compile(r"\d+(?:[.,]\d+)?\s?(?:×\s?|x\s?)?(?:mL|ml|μL|µL|ul|g|rpm|r/min|min|h|s|d|°C|℃|%|nm|mm|μm|µm|um|-mesh|mesh)(?![a-zA-Z])|[a-zA-Zµμ]+[\w/-]*")
_STOP = frozenset(["the", "and", "for", "with", "into", "from", "then", "that", "this", "are", "was", "were", "has", "have", "been", "use", "using", "used", "pipette", "aspirate", "dispense", "place", "placed", "put", "move", "moved", "start", "set", "control", "panel", "subtask", "workspace", "container", "all", "each", "them", "they", "it", "its", "their", "which", "while", "after", "before", "until", "when", "until", "about", "approx", "approximately", "gently", "slowly", "carefully", "cells", "cell", "new", "same", "empty", "other"])


# A parse follows the protocol's order, but conventions repeat settings of earlier steps (an
# incubator set to the same values): going back one step costs this much evidence.
_BACKWARD = 4.0


@dataclass(frozen=True)
class ProtocolStep:
    label: str  # "1", "2", "a" as the protocol writes it (lower case)
    span: tuple[int, int]
    text: str


def protocol_steps(protocol: str) -> list[ProtocolStep]:
    """The numbered or lettered steps of a protocol, in order (empty when it has no markers)."""
    marks = [(m.start(), (m.group("p") or m.group("d") or m.group("l") or m.group("s")).lower())
             for m in _MARKER.finditer(protocol)]
    steps = []
    for k, (start, label) in enumerate(marks):
        end = marks[k + 1][0] if k + 1 < len(marks) else len(protocol)
        steps.append(ProtocolStep(label, (start, end), protocol[start:end].strip()))
    # Lettered sub-steps inside numbered ones would make the labels ambiguous: keep the kind that
    # starts the protocol (digits or letters), unless only the other kind exists.
    if steps:
        digit = steps[0].label.isdigit()
        same = [s for s in steps if s.label.isdigit() == digit]
        steps = same
    return steps


def paragraphs(protocol: str) -> list[ProtocolStep]:
    """Blank-line separated paragraphs (labelled p1, p2, ...), for protocols written as prose."""
    out = []
    for k, m in enumerate(re.finditer(r"(?:[^\n]+\n?)+", protocol), start=1):
        out.append(ProtocolStep(f"p{k}", (m.start(), m.end()), m.group(0).strip()))
    return out


def find_step(steps: list[ProtocolStep], label: str) -> ProtocolStep | None:
    label = label.lower().strip("() ")
    return next((s for s in steps if s.label == label), None)


def _tokens(text: str) -> list[str]:
    out = []
    for m in _WORD.finditer(text):
        w = m.group(0).lower().replace(" ", "").replace("×", "").replace(",", "").replace("µ", "μ").replace("r/min", "rpm")
        w = re.sub(r"^(\d+(?:\.\d+)?)x(g)$", r"\1\2", w).replace("-mesh", "mesh").replace("°c", "℃")
        if w in _STOP or (len(w) < 3 and not w[0].isdigit()):
            continue
        for suffix in ("ing", "ed", "es", "s"):
            if len(w) > 5 and w.endswith(suffix) and not w[0].isdigit():
                w = w[: -len(suffix)]
                break
        out.append(_SYNONYM.get(w, w))
    return out


# The parser's canonical words for what protocols say in many ways.
_SYNONYM = {"waste": "discard", "remov": "discard", "remove": "discard", "shake": "rinse", "agitate": "rinse",
            "repeat": "twice", "times": "twice", "thrice": "twice", "decant": "discard", "return": "incubator", "spin": "centrifuge",
            "centrifugation": "centrifuge", "resuspension": "resuspend", "pipetting": "resuspend", "incubat": "incubator",
            "incubation": "incubator", "cultur": "culture", "seeding": "seed", "filtrat": "filter", "filtration": "filter",
            "strainer": "filter", "screen": "filter", "mesh": "filter", "sieve": "filter", "wash": "rinse", "washe": "rinse"}


def _weight(token: str, held: set[str]) -> float:
    # containers keep their names from one step to the next, and incubators are set to the same
    # values again and again: weak evidence of where a subtask comes from
    if token in held:
        return 0.3
    if re.match(r"^-?\d+(?:\.\d+)?(?:℃|%)$", token) or token in ("co₂", "co2", "incubator", "centrifuge"):
        return 0.2
    return 1.0


def step_of_subtasks(draft: Draft, protocol: str, steps: list[ProtocolStep] | None = None) -> dict[int, str]:
    """step id -> label of the protocol step it came from (missing where it cannot be told)."""
    steps = protocol_steps(protocol) if steps is None else steps
    if not steps:
        return {}
    order = draft.steps()
    out: dict[int, str] = {}
    # exact: the source spans the parser recorded
    for s in order:
        spans = [sp for it in (s.items or ()) for sp in it.source]
        if spans:
            start = spans[0][0]
            hit = next((p for p in steps if p.span[0] <= start < p.span[1]), None)
            if hit:
                out[s.id] = hit.label
    unknown = [s for s in order if s.id not in out]
    if not unknown:
        return out
    step_tokens = [Counter(_tokens(p.text)) for p in steps]
    df = Counter(t for c in step_tokens for t in c)
    idf = {t: math.log((1 + len(steps)) / (1 + n)) + 0.1 for t, n in df.items()}
    scores = []
    for s in order:
        toks = set(_tokens(s.text))
        held = {t for _, name in compose.containers(s.text) for t in _tokens(name)}
        scores.append([sum(idf.get(t, 0.0) * _weight(t, held) for t in toks if t in c) for c in step_tokens])
    n, m = len(order), len(steps)
    best = [scores[0][j] - 0.01 * j for j in range(m)]
    back: list[list[int]] = [[0] * m]
    for i in range(1, n):
        row, arg_row = [], []
        for j in range(m):
            cands = [best[k] - (0.0 if k == j else 0.05 * (j - k) if k < j else _BACKWARD) for k in range(m)]
            k = max(range(m), key=lambda x: cands[x])
            row.append(cands[k] + scores[i][j])
            arg_row.append(k)
        best = row
        back.append(arg_row)
    j = max(range(m), key=lambda k: best[k])
    path = [0] * n
    for i in range(n - 1, -1, -1):
        path[i] = j
        j = back[i][j]
    known = {s.id: steps[path[i]].label for i, s in enumerate(order)}
    for s in unknown:
        out[s.id] = known[s.id]
    return out
