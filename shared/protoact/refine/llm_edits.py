"""Edits an LLM proposes for notes, in the same language the rules reader produces.

The model answers `{"notes": [{"note": K, "edits": [...], "not_understood": "..."}]}` (the edit kinds
are in `pipeline/llm/prompts/edit_system.md`). `read_answer` validates every edit (kinds, subtask
numbers that exist, actions the action space accepts, parameters the action has) and turns the
valid ones into clauses; an invalid edit is rejected with the reason and never applied. The engine
then checks each clause like any other, so an LLM's edit is applied only when the parse shows it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from protoact.action_space import load_action_space
from protoact.refine.checks import (
    Absent,
    Anchor,
    Clause,
    Drop,
    Monitor,
    MoveStep,
    RepeatSteps,
    Scope,
    Sequence,
    Value,
)
from protoact.refine.reader import NotePlan
from protoact.refine.wants import Want

KINDS = ("add", "remove", "set", "repeat", "move", "condition")


def answer_schema() -> dict[str, Any]:
    """The JSON Schema sent for constrained decoding (grammar-friendly: no patterns)."""
    edit = {"type": "object", "required": ["kind"], "properties": {
        "kind": {"type": "string", "enum": list(KINDS)},
        "subtask": {"type": "integer"}, "after": {"type": "integer"}, "before": {"type": "integer"},
        "first": {"type": "integer"}, "last": {"type": "integer"}, "total": {"type": "integer"},
        "action": {"type": "string"}, "key": {"type": "string"}, "value": {"type": "string"},
        "condition": {"type": "string"},
        "actions": {"type": "array", "items": {"type": "object"}}}}
    note = {"type": "object", "required": ["note", "edits"], "properties": {
        "note": {"type": "integer"}, "edits": {"type": "array", "items": edit}, "not_understood": {"type": "string"}}}
    return {"type": "object", "required": ["notes"], "properties": {"notes": {"type": "array", "items": note}}}


@dataclass
class ReadAnswer:
    plans: dict[int, NotePlan] = field(default_factory=dict)  # note number -> clauses from the model
    rejected: dict[int, list[str]] = field(default_factory=dict)  # note number -> edits refused, why
    problems: list[str] = field(default_factory=list)  # what makes the whole answer unusable


def _int(value: Any) -> int | None:
    try:
        return int(value)
    except (TypeError, ValueError):
        return None


def _wants(actions: Any, space: Any) -> tuple[list[Want], str | None]:
    """Wants from the model's actions (an aspirate and its dispense become one addition)."""
    if not isinstance(actions, list) or not actions:
        return [], "an add edit needs a non-empty list of actions"
    out: list[Want] = []
    k = 0
    while k < len(actions):
        a = actions[k]
        if not isinstance(a, dict) or a.get("action") not in space.actions:
            return [], f"not an action of the action space: {a!r:.80}"
        name = a["action"]
        slots = {key: str(v) for key, v in a.items() if key != "action" and v not in (None, "")}
        unknown = [key for key in slots if key not in space.actions[name].parameters and not space.actions[name].extra.allowed]
        if unknown:
            return [], f"{name} has no parameter {', '.join(unknown)}"
        if name == "aspirate" and k + 1 < len(actions) and isinstance(actions[k + 1], dict) and actions[k + 1].get("action") == "dispense":
            place = actions[k + 1].get("place")
            if place and not str(place).startswith("the inner surface"):
                slots["place"] = str(place)
                k += 1
        out.append(Want(name, slots, label=name.replace("_", " ")))
        k += 1
    return out, None


