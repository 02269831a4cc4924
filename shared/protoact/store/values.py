"""What both databases can store, checked before anything is written. PostgreSQL refuses NUL in
text and NaN/Infinity in JSON; no encoder writes a lone UTF-16 surrogate; integers beyond 64 bits
overflow both; and a value nested hundreds of levels deep breaks readers. A value that passes here
can be written and read back by SQLite and PostgreSQL alike."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from protoact.errors import InputError

INT64_MAX = 2**63 - 1


@dataclass(frozen=True)
class ValueLimits:
    max_depth: int = 32
    max_json_bytes: int = 64_000


_process_limits = ValueLimits()


def configure(settings: Any) -> ValueLimits:
    """Set this process's limits from its settings object (API and worker call it at start)."""
    global _process_limits
    _process_limits = ValueLimits(max_depth=settings.max_json_depth, max_json_bytes=settings.max_metadata_bytes)
    return _process_limits


def current_limits() -> ValueLimits:
    return _process_limits


def _escape(part: Any) -> str:
    return str(part).replace("~", "~0").replace("/", "~1")


def text_problem(value: str) -> str | None:
    """Why a string cannot be stored, or None."""
    if "\x00" in value:
        return "contains a NUL character"
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        return "contains a lone UTF-16 surrogate (not a Unicode character)"
    return None


def value_problems(value: Any, *, limits: ValueLimits | None = None, pointer: str = "") -> list[dict[str, str]]:
    """Every problem in a JSON-like value, each with its JSON pointer (iterative: no recursion limit)."""
    limits = limits or _process_limits
    problems: list[dict[str, str]] = []
    stack: list[tuple[Any, str, int]] = [(value, pointer, 0)]
    while stack and len(problems) < 20:
        item, where, depth = stack.pop()
        if isinstance(item, str):
            why = text_problem(item)
            if why:
                problems.append({"pointer": where, "message": why})
        elif isinstance(item, bool) or item is None:
            continue
        elif isinstance(item, int):
            if not -INT64_MAX - 1 <= item <= INT64_MAX:
                problems.append({"pointer": where, "message": "integer out of the 64-bit range"})
        elif isinstance(item, float):
            if not math.isfinite(item):
                problems.append({"pointer": where, "message": "NaN and Infinity are not JSON numbers"})
        elif isinstance(item, dict | list | tuple):
            if depth >= limits.max_depth:
                problems.append({"pointer": where, "message": f"nested deeper than {limits.max_depth} levels"})
                continue
            pairs = item.items() if isinstance(item, dict) else enumerate(item)
            for key, child in pairs:
                child_at = f"{where}/{_escape(key)}"
                if isinstance(key, str):
                    why = text_problem(key)
                    if why:
                        problems.append({"pointer": child_at, "message": f"key {why}"})
                        continue
                stack.append((child, child_at, depth + 1))
    return problems


def finite_or_none(value: Any) -> Any:
    """A copy with NaN and Infinity replaced by null (what JSON can say)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite_or_none(v) for v in value]
    return value


def check_value(value: Any, *, pointer: str = "", what: str = "value", limits: ValueLimits | None = None) -> None:
    problems = value_problems(value, limits=limits, pointer=pointer)
    if problems:
        first = problems[0]
        raise InputError(f"{what} cannot be stored: {first['pointer'] or '/'}: {first['message']}", details=problems)


def check_json_size(value: Any, *, pointer: str, what: str, limits: ValueLimits | None = None) -> None:
    import json

    limit = (limits or _process_limits).max_json_bytes
    size = len(json.dumps(value, ensure_ascii=False, separators=(",", ":")).encode("utf-8"))
    if size > limit:
        from protoact.errors import PayloadTooLarge

        raise PayloadTooLarge(f"{what} is {size} bytes as JSON; the limit is {limit}",
                              details=[{"pointer": pointer, "message": f"longer than {limit} bytes"}])
