"""`protoact parse --batch DIR --out OUTDIR [--jobs N]`: every protocol under a folder, in one process
(or N worker processes, with the same outputs).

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
from typing import Any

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
              no_rag: bool, top_k: int, progress: bool, jobs: int = 1) -> bool:
    """Parse every protocol; True when at least one succeeded (or there was none to parse).

    `jobs` > 1: that many worker processes parse the files (each loads the backend and retriever
    once); every file is parsed exactly as in one process, and the outputs and `summary.json` are
    the same."""
    from tqdm import tqdm

    files = find_protocols(folder)
    out.mkdir(parents=True, exist_ok=True)
    setup = (backend, conventions, kb, no_rag)
    work = [(name, path, notes, out, fmt, no_rag, top_k) for name, path, notes in files]
    bar = {"desc": "parse", "unit": "protocol", "disable": not progress, "total": len(files)}
    if jobs > 1 and len(files) > 1:
        from concurrent.futures import ProcessPoolExecutor
        from multiprocessing import get_context

        # spawn: a fresh interpreter per worker (no forked locks of the tokenizer's or BLAS's threads)
        with ProcessPoolExecutor(max_workers=min(jobs, len(files)), mp_context=get_context("spawn"),
                                 initializer=_start_worker, initargs=setup) as pool:
            summary = list(tqdm(pool.map(_parse_file, work), **bar))
    else:
        _start_worker(*setup)
        summary = [_parse_file(job) for job in tqdm(work, **bar)]
    failed = sum(1 for entry in summary if not entry["ok"])
    (out / "summary.json").write_text(json.dumps({"conventions": conventions, "format": fmt, "files": summary},
                                                 indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    typer.echo(f"parsed {len(files) - failed} of {len(files)} protocol(s) into {out}"
               + (f"; {failed} failed (see *.error.json)" if failed else ""), err=True)
    return not files or failed < len(files)


_worker: dict[str, Any] = {}  # this process's backend and retriever (`_start_worker`)


def _start_worker(backend: str, conventions: str, kb: list[Path] | None, no_rag: bool) -> None:
    from protoact.conventions import apply as apply_conventions
    from protoact.pipeline.backends import get_backend
    from protoact.pipeline.retrieval import open_retriever

    _worker["engine"] = apply_conventions(get_backend(backend), conventions)
    _worker["retriever"] = None if no_rag else open_retriever(kb)


def _parse_file(job: tuple[str, Path, Path | None, Path, str, bool, int]) -> dict[str, Any]:
    """Parse one file and write its output (or its error); its `summary.json` entry."""
    from protoact.errors import ProtoActError
    from protoact.pipeline import run_pipeline
    from protoact.pipeline.record import build_record
    from protoact.pipeline.stages import MAX_PROTOCOL_CHARS
    from protoact.textfiles import read_text_file

    name, path, notes, out, fmt, no_rag, top_k = job
    try:
        text = read_text_file(path, max_bytes=4 * MAX_PROTOCOL_CHARS)
        notes_text = read_text_file(notes) if notes else None
        result = run_pipeline(text, notes_text, backend=_worker["engine"], retriever=_worker["retriever"], top_k=top_k,
                              use_rag=not no_rag)
        body = build_record(result) if fmt == "record" else result.schema.program
        (out / f"{name}.json").write_text(json.dumps(body, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
        return {"name": name, "file": str(path), "ok": True}
    except (ProtoActError, OSError, UnicodeError, ValueError) as exc:
        error = {"file": str(path), "error": f"{type(exc).__name__}: {exc}"}
        (out / f"{name}.error.json").write_text(json.dumps(error, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
        return {"name": name, "file": str(path), "ok": False, "error": error["error"]}
