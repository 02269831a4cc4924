"""`protoact judge PROTOCOL.txt PARSE.txt`: LLM rating of an intermediate parse (openai backend).

Mounted by `protoact.cli.main` as `app.command(name="judge")(judge_command)`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from protoact.cli.common import cli_errors


@cli_errors
def judge_command(
    protocol: Annotated[Path, typer.Argument(help="The free-text protocol")],
    parse: Annotated[Path, typer.Argument(help="Its intermediate parse (Monitor Condition / Subtask text)")],
    with_info: Annotated[bool, typer.Option("--info", help="Include model, token counts and repair rounds")] = False,
) -> None:
    """Rate PARSE against PROTOCOL from 1 to 5 (steps of 0.5); prints {score, advantages, main_problems, summary}."""
    from protoact.pipeline.llm.judge import judge_parse
    from protoact.textfiles import read_text_file

    result = judge_parse(read_text_file(protocol), read_text_file(parse))
    out = result.to_dict()
    if not with_info:
        out.pop("info", None)
    typer.echo(json.dumps(out, indent=2, ensure_ascii=False))
