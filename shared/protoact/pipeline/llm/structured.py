"""Structured output: the forms a server may accept, the schema sent for constrained decoding, and
reading JSON back out of a reply.

Modes (setting `llm_structured_output`, constructor argument `structured_mode`):
- `json_schema`: OpenAI's `response_format: {"type": "json_schema", "json_schema": {...}}`;
- `json_object_schema`: `response_format: {"type": "json_object", "schema": {...}}` (llama.cpp's
  servers: llama-cpp-python and llama-server constrain decoding with it);
- `tool_call`: one function whose parameters are the schema, forced with `tool_choice`;
- `json_object`: plain JSON mode, the schema only described in the prompt;
- `auto`: try `json_schema`, then `json_object_schema`, then `tool_call`, falling back only when
  the server refuses the request form (HTTP 400/404/422); the first accepted form is remembered.

The decoding schema is a grammar-friendly projection of the action space (one object form per
monitor type and per action primitive, required keys, whole-number counts, enum of action names).
Value patterns and "exactly one of" constraints are left to `validate_program`, whose violations go
back to the model in the repair rounds: some servers' schema-to-grammar converters reject them.
"""

from __future__ import annotations

import json
import re
from typing import Any

from protoact.action_space import ActionSpace

MODES = ("auto", "json_schema", "json_object_schema", "tool_call", "json_object")
AUTO_ORDER = ("json_schema", "json_object_schema", "tool_call")
FORM_REFUSED_STATUS = {400, 404, 415, 422, 501}


def _value_schema(kind_name: str, space: ActionSpace, description: str) -> dict[str, Any]:
    kind = space.value_kinds[kind_name]
    if kind.integer:
        return {"type": "integer", "minimum": kind.minimum if kind.minimum is not None else 0}
    if kind.enum_of == "actions":
        return {"type": "string", "enum": list(space.actions)}
    schema: dict[str, Any] = {"type": "string", "minLength": 1}
    if description:
        schema["description"] = description
    return schema


def _item_schema(spec: Any, space: ActionSpace) -> dict[str, Any]:
    props: dict[str, Any] = {spec.label_key: {"type": "string", "const": spec.name}}
    for p in spec.parameters.values():
        props[p.name] = _value_schema(p.kind, space, p.description)
    for key, kind_name in spec.extra.known_kinds.items():
        props.setdefault(key, _value_schema(kind_name, space, ""))
    required = [spec.label_key, *spec.required]
    return {"type": "object", "properties": props, "required": required, "additionalProperties": False}


def decoding_schema(space: ActionSpace) -> dict[str, Any]:
    """The action-program schema sent to the server for constrained decoding."""
    monitor = {"anyOf": [_item_schema(m, space) for m in space.monitors.values()]}
    action = {"anyOf": [_item_schema(a, space) for a in space.actions.values()]}
    stage = {"type": "object", "additionalProperties": False, "required": ["monitor", "subtasks"],
             "properties": {"monitor": {"type": "array", "minItems": 1, "items": monitor},
                            "subtasks": {"type": "array", "minItems": 1, "items": action}}}
    return {"type": "object", "additionalProperties": False, "required": ["stages"],
            "properties": {"stages": {"type": "array", "minItems": 1, "items": stage}}}


def request_for(mode: str, schema: dict[str, Any], name: str) -> dict[str, Any]:
    """Keyword arguments for `ChatClient.chat` that ask for `schema` in the given form."""
    if mode == "json_schema":
        return {"response_format": {"type": "json_schema",
                                    "json_schema": {"name": name, "schema": schema, "strict": False}}}
    if mode == "json_object_schema":
        return {"response_format": {"type": "json_object", "schema": schema}}
    if mode == "json_object":
        return {"response_format": {"type": "json_object"}}
    if mode == "tool_call":
        return {"tools": [{"type": "function", "function": {
                    "name": name, "description": f"Return the {name.replace('_', ' ')}.", "parameters": schema}}],
                "tool_choice": {"type": "function", "function": {"name": name}}}
    raise ValueError(f"unknown structured-output mode {mode!r}")


_FENCE = re.compile(r"```(?:json)?\s*\n(.*?)```", re.S)


def extract_json(text: str) -> Any:
    """The JSON value in a reply: the whole text, a fenced block, or the outermost {...} / [...].
    Raises ValueError naming the problem."""
    stripped = text.strip()
    if not stripped:
        raise ValueError("the reply is empty")
    candidates = [stripped]
    candidates += [m.group(1).strip() for m in _FENCE.finditer(text)]
    for open_, close in (("{", "}"), ("[", "]")):
        start, end = stripped.find(open_), stripped.rfind(close)
        if 0 <= start < end:
            candidates.append(stripped[start:end + 1])
    first_error = None
    for c in candidates:
        try:
            return json.loads(c)
        except json.JSONDecodeError as exc:
            first_error = first_error or exc
    assert first_error is not None
    raise ValueError(f"the reply is not valid JSON ({first_error.msg} at line {first_error.lineno} "
                     f"column {first_error.colno})")
