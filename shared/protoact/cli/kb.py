"""`protoact kb ...`: manage the persistent knowledge base of annotated examples.

Mounted by `protoact.cli.main` as `app.add_typer(kb.app, name="kb")`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any

import typer

from protoact.cli.common import cli_errors

app = typer.Typer(help="Manage the knowledge base of annotated examples (Chroma + offline MiniLM).",
                  no_args_is_help=True, pretty_exceptions_enable=False, add_completion=False)

KBDirOpt = Annotated[Path | None, typer.Option("--kb-dir", help="Knowledge-base folder (default: setting kb_dir)")]
CollectionOpt = Annotated[str | None, typer.Option("--collection", help="Chroma collection (default: setting kb_collection)")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print JSON")]


def _open(kb_dir: Path | None, collection: str | None, **chunking: Any):
    from protoact.kb import KnowledgeBase

    return KnowledgeBase.from_settings(path=kb_dir, collection=collection, **chunking)


def _echo_json(data: Any) -> None:
    typer.echo(json.dumps(data, indent=2, ensure_ascii=False))


@app.command()
@cli_errors
def add(
    paths: Annotated[list[Path], typer.Argument(help="BioP2E-format folders (<slug>/...), folders of them, or annotated .txt files")],
    kb_dir: KBDirOpt = None,
    collection: CollectionOpt = None,
    chunk_size: Annotated[int | None, typer.Option("--chunk-size", help="Characters per chunk (default: setting kb_chunk_size)")] = None,
    chunk_overlap: Annotated[int | None, typer.Option("--chunk-overlap", help="Characters shared by neighbouring chunks")] = None,
    as_json: JsonOpt = False,
) -> None:
    """Add annotated examples; content already present (same hash) is skipped. All or nothing."""
    kb = _open(kb_dir, collection, chunk_size=chunk_size, chunk_overlap=chunk_overlap)
    report = kb.add(paths)
    if as_json:
        _echo_json(report.to_dict())
        return
    for e in report.added:
        typer.echo(f"added {e.id}  {e.title}  ({e.chunks} chunk(s), {e.chars} chars)")
    for d in report.duplicates:
        typer.echo(f"skipped {d['id']}  {d['source']}  (same content as {d['existing_source']})")
    typer.echo(f"{len(report.added)} added, {len(report.duplicates)} duplicate(s) skipped in "
               f"{report.duration_ms:.0f} ms; knowledge base: {kb.path}", err=True)


@app.command("list")
@cli_errors
def list_entries(kb_dir: KBDirOpt = None, collection: CollectionOpt = None, as_json: JsonOpt = False) -> None:
    """List the entries (one per annotated example)."""
    kb = _open(kb_dir, collection)
    entries = kb.list()
    if as_json:
        _echo_json(entries)
        return
    for e in entries:
        typer.echo(f"{e['id']}  {e['title']}  {e['kind']}  {e['chunks']} chunk(s)  {e['chars']} chars  {e['added_at']}")
    typer.echo(f"{len(entries)} entr{'y' if len(entries) == 1 else 'ies'} in {kb.path}", err=True)


@app.command()
@cli_errors
def search(
    text: Annotated[str, typer.Argument(help="Query text (a protocol, or a phrase)")],
    k: Annotated[int, typer.Option("-k", "--top-k", min=1, help="How many chunks to return")] = 5,
    kb_dir: KBDirOpt = None,
    collection: CollectionOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """The k chunks most similar to TEXT (cosine distance, nearest first)."""
    kb = _open(kb_dir, collection)
    refs = kb.search(text, k)
    if as_json:
        _echo_json([r.to_dict() for r in refs])
        return
    for rank, r in enumerate(refs, start=1):
        first = " ".join(r.text.split())[:100]
        typer.echo(f"{rank}. {r.id}  {r.source}  distance {r.distance:.3f}  | {first}")
    if not refs:
        typer.echo("the knowledge base is empty; add examples with `protoact kb add PATH`", err=True)


@app.command()
@cli_errors
def remove(
    entry_id: Annotated[str, typer.Argument(help="Entry id (or a unique prefix of at least 4 characters)")],
    kb_dir: KBDirOpt = None,
    collection: CollectionOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Remove one entry and all its chunks."""
    kb = _open(kb_dir, collection)
    entry = kb.remove(entry_id)
    if as_json:
        _echo_json(entry)
    else:
        typer.echo(f"removed {entry['id']}  {entry['title']}  ({entry['chunks']} chunk(s))")
