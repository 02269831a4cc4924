"""Turning paths into knowledge-base documents (one document per annotated example).

Two input forms are accepted:
- a BioP2E-format folder `<slug>/` holding at least `original_protocol.txt` and
  `monitor_subtask_annotation.txt` (notes and the JSON program may be present; they are not indexed);
- a plain annotated text file (for example "Original Procedure: ... Parsing Result: ..."), indexed as is.

A folder that is neither is searched one level deep for protocol folders and `.txt` files.
Every problem is an InputFileError naming the path; nothing is written before all inputs are read.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

from protoact.biop2e import IR_FILE, PROTOCOL_FILE
from protoact.errors import InputFileError, IRSyntaxError
from protoact.ir import parse_ir, write_ir
from protoact.textfiles import read_text_file

TEXT_SUFFIXES = (".txt",)  # what a folder scan picks up; a file named explicitly may have any name
MAX_DOCUMENT_BYTES = 2_000_000
PROTOCOL_HEADING = "Original Procedure:"
PARSE_HEADING = "Parsing Result:"


@dataclass(frozen=True)
class KBDocument:
    title: str
    source: str
    kind: str  # "biop2e" | "text"
    text: str

    @property
    def content_hash(self) -> str:
        return hashlib.sha256(self.text.encode("utf-8")).hexdigest()

    @property
    def entry_id(self) -> str:
        return self.content_hash[:16]


def normalise_text(text: str) -> str:
    text = text.replace("\r\n", "\n").replace("\r", "\n").lstrip("\ufeff")
    return "\n".join(line.rstrip() for line in text.split("\n")).strip() + "\n"


def _biop2e_document(folder: Path) -> KBDocument:
    protocol_path, ir_path = folder / PROTOCOL_FILE, folder / IR_FILE
    missing = [p.name for p in (protocol_path, ir_path) if not p.is_file()]
    if missing:
        raise InputFileError(f"protocol folder lacks {', '.join(missing)} (both are needed for the knowledge base)",
                             source=str(folder))
    protocol = read_text_file(protocol_path, max_bytes=MAX_DOCUMENT_BYTES)
    ir_text = read_text_file(ir_path, max_bytes=MAX_DOCUMENT_BYTES)
    try:
        ir = parse_ir(ir_text, strict=False, source=str(ir_path))
    except IRSyntaxError as exc:
        raise InputFileError(f"not a Monitor Condition/Subtask annotation: {exc.message}", source=str(ir_path)) from None
    text = f"{PROTOCOL_HEADING}\n{normalise_text(protocol).strip()}\n\n{PARSE_HEADING}\n\n{write_ir(ir)}"
    return KBDocument(title=folder.name, source=str(folder.resolve()), kind="biop2e", text=normalise_text(text))


def _text_document(path: Path) -> KBDocument:
    text = read_text_file(path, max_bytes=MAX_DOCUMENT_BYTES)
    return KBDocument(title=path.stem, source=str(path.resolve()), kind="text", text=normalise_text(text))


def _is_protocol_folder(path: Path) -> bool:
    return (path / PROTOCOL_FILE).is_file() or (path / IR_FILE).is_file()


def documents_from_path(path: Path) -> list[KBDocument]:
    path = Path(path)
    if not path.exists():
        raise InputFileError("not found", source=str(path))
    if path.is_file():
        return [_text_document(path)]
    if _is_protocol_folder(path):
        return [_biop2e_document(path)]
    docs: list[KBDocument] = []
    for child in sorted(path.iterdir()):
        if child.is_dir() and _is_protocol_folder(child):
            docs.append(_biop2e_document(child))
        elif child.is_file() and child.suffix.lower() in TEXT_SUFFIXES and not child.name.startswith("."):
            docs.append(_text_document(child))
    if not docs:
        raise InputFileError("no protocol folders (<slug>/original_protocol.txt ...) or .txt files inside",
                             source=str(path))
    return docs
