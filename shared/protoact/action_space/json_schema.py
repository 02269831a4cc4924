"""Derive the JSON Schema of an action program from the action space.

The exported file `schemas/action_program.schema.json` is this function's output; a test keeps
the two in sync (`protoact schema --write` regenerates it).
"""

from __future__ import annotations

import json
from typing import Any

from protoact.action_space.spec import ActionSpace, PrimitiveSpec, ValueKind, load_action_space

SCHEMA_ID = "https://protoact.dev/schemas/action_program.schema.json"


def _value_schema(kind: ValueKind, space: ActionSpace) -> dict[str, Any]:
    if kind.integer:
        minimum = kind.minimum if kind.minimum is not None else 0
        return {
            "description": kind.description,
            "anyOf": [
                {"type": "integer", "minimum": minimum},
                {"type": "string", "pattern": r"^\s*[0-9]+\s*$"},
            ],
        }
    if kind.enum_of == "actions":
        return {"type": "string", "enum": list(space.actions), "description": kind.description}
    schema: dict[str, Any] = {"type": "string", "minLength": 1, "pattern": r"\S", "description": kind.description}
    if kind.pattern is not None:
        measured = {"pattern": kind.pattern.pattern}
        if kind.symbols:
            schema["anyOf"] = [measured, {"enum": list(kind.symbols)}]
        elif kind.symbolic:
            schema["anyOf"] = [measured, {"pattern": r"^\s*[^0-9\s-]"}]
        else:
            schema["allOf"] = [measured]
    return schema


def _item_schema(spec: PrimitiveSpec, space: ActionSpace) -> dict[str, Any]:
    props: dict[str, Any] = {spec.label_key: {"const": spec.name}}
    for p in spec.parameters.values():
        value = _value_schema(space.value_kinds[p.kind], space)
        value["description"] = p.description
        if p.default is not None:
            value["default"] = p.default
        props[p.name] = value
    schema: dict[str, Any] = {
        "type": "object",
        "description": spec.description,
        "properties": props,
        "required": [spec.label_key, *spec.required],
    }
    if spec.extra.allowed:
        schema["additionalProperties"] = {"type": "string", "minLength": 1}
        if spec.extra.forbidden:
            schema["not"] = {"anyOf": [{"required": [k]} for k in spec.extra.forbidden]}
        for key, kind_name in spec.extra.known_kinds.items():
            props.setdefault(key, _value_schema(space.value_kinds[kind_name], space))
    else:
        schema["additionalProperties"] = False
    for c in spec.constraints:
        if c.rule == "exactly_one_of":
            schema["oneOf"] = [
                {"required": [f], "not": {"anyOf": [{"required": [o]} for o in c.fields if o != f]}} for f in c.fields
            ]
    if spec.category:
        schema["x-category"] = spec.category
    return schema


def action_program_json_schema(space: ActionSpace | None = None) -> dict[str, Any]:
    space = space or load_action_space()
    defs: dict[str, Any] = {}
    for m in space.monitors.values():
        defs[f"monitor.{m.name}"] = _item_schema(m, space)
    for a in space.actions.values():
        defs[f"action.{a.name}"] = _item_schema(a, space)
    defs["monitor"] = {
        "type": "object",
        "required": ["type"],
        "properties": {"type": {"enum": list(space.monitors)}},
        "oneOf": [{"$ref": f"#/$defs/monitor.{n}"} for n in space.monitors],
    }
    defs["subtask"] = {
        "type": "object",
        "required": ["action"],
        "properties": {"action": {"enum": list(space.actions)}},
        "oneOf": [{"$ref": f"#/$defs/action.{n}"} for n in space.actions],
    }
    defs["stage"] = {
        "type": "object",
        "additionalProperties": False,
        "required": ["monitor", "subtasks"],
        "properties": {
            "monitor": {"type": "array", "items": {"$ref": "#/$defs/monitor"}},
            "subtasks": {"type": "array", "items": {"$ref": "#/$defs/subtask"}},
        },
    }
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": SCHEMA_ID,
        "title": "ProtoAct action program",
        "description": f"Generated from {space.source.name} (version {space.version}); do not edit by hand.",
        "type": "object",
        "additionalProperties": False,
        "required": ["stages"],
        "properties": {"stages": {"type": "array", "minItems": 1, "items": {"$ref": "#/$defs/stage"}}},
        "$defs": defs,
    }


def render_json_schema(space: ActionSpace | None = None) -> str:
    return json.dumps(action_program_json_schema(space), indent=2, ensure_ascii=False) + "\n"
