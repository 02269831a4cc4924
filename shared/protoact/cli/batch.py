"""`protoact parse --batch DIR --out OUTDIR`: every protocol under a folder, in one process.

Inputs: `NAME.txt` files directly under DIR (not `*.ann`/notes files), and `<slug>/original_protocol.txt`
(the BioP2E layout; its `protocol_specific_notes.txt`, when present, are the reviewer notes).
Outputs: `OUTDIR/NAME.json` (the action program, or the parse record with `--format record`); a
file that fails gets `OUTDIR/NAME.error.json` (`{"file", "error"}`) and the rest go on;
`OUTDIR/summary.json` lists every file with its outcome. The command fails (exit 1) only when every
file failed.
"""

from __future__ import annotations

import json
from pathlib import Path

import typer

_SKIP_SUFFIXES = ("_notes.txt", ".notes.txt")


def find_protocols(folder: Path) -> list[tuple[str, Path, Path | None]]:
    """(name, protocol file, notes file or None), sorted by name."""
    if not folder.is_dir():
        from protoact.errors import InputError

        raise InputError(f"{folder}: not a folder")
    found: dict[str, tuple[Path, Path | None]] = {}
    for path in sorted(folder.glob("*.txt")):
        if path.is_file() and not path.name.endswith(_SKIP_SUFFIXES):
            found[path.stem] = (path, None)
    for path in sorted(folder.glob("*/original_protocol.txt")):
        notes = path.parent / "protocol_specific_notes.txt"
        found[path.parent.name] = (path, notes if notes.is_file() else None)
    return [(name, p, n) for name, (p, n) in sorted(found.items())]


def run_batch(folder: Path, out: Path, *, backend: str, fmt: str, conventions: str, kb: list[Path] | None,
              no_rag: bool, top_k: int, progress: bool) -> bool:
    """Parse every protocol; True when at least one succeeded (or there was none to parse)."""
    from tqdm import tqdm

    from protoact.conventions import apply as apply_conventions
    from protoact.errors import ProtoActError
    from protoact.pipeline import run_pipeline
    from protoact.pipeline.backends import get_backend
    from protoact.pipeline.record import build_record
    from protoact.pipeline.retrieval import open_retriever
    from protoact.pipeline.stages import MAX_PROTOCOL_CHARS
    from protoact.textfiles import read_text_file

    files = find_protocols(folder)
    out.mkdir(parents=True, exist_ok=True)
    engine = apply_conventions(get_backend(backend), conventions)
    retriever = None if no_rag else open_retriever(kb)
    summary = []
    failed = 0
    for name, path, notes in tqdm(files, desc="parse", unit="protocol", disable=not progress):
        try:
            text = read_text_file(path, max_bytes=4 * MAX_PROTOCOL_CHARS)
            notes_text = read_text_file(notes) if notes else None
            result = run_pipeline(text, notes_text, backend=engine, retriever=retriever, top_k=top_k, use_rag=not no_rag)
            body = build_record(result) if fmt == "record" else result.schema.program
            (out / f"{name}.json").write_text(json.dumps(body, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
            summary.append({"name": name, "file": str(path), "ok": True})
        except (ProtoActError, OSError, UnicodeError, ValueError) as exc:
            failed += 1
            error = {"file": str(path), "error": f"{type(exc).__name__}: {exc}"}
            (out / f"{name}.error.json").write_text(json.dumps(error, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
            summary.append({"name": name, "file": str(path), "ok": False, "error": error["error"]})
    (out / "summary.json").write_text(json.dumps({"conventions": conventions, "format": fmt, "files": summary},
                                                 indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    typer.echo(f"parsed {len(files) - failed} of {len(files)} protocol(s) into {out}"
               + (f"; {failed} failed (see *.error.json)" if failed else ""), err=True)
    return not files or failed < len(files)
