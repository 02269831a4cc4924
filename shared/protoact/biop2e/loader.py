from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

from protoact.action_space import LoadedProgram, Quirk, load_program_file
from protoact.errors import InputFileError
from protoact.ir import IntermediateParse, parse_ir
from protoact.textfiles import read_text_file

PROTOCOL_FILE = "original_protocol.txt"
NOTES_FILE = "protocol_specific_notes.txt"
IR_FILE = "monitor_subtask_annotation.txt"
ANNOTATION_FILE = "action_function_annotation.json"
_KNOWN_FILES = (PROTOCOL_FILE, NOTES_FILE, IR_FILE, ANNOTATION_FILE)


@dataclass
class BioP2EProtocol:
    slug: str
    path: Path
    files: dict[str, Path] = field(default_factory=dict)

    def _text(self, name: str) -> str | None:
        p = self.files.get(name)
        return read_text_file(p) if p else None

    @cached_property
    def protocol_text(self) -> str | None:
        return self._text(PROTOCOL_FILE)

    @cached_property
    def notes_text(self) -> str | None:
        return self._text(NOTES_FILE)

    @cached_property
    def annotation_text(self) -> str | None:
        return self._text(IR_FILE)

    @cached_property
    def annotation_ir(self) -> IntermediateParse | None:
        text = self.annotation_text
        return parse_ir(text, source=str(self.files[IR_FILE])) if text is not None else None

    @cached_property
    def ground_truth(self) -> LoadedProgram | None:
        p = self.files.get(ANNOTATION_FILE)
        return load_program_file(p) if p else None

    @property
    def program(self) -> dict[str, Any] | None:
        gt = self.ground_truth
        return gt.program if gt else None

    @property
    def quirks(self) -> list[Quirk]:
        gt = self.ground_truth
        return gt.quirks if gt else []


def _is_protocol_dir(path: Path) -> bool:
    return any((path / name).is_file() for name in _KNOWN_FILES)


def load_protocol_folder(path: Path) -> BioP2EProtocol:
    path = Path(path)
    if not path.is_dir():
        raise InputFileError("protocol folder not found", source=str(path))
    files = {name: path / name for name in _KNOWN_FILES if (path / name).is_file()}
    if not files:
        raise InputFileError(f"not a BioP2E protocol folder (none of {', '.join(_KNOWN_FILES)})", source=str(path))
    return BioP2EProtocol(slug=path.name, path=path, files=files)


def find_protocol_dirs(root: Path) -> list[Path]:
    root = Path(root)
    if not root.exists():
        raise InputFileError("folder not found", source=str(root))
    if not root.is_dir():
        raise InputFileError("not a folder", source=str(root))
    if _is_protocol_dir(root):
        return [root]
    dirs = sorted(p for p in root.iterdir() if p.is_dir() and _is_protocol_dir(p))
    if not dirs:
        raise InputFileError("no BioP2E protocol folders (<slug>/original_protocol.txt ...) inside", source=str(root))
    return dirs


def load_dataset(root: Path, *, require: tuple[str, ...] = ()) -> list[BioP2EProtocol]:
    """All protocol folders under `root`, sorted by slug. `require` names files every folder must have."""
    protocols = [load_protocol_folder(d) for d in find_protocol_dirs(root)]
    for p in protocols:
        missing = [name for name in require if name not in p.files]
        if missing:
            raise InputFileError(f"missing {', '.join(missing)}", source=str(p.path))
    return protocols
