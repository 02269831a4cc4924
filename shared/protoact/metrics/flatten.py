"""Flattening of an action program into one list of monitors and one list of actions (METRICS.md, 0).

Robust to malformed programs: a missing/non-list ``stages``, a stage that is not a dict, a stage
lacking ``monitor`` or ``subtasks`` (treated as empty), and items that are not dicts (ignored).
Reporting such quirks is the loader's job, not the metrics'.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

ACTION_KEY = "action"
TYPE_KEY = "type"


def _items(stage: Mapping[str, Any], key: str) -> list[dict]:
    value = stage.get(key)
    if not isinstance(value, list):
        return []
    return [item for item in value if isinstance(item, dict)]


def flatten(program: Mapping[str, Any] | None) -> tuple[list[dict], list[dict]]:
    """Return ``(monitors, actions)``, each concatenated over all stages in document order."""
    monitors: list[dict] = []
    actions: list[dict] = []
    if not isinstance(program, Mapping):
        return monitors, actions
    stages = program.get("stages")
    if not isinstance(stages, list):
        return monitors, actions
    for stage in stages:
        if not isinstance(stage, Mapping):
            continue
        monitors.extend(_items(stage, "monitor"))
        actions.extend(_items(stage, "subtasks"))
    return monitors, actions


def _label(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, str):
        return value.strip()
    try:
        hash(value)
    except TypeError:
        return repr(value)
    return value


def action_name(item: Mapping[str, Any]) -> Any:
    """The action label: its name stripped of surrounding white space ("" when missing)."""
    return _label(item.get(ACTION_KEY))


def monitor_type(item: Mapping[str, Any]) -> Any:
    """The monitor label: its ``type`` (stripped of surrounding white space; "" when missing)."""
    return _label(item.get(TYPE_KEY))


def param_keys(item: Mapping[str, Any], label_key: str) -> list[str]:
    """Every key of the item except its label key, in document order."""
    return [key for key in item if key != label_key]
