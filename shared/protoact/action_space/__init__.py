"""The action space (monitor types and action primitives) and everything derived from it."""

from protoact.action_space.lenient import (
    LoadedProgram,
    Quirk,
    load_program_file,
    load_program_lenient,
    read_json_file,
)
from protoact.action_space.spec import ActionSpace, PrimitiveSpec, ValueKind, load_action_space
from protoact.action_space.validation import Violation, validate_item, validate_program

__all__ = [
    "ActionSpace",
    "LoadedProgram",
    "PrimitiveSpec",
    "Quirk",
    "ValueKind",
    "Violation",
    "load_action_space",
    "load_program_file",
    "load_program_lenient",
    "read_json_file",
    "validate_item",
    "validate_program",
]
