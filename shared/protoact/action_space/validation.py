"""Validation of action programs against the action space.

Reports every problem at once, each with an RFC 6901 JSON pointer, instead of stopping at the first.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from protoact.action_space.spec import ActionSpace, ItemKind, PrimitiveSpec, load_action_space


@dataclass(frozen=True)
class Violation:
    pointer: str
    code: str
    message: str

    def to_dict(self) -> dict[str, str]:
        return asdict(self)

    def __str__(self) -> str:
        return f"{self.pointer or '/'}: {self.message} [{self.code}]"


def _pointer(*parts: str | int) -> str:
    return "".join("/" + str(p).replace("~", "~0").replace("/", "~1") for p in parts)


def validate_item(
    item: Any, item_kind: ItemKind, where: tuple[str | int, ...], space: ActionSpace
) -> list[Violation]:
    label_key = "action" if item_kind == "action" else "type"
    if not isinstance(item, dict):
        return [Violation(_pointer(*where), "not_an_object", f"a {item_kind} must be an object")]
    label = item.get(label_key)
    if not isinstance(label, str):
        return [Violation(_pointer(*where, label_key), "missing_label", f"a {item_kind} needs a string {label_key!r}")]
    spec = space.primitive(item_kind, label)
    if spec is None:
        code = "unknown_action" if item_kind == "action" else "unknown_monitor"
        hint = " (surrounding white space)" if space.primitive(item_kind, label.strip()) else ""
        return [Violation(_pointer(*where, label_key), code, f"unknown {item_kind} {label!r}{hint}")]
    return _check_parameters(item, spec, where, space)


def _check_parameters(
    item: dict[str, Any], spec: PrimitiveSpec, where: tuple[str | int, ...], space: ActionSpace
) -> list[Violation]:
    problems: list[Violation] = []
    for key, value in item.items():
        if key == spec.label_key:
            continue
        if key in spec.extra.forbidden:
            problems.append(Violation(_pointer(*where, key), "forbidden_parameter",
                                      f"{spec.name} must not use {key!r} as a key; name each setting directly"))
            continue
        kind = space.kind_of(spec, key)
        if kind is None:
            allowed = ", ".join(spec.parameters) or "none"
            problems.append(Violation(_pointer(*where, key), "unknown_parameter",
                                      f"{spec.name} has no parameter {key!r} (allowed: {allowed})"))
            continue
        reason = kind.check(value, space)
        if reason:
            problems.append(Violation(_pointer(*where, key), "bad_value", f"{spec.name}.{key}: {reason}"))
    for name in spec.required:
        if name not in item:
            problems.append(Violation(_pointer(*where, name), "missing_parameter",
                                      f"{spec.name} requires {name!r}"))
    for constraint in spec.constraints:
        present = [f for f in constraint.fields if f in item]
        if len(present) != 1:
            problems.append(Violation(_pointer(*where), "constraint",
                                      f"{constraint.message} (given: {', '.join(present) or 'none'})"))
    return problems


_last_validated: tuple[str, ActionSpace, tuple[Violation, ...]] | None = None


def validate_program(program: Any, space: ActionSpace | None = None) -> list[Violation]:
    """All violations of `program` against the action space; an empty list means valid.

    The parser checks each program twice (when it removes invalid items, then at ActSchema): the last
    program checked is remembered by its `repr` (which tells lists, tuples, ints and strings apart)."""
    global _last_validated
    space = space or load_action_space()
    try:
        key = repr(program)
    except Exception:  # an object whose repr fails: just check it
        return _validate_program(program, space)
    last = _last_validated  # one read: another thread may replace it meanwhile
    if last is not None and last[0] == key and last[1] is space:
        return list(last[2])
    problems = _validate_program(program, space)
    _last_validated = (key, space, tuple(problems))
    return problems


def _validate_program(program: Any, space: ActionSpace) -> list[Violation]:
    if not isinstance(program, dict):
        return [Violation("", "not_an_object", "an action program must be a JSON object with 'stages'")]
    problems: list[Violation] = []
    for key in program:
        if key != "stages":
            problems.append(Violation(_pointer(key), "unknown_field", f"unexpected top-level key {key!r}"))
    stages = program.get("stages")
    if not isinstance(stages, list):
        problems.append(Violation(_pointer("stages"), "missing_stages", "'stages' must be a list"))
        return problems
    if not stages:
        problems.append(Violation(_pointer("stages"), "empty_program", "an action program needs at least one stage"))
    for s, stage in enumerate(stages):
        if not isinstance(stage, dict):
            problems.append(Violation(_pointer("stages", s), "not_an_object", "a stage must be an object"))
            continue
        for key in stage:
            if key not in ("monitor", "subtasks"):
                problems.append(Violation(_pointer("stages", s, key), "unknown_field", f"unexpected stage key {key!r}"))
        for field, item_kind in (("monitor", "monitor"), ("subtasks", "action")):
            items = stage.get(field)
            if not isinstance(items, list):
                problems.append(Violation(_pointer("stages", s, field), "missing_list", f"a stage needs a list {field!r}"))
                continue
            for i, item in enumerate(items):
                problems.extend(validate_item(item, item_kind, ("stages", s, field, i), space))
    problems.extend(_check_repeat_targets(stages))
    return problems


def _check_repeat_targets(stages: list[Any]) -> list[Violation]:
    """`repeat.back` must name an action that occurs earlier in the program (a replay can reach
    back across a stage boundary, e.g. to repeat a centrifugation whose wait opened a new stage)."""
    problems = []
    seen: set[str] = set()
    for s, stage in enumerate(stages):
        subtasks = stage.get("subtasks") if isinstance(stage, dict) else None
        for i, item in enumerate(subtasks if isinstance(subtasks, list) else ()):
            if not isinstance(item, dict):
                continue
            action, back = item.get("action"), item.get("back")
            if action == "repeat" and isinstance(back, str) and back.strip() and back.strip() not in seen:
                problems.append(Violation(_pointer("stages", s, "subtasks", i, "back"), "bad_reference",
                                          f"repeat.back {back!r} does not name an earlier action"))
            if isinstance(action, str):
                seen.add(action.strip())
    return problems
