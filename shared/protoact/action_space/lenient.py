"""A lenient reader for real-world action-program files.

Ground-truth and LLM-produced files have quirks (padded names, int counts, keys outside the
schema). Metrics must score them as they are, so this loader never rewrites values: it only strips
white space around labels (which the metric procedure does too) and reports every quirk it sees.
It raises only for input that is not an action program at all.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from protoact.action_space.spec import ActionSpace, load_action_space
from protoact.action_space.validation import validate_item
from protoact.errors import InputError, InputFileError


@dataclass(frozen=True)
class Quirk:
    pointer: str
    code: str
    message: str

    def to_dict(self) -> dict[str, str]:
        return asdict(self)


@dataclass
class LoadedProgram:
    program: dict[str, Any]
    quirks: list[Quirk] = field(default_factory=list)
    source: str | None = None


def read_json_file(path: Path) -> Any:
    """Read a JSON file, turning every way it can be unusable into one InputFileError line."""
    path = Path(path)
    if not path.exists():
        raise InputFileError("file not found", source=str(path))
    if path.is_dir():
        raise InputFileError("is a folder, expected a JSON file", source=str(path))
    raw = path.read_bytes()
    if not raw.strip():
        raise InputFileError("file is empty", source=str(path))
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputFileError(f"not UTF-8 text (byte {exc.start})", source=str(path)) from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputFileError(f"invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}", source=str(path)) from None


def load_program_lenient(data: Any, *, source: str | None = None, space: ActionSpace | None = None) -> LoadedProgram:
    space = space or load_action_space()
    if not isinstance(data, dict) or not isinstance(data.get("stages"), list):
        raise InputError("not an action program: expected a JSON object with a 'stages' list", source=source)
    quirks: list[Quirk] = []
    stages_out = []
    for s, stage in enumerate(data["stages"]):
        if not isinstance(stage, dict):
            quirks.append(Quirk(f"/stages/{s}", "not_an_object", "stage is not an object; ignored"))
            continue
        stage_out: dict[str, Any] = {}
        for field_name, label_key, item_kind in (("monitor", "type", "monitor"), ("subtasks", "action", "action")):
            items = stage.get(field_name)
            if items is None:
                quirks.append(Quirk(f"/stages/{s}/{field_name}", "missing_list", f"stage has no {field_name!r}; read as empty"))
                items = []
            if not isinstance(items, list):
                quirks.append(Quirk(f"/stages/{s}/{field_name}", "not_a_list", f"{field_name!r} is not a list; read as empty"))
                items = []
            out_items = []
            for i, item in enumerate(items):
                where = f"/stages/{s}/{field_name}/{i}"
                if not isinstance(item, dict):
                    quirks.append(Quirk(where, "not_an_object", f"{item_kind} is not an object; ignored"))
                    continue
                item = dict(item)
                label = item.get(label_key)
                if isinstance(label, str) and label != label.strip():
                    quirks.append(Quirk(f"{where}/{label_key}", "padded_name", f"{label!r} has surrounding white space; stripped"))
                    item[label_key] = label.strip()
                if item_kind == "action" and item.get("action") == "repeat" and isinstance(item.get("count"), int):
                    quirks.append(Quirk(f"{where}/count", "int_count", "repeat.count is an integer where a string is usual"))
                for v in validate_item(item, item_kind, ("stages", s, field_name, i), space):
                    quirks.append(Quirk(v.pointer, v.code, v.message))
                out_items.append(item)
            stage_out[field_name] = out_items
        stages_out.append(stage_out)
    return LoadedProgram(program={"stages": stages_out}, quirks=quirks, source=source)


def load_program_file(path: Path, *, space: ActionSpace | None = None) -> LoadedProgram:
    return load_program_lenient(read_json_file(path), source=str(path), space=space)
