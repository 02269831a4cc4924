"""Pydantic models of an action program, derived from the action space at import time."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from protoact.action_space.spec import load_action_space
from protoact.action_space.validation import validate_program
from protoact.errors import ValidationFailed

_SPACE = load_action_space()
MonitorType = Literal[tuple(_SPACE.monitors)]  # type: ignore[valid-type]
ActionName = Literal[tuple(_SPACE.actions)]  # type: ignore[valid-type]


class Monitor(BaseModel):
    """A monitor condition; its parameters are extra fields named as in the action space."""

    model_config = ConfigDict(extra="allow")
    type: MonitorType  # type: ignore[valid-type]

    @property
    def params(self) -> dict[str, Any]:
        return dict(self.model_extra or {})


class Subtask(BaseModel):
    """One action primitive with its parameters as extra fields."""

    model_config = ConfigDict(extra="allow")
    action: ActionName  # type: ignore[valid-type]

    @property
    def params(self) -> dict[str, Any]:
        return dict(self.model_extra or {})


class Stage(BaseModel):
    model_config = ConfigDict(extra="forbid")
    monitor: list[Monitor] = Field(default_factory=list)
    subtasks: list[Subtask] = Field(default_factory=list)


class ActionProgram(BaseModel):
    """A validated action program. Construction runs the full action-space validation."""

    model_config = ConfigDict(extra="forbid")
    stages: list[Stage]

    @model_validator(mode="before")
    @classmethod
    def _check_against_action_space(cls, data: Any) -> Any:
        problems = validate_program(data, _SPACE)
        if problems:
            raise ValidationFailed(
                f"{len(problems)} violation(s); first: {problems[0]}", details=[p.to_dict() for p in problems]
            )
        return data

    def to_dict(self) -> dict[str, Any]:
        return self.model_dump(mode="json")
