"""Reading user-supplied text files with one-line, file-naming errors."""

from __future__ import annotations

from pathlib import Path

from protoact.errors import InputFileError


def read_text_file(path: Path, *, allow_empty: bool = False, max_bytes: int | None = None) -> str:
    path = Path(path)
    if not path.exists():
        raise InputFileError("file not found", source=str(path))
    if path.is_dir():
        raise InputFileError("is a folder, expected a text file", source=str(path))
    raw = path.read_bytes()
    if max_bytes is not None and len(raw) > max_bytes:
        raise InputFileError(f"file is {len(raw)} bytes; the limit is {max_bytes}", source=str(path))
    if b"\x00" in raw:
        raise InputFileError("binary file (contains NUL bytes), expected UTF-8 text", source=str(path))
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputFileError(f"not UTF-8 text (invalid byte at offset {exc.start})", source=str(path)) from None
    if not allow_empty and not text.strip():
        raise InputFileError("file is empty", source=str(path))
    return text
