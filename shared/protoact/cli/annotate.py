"""`protoact annotate FILE|DIR --out OUTDIR`: WLP entity types in brat standoff (`NAME.ann`).

Mounted by `protoact.cli.main` as `app.command(name="annotate")(annotate_command)`.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from protoact.cli.common import cli_errors, fail

PROTOCOL_IN_FOLDER = "original_protocol.txt"


def protocol_files(path: Path) -> list[tuple[str, Path]]:
    """(output name, text file) of every protocol under `path`: `NAME.txt` or `<slug>/original_protocol.txt`."""
    if path.is_file():
        name = path.parent.name if path.name == PROTOCOL_IN_FOLDER else path.stem
        return [(name, path)]
    if not path.is_dir():
        fail(f"{path}: not found")
    found = [(p.stem, p) for p in path.glob("*.txt") if p.is_file()]
    found += [(p.parent.name, p) for p in path.glob(f"*/{PROTOCOL_IN_FOLDER}") if p.is_file()]
    if not found:
        fail(f"{path}: no NAME.txt or <slug>/{PROTOCOL_IN_FOLDER} files in this folder")
    return sorted(found)


@cli_errors
def annotate_command(
    source: Annotated[Path, typer.Argument(help="A protocol text file, or a folder of NAME.txt / <slug>/original_protocol.txt")],
    out: Annotated[Path, typer.Option("--out", help="Folder for the NAME.ann files (created if missing)")],
    progress: Annotated[bool, typer.Option("--progress/--no-progress", help="Progress bar for folders")] = True,
) -> None:
    """Write brat standoff NAME.ann (T lines: Action, Reagent, Amount, ...) for every protocol text."""
    from protoact.errors import ProtoActError
    from protoact.nlp import get_tagger
    from protoact.nlp.brat import write_ann
    from protoact.textfiles import read_text_file

    files = protocol_files(source)
    if out.exists() and not out.is_dir():
        fail(f"{out}: exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    tagger = get_tagger()
    items = files
    if progress and len(files) > 1:
        from tqdm import tqdm

        items = tqdm(files, desc="annotate", unit="protocol", file=sys.stderr)
    failed = entities = 0
    for name, path in items:
        try:
            analysis = tagger.analyse(read_text_file(path))
            write_ann(out / f"{name}.ann", analysis.entities)
            entities += len(analysis.entities)
        except (ProtoActError, OSError, UnicodeError) as exc:
            failed += 1
            message = str(exc) if isinstance(exc, ProtoActError) and exc.source else f"{path}: {exc}"
            typer.echo(f"error: {message}", err=True)
    typer.echo(f"annotated {len(files) - failed} of {len(files)} protocol(s), {entities} entities, into {out}", err=True)
    if failed:
        raise typer.Exit(2)
