"""The action space, loaded from `schemas/action_space.yaml` (the single source of truth)."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any, Literal

import yaml

from protoact.errors import ConfigurationError

ItemKind = Literal["action", "monitor"]


@dataclass(frozen=True)
class ValueKind:
    name: str
    description: str = ""
    units: tuple[str, ...] = ()
    pattern: re.Pattern[str] | None = None
    symbolic: bool = False
    symbols: tuple[str, ...] = ()  # when given, the only symbolic values admitted ("room temperature", "on ice")
    integer: bool = False
    minimum: int | None = None
    enum_of: str | None = None

    def check(self, value: Any, space: ActionSpace) -> str | None:
        """Return why `value` is not of this kind, or None when it is."""
        if self.integer:
            if isinstance(value, bool):
                return "expected a whole number, got a boolean"
            if isinstance(value, int):
                number = value
            elif isinstance(value, str) and value.strip().isdigit():
                number = int(value.strip())
            else:
                return f"expected a whole number (int or digit string), got {value!r}"
            if self.minimum is not None and number < self.minimum:
                return f"must be at least {self.minimum}, got {number}"
            return None
        if not isinstance(value, str):
            return f"expected a string, got {type(value).__name__}"
        text = value.strip()
        if not text:
            return "must not be empty"
        if self.enum_of == "actions":
            return None if text in space.actions else f"{text!r} is not an action primitive"
        if self.pattern is not None and not self.pattern.match(text):
            if self.symbolic and not text[0].isdigit() and not text.startswith("-"):
                if self.symbols and text not in self.symbols:
                    return f"{text!r} is not a {self.name} (symbolic values: {', '.join(self.symbols)})"
                return None
            return f"{text!r} is not a {self.name} (expected units: {', '.join(self.units)})"
        from protoact.quantities import malformed_reason

        return malformed_reason(self.name, text)


@dataclass(frozen=True)
class ParameterSpec:
    name: str
    kind: str
    required: bool
    description: str = ""
    default: str | None = None


@dataclass(frozen=True)
class ConstraintSpec:
    rule: Literal["exactly_one_of"]
    fields: tuple[str, ...]
    message: str


@dataclass(frozen=True)
class ExtraParameters:
    allowed: bool = False
    description: str = ""
    forbidden: tuple[str, ...] = ()
    known_kinds: dict[str, str] = field(default_factory=dict)


@dataclass(frozen=True)
class PrimitiveSpec:
    """A monitor type or an action primitive."""

    name: str
    item_kind: ItemKind
    description: str
    parameters: dict[str, ParameterSpec]
    category: str | None = None
    constraints: tuple[ConstraintSpec, ...] = ()
    extra: ExtraParameters = field(default_factory=ExtraParameters)

    @property
    def required(self) -> list[str]:
        return [p.name for p in self.parameters.values() if p.required]

    @property
    def label_key(self) -> str:
        return "action" if self.item_kind == "action" else "type"


@dataclass(frozen=True)
class ActionSpace:
    version: int
    value_kinds: dict[str, ValueKind]
    monitors: dict[str, PrimitiveSpec]
    actions: dict[str, PrimitiveSpec]
    source: Path

    def primitive(self, item_kind: ItemKind, name: str) -> PrimitiveSpec | None:
        return (self.actions if item_kind == "action" else self.monitors).get(name)

    def kind_of(self, spec: PrimitiveSpec, key: str) -> ValueKind | None:
        if key in spec.parameters:
            return self.value_kinds[spec.parameters[key].kind]
        kind = spec.extra.known_kinds.get(key)
        return self.value_kinds.get(kind or "text") if spec.extra.allowed else None

    def describe(self) -> str:
        """A compact, human-readable listing (used to inject the action space into LLM prompts)."""
        lines = ["Monitor types:"]
        for m in self.monitors.values():
            params = ", ".join(f"{p.name}{'' if p.required else '?'}" for p in m.parameters.values())
            lines.append(f"- {m.name}({params}): {m.description}")
        lines.append("Action primitives:")
        for a in self.actions.values():
            params = ", ".join(f"{p.name}{'' if p.required else '?'}" for p in a.parameters.values())
            if a.extra.allowed:
                params += ", <device-specific keys such as " + ", ".join(a.extra.known_kinds) + ">"
            extra = "".join(f" {c.message}." for c in a.constraints)
            lines.append(f"- {a.name}({params}): {a.description}{extra}")
        return "\n".join(lines)


def _primitive(name: str, item_kind: ItemKind, raw: dict[str, Any], kinds: dict[str, ValueKind]) -> PrimitiveSpec:
    params = {}
    for pname, praw in (raw.get("parameters") or {}).items():
        if praw["kind"] not in kinds:
            raise ConfigurationError(f"{name}.{pname}: unknown value kind {praw['kind']!r}")
        params[pname] = ParameterSpec(
            name=pname,
            kind=praw["kind"],
            required=bool(praw.get("required", True)),
            description=praw.get("description", ""),
            default=praw.get("default"),
        )
    constraints = tuple(
        ConstraintSpec(rule=c["rule"], fields=tuple(c["fields"]), message=c.get("message", ""))
        for c in raw.get("constraints") or ()
    )
    for c in constraints:
        if c.rule != "exactly_one_of":
            raise ConfigurationError(f"{name}: unknown constraint rule {c.rule!r}")
    extra_raw = raw.get("extra_parameters") or {}
    extra = ExtraParameters(
        allowed=bool(extra_raw.get("allowed", False)),
        description=extra_raw.get("description", ""),
        forbidden=tuple(extra_raw.get("forbidden") or ()),
        known_kinds=dict(extra_raw.get("known_kinds") or {}),
    )
    return PrimitiveSpec(
        name=name,
        item_kind=item_kind,
        description=raw.get("description", ""),
        parameters=params,
        category=raw.get("category"),
        constraints=constraints,
        extra=extra,
    )


def parse_action_space(raw: dict[str, Any], source: Path) -> ActionSpace:
    kinds = {
        name: ValueKind(
            name=name,
            description=k.get("description", ""),
            units=tuple(k.get("units") or ()),
            pattern=re.compile(k["pattern"]) if k.get("pattern") else None,
            symbolic=bool(k.get("symbolic", False) or k.get("symbols")),
            symbols=tuple(k.get("symbols") or ()),
            integer=bool(k.get("integer", False)),
            minimum=k.get("minimum"),
            enum_of=k.get("enum_of"),
        )
        for name, k in raw["value_kinds"].items()
    }
    monitors = {n: _primitive(n, "monitor", r, kinds) for n, r in raw["monitors"].items()}
    actions = {n: _primitive(n, "action", r, kinds) for n, r in raw["actions"].items()}
    return ActionSpace(version=raw.get("version", 1), value_kinds=kinds, monitors=monitors, actions=actions, source=source)


@lru_cache(maxsize=8)
def load_action_space(path: Path | None = None) -> ActionSpace:
    if path is None:
        from protoact.config import get_settings

        path = get_settings().action_space_path
    try:
        # libyaml's safe loader where PyYAML was built with it: same result, 4x faster (every CLI run loads this)
        raw = yaml.load(Path(path).read_text(encoding="utf-8"), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except OSError as exc:
        raise ConfigurationError(f"cannot read the action space: {exc}", source=str(path)) from exc
    return parse_action_space(raw, Path(path))