def _clause(edit: dict[str, Any], numbers: set[int], space: Any, text: str) -> tuple[Clause | None, str | None]:
    kind = edit.get("kind")
    if kind not in KINDS:
        return None, f"unknown edit kind {kind!r}"
    for key in ("subtask", "after", "before", "first", "last"):
        if key in edit and edit[key] is not None:
            n = _int(edit[key])
            if n is None or n not in numbers:
                return None, f"{key} {edit[key]!r} is no subtask of the parse"
    if kind == "add":
        wants, why = _wants(edit.get("actions"), space)
        if why:
            return None, why
        if edit.get("after") is None and edit.get("before") is None:
            return None, "an add edit needs 'after' or 'before'"
        side = "after" if edit.get("after") is not None else "before"
        anchor = Anchor(side=side, subtask=_int(edit.get(side)), text=f"{side} subtask {edit.get(side)}")
        return Sequence(anchor=anchor, text=text, wants=wants), None
    if kind == "remove":
        n = _int(edit.get("subtask"))
        if n is None:
            return None, "a remove edit needs 'subtask'"
        if edit.get("action"):
            if edit["action"] not in space.actions:
                return None, f"not an action of the action space: {edit['action']!r}"
            return Absent(scope=Scope(subtasks=[n]), text=text, want=Want(str(edit["action"]), {})), None
        return Drop(scope=Scope(subtasks=[n]), text=text), None
    if kind == "set":
        n, action, key, value = _int(edit.get("subtask")), edit.get("action"), edit.get("key"), edit.get("value")
        if n is None or not action or not key or value in (None, ""):
            return None, "a set edit needs subtask, action, key and value"
        if action not in space.actions:
            return None, f"not an action of the action space: {action!r}"
        spec = space.actions[action]
        if key not in spec.parameters and not (spec.extra.allowed and key in spec.extra.known_kinds):
            return None, f"{action} has no parameter {key!r}"
        return Value(scope=Scope(subtasks=[n]), text=text, want=Want(str(action), {}), key=str(key), value=str(value)), None
    if kind == "repeat":
        first, last, total = _int(edit.get("first")), _int(edit.get("last")), _int(edit.get("total"))
        if first is None or last is None or total is None or total < 2 or last < first:
            return None, "a repeat edit needs first <= last and a total of at least 2"
        return RepeatSteps(text=text, first=first, last=last, total=total), None
    if kind == "move":
        n = _int(edit.get("subtask"))
        other = edit.get("after") if edit.get("after") is not None else edit.get("before")
        if n is None or _int(other) is None:
            return None, "a move edit needs subtask and after or before"
        return MoveStep(text=text, subtask=n, other=int(other), side="after" if edit.get("after") is not None else "before"), None
    condition = str(edit.get("condition") or "").strip()
    n = _int(edit.get("before"))
    if not condition or n is None:
        return None, "a condition edit needs before and condition"
    from protoact.refine import compose

    monitor = (compose.monitor_of(condition) or [{}])[0]
    return Monitor(anchor=Anchor(side="before", subtask=n, text=f"before subtask {n}"), text=text, sentence=condition,
                   monitor=monitor), None


def read_answer(value: Any, wanted: dict[int, str], numbers: set[int]) -> ReadAnswer:
    """Validate the model's answer for the notes `wanted` (number -> text) against a parse whose
    subtask numbers are `numbers`."""
    out = ReadAnswer()
    if not isinstance(value, dict) or not isinstance(value.get("notes"), list):
        out.problems.append('the answer must be a JSON object {"notes": [...]}')
        return out
    space = load_action_space()
    for item in value["notes"]:
        if not isinstance(item, dict):
            continue
        number = _int(item.get("note"))
        if number not in wanted or number in out.plans:
            continue
        plan = NotePlan()
        rejected: list[str] = []
        for edit in item.get("edits") or []:
            if not isinstance(edit, dict):
                rejected.append(f"not an edit: {edit!r:.60}")
                continue
            clause, why = _clause(edit, numbers, space, f"(LLM) {edit.get('kind')} {_short(edit)}")
            if clause is None:
                rejected.append(f"{_short(edit)}: {why}")
            else:
                plan.clauses.append(clause)
        if item.get("not_understood"):
            plan.unread.append(f"the model: {str(item['not_understood'])[:200]}")
        plan.unread += [f"edit rejected: {r}" for r in rejected]
        if not plan.clauses and not plan.unread:
            plan.problem = "the model proposed no edit for this note"
        out.plans[number] = plan
        out.rejected[number] = rejected
    return out


def _short(edit: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in edit.items() if k != "kind")[:160]


def problems_of(value: Any, wanted: dict[int, str], numbers: set[int]) -> list[str]:
    """What to send back in a repair round: a malformed answer, or notes it leaves out."""
    read = read_answer(value, wanted, numbers)
    if read.problems:
        return read.problems
    missing = [n for n in wanted if n not in read.plans]
    return [f"no entry for note {n}" for n in missing]
