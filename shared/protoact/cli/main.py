"""The `protoact` command line."""

from __future__ import annotations

import json
import time
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from protoact.cli.common import cli_errors, fail

app = typer.Typer(help="ProtoAct: free-text wet-lab protocols -> schema-checked robot action programs.",
                  no_args_is_help=True, pretty_exceptions_enable=False, add_completion=False)

ScibertOpt = Annotated[Path | None, typer.Option("--scibert-model", help="Local SciBERT model folder (enables SciBERTScore)")]


class OutputFormat(StrEnum):
    text = "text"
    json = "json"
    both = "both"
    record = "record"  # {"program", "trace", "sentences", "notes", "warnings"} (protoact.pipeline.record)


class ConventionSet(StrEnum):
    biop2e = "biop2e"
    none = "none"


@app.command()
@cli_errors
def schema(write: Annotated[bool, typer.Option("--write", help="Regenerate schemas/action_program.schema.json")] = False) -> None:
    """Print the action-program JSON Schema (derived from schemas/action_space.yaml)."""
    from protoact.action_space.json_schema import render_json_schema
    from protoact.config import get_settings

    text = render_json_schema()
    if write:
        path = get_settings().schemas_dir / "action_program.schema.json"
        path.write_text(text, encoding="utf-8")
        typer.echo(f"wrote {path}", err=True)
    else:
        typer.echo(text, nl=False)


@app.command()
@cli_errors
def validate(
    program: Annotated[Path, typer.Argument(help="Action-program JSON file")],
    as_json: Annotated[bool, typer.Option("--json", help="Print violations as JSON")] = False,
) -> None:
    """List every schema violation with its JSON pointer; exit 1 if there is any."""
    from protoact.action_space import read_json_file, validate_program

    problems = validate_program(read_json_file(program))
    if as_json:
        typer.echo(json.dumps({"file": str(program), "valid": not problems,
                               "violations": [p.to_dict() for p in problems]}, indent=2, ensure_ascii=False))
    else:
        for p in problems:
            typer.echo(f"{program}:{p}")
        typer.echo(f"{program}: {'valid' if not problems else f'{len(problems)} violation(s)'}", err=True)
    if problems:
        raise typer.Exit(1)


@app.command()
@cli_errors
def score(
    gt: Annotated[Path, typer.Option("--gt", help="Ground-truth action program JSON")],
    pred: Annotated[Path, typer.Option("--pred", help="Predicted action program JSON")],
    scibert_model: ScibertOpt = None,
) -> None:
    """Print every metric for one protocol as JSON."""
    from protoact.action_space import load_program_file
    from protoact.metrics import score_program

    gt_loaded, pred_loaded = load_program_file(gt), load_program_file(pred)
    result = score_program(gt_loaded.program, pred_loaded.program, scibert=scibert_model)
    typer.echo(json.dumps({
        "summary": result.summary(),
        "detail": result.to_dict(),
        "quirks": {"gt": [q.to_dict() for q in gt_loaded.quirks], "pred": [q.to_dict() for q in pred_loaded.quirks]},
    }, indent=2, ensure_ascii=False))


def _print_table(metrics: dict) -> None:
    for name, m in metrics.items():
        if m["n"]:
            typer.echo(f"  {name:<18} {m['mean']:.4f} ± {m['std']:.4f}  (n={m['n']})", err=True)
        else:
            typer.echo(f"  {name:<18} unavailable", err=True)


@app.command()
@cli_errors
def bench(
    data: Annotated[Path, typer.Option("--data", help="BioP2E-format folder (<slug>/...)")],
    out: Annotated[Path, typer.Option("--out", help="Output folder (summary.json, report.html, ...)")],
    pred_dir: Annotated[Path | None, typer.Option("--pred-dir", help="Score these predictions (<slug>.json) instead of running the pipeline")] = None,
    kb: Annotated[list[Path] | None, typer.Option("--kb", help="Annotated-example folder(s) for retrieval")] = None,
    backend: Annotated[str, typer.Option("--backend", help="rules | openai | hybrid")] = "rules",
    no_rag: Annotated[bool, typer.Option("--no-rag")] = False,
    no_refine: Annotated[bool, typer.Option("--no-refine")] = False,
    no_schema: Annotated[bool, typer.Option("--no-schema")] = False,
    ablation: Annotated[bool, typer.Option("--ablation", help="Run the paper's four configurations and write an ablation table")] = False,
    judge: Annotated[bool, typer.Option("--judge", help="Add LLM-judge scores of the intermediate parses (openai settings)")] = False,
    top_k: Annotated[int, typer.Option("--top-k", min=0)] = 5,
    scibert_model: ScibertOpt = None,
    progress: Annotated[bool, typer.Option("--progress/--no-progress")] = True,
    conventions: Annotated[ConventionSet, typer.Option("--conventions", help="Annotation conventions that may supply values "
                                                       "the text does not state (protoact.conventions); biop2e is the "
                                                       "BioP2E gold style")] = ConventionSet.biop2e,
) -> None:
    """Score predictions, or run the pipeline on every protocol and score it."""
    from protoact.bench import read_prediction_dir, score_predictions, write_report
    from protoact.biop2e import ANNOTATION_FILE, load_dataset

    protocols = load_dataset(data, require=(ANNOTATION_FILE,))
    scibert = scibert_model if scibert_model is not None else None
    if pred_dir is not None:
        if ablation or judge:
            fail("--ablation and --judge run the pipeline; they cannot be combined with --pred-dir")
        predictions = read_prediction_dir(pred_dir, [p.slug for p in protocols])
        report = score_predictions(protocols, predictions, scibert=scibert, progress=progress,
                                   config={"data": str(data), "pred_dir": str(pred_dir)})
        summary, html = write_report(report, out, title=f"ProtoAct benchmark: {pred_dir}")
        _finish(report, summary, html)
        return

    from protoact.bench.pipeline_run import ABLATIONS, Configuration, ablation_note, run_on_folder
    from protoact.conventions import apply as apply_conventions
    from protoact.pipeline.backends import get_backend
    from protoact.pipeline.retrieval import open_retriever

    engine = apply_conventions(get_backend(backend), conventions.value)
    typer.echo(f"conventions: {conventions.value}" + (" (the BioP2E annotation style)" if conventions.value == "biop2e" else ""), err=True)
    retriever = open_retriever(kb)
    configs = list(ABLATIONS) if ablation else [
        Configuration("custom" if (no_rag or no_refine or no_schema) else "ProtoAct (full)",
                      use_rag=not no_rag, use_refine=not no_refine, use_schema=not no_schema)]
    rows, main_report = [], None
    for config in configs:
        note = ablation_note(engine, config) if ablation else None
        if note:
            rows.append({"name": config.name, "note": note, "metrics": {}})
            continue
        target = out if main_report is None else out / "ablation" / config.name.replace(" ", "_").replace("/", "")
        report = run_on_folder(protocols, backend=engine, retriever=retriever, config=config, top_k=top_k,
                               out_dir=target, scibert=scibert, progress=progress)
        report.config.update({"data": str(data), "kb": [str(k) for k in kb or []], "conventions": conventions.value})
        rows.append({"name": config.name, "note": None, "metrics": report.metrics})
        if main_report is None:
            main_report = report
    judge_scores = _judge_all(protocols, out) if judge else None
    extra = {"ablation": rows} if ablation else {}
    if judge_scores is not None:
        extra["judge"] = judge_scores
    summary, html = write_report(main_report, out, extra=extra, title=f"ProtoAct pipeline benchmark ({backend})",
                                 ablation=rows if ablation else None, judge=judge_scores)
    if ablation:
        _write_ablation_markdown(rows, out / "ablation.md")
    _finish(main_report, summary, html)


def _write_ablation_markdown(rows: list[dict], path: Path) -> None:
    keys = ["action_f1", "monitor_f1", "action_param_f1", "monitor_param_f1", "action_bleu", "monitor_bleu", "ldn"]
    lines = ["| configuration | " + " | ".join(keys) + " |", "|---|" + "---|" * len(keys)]
    for row in rows:
        if row["note"]:
            lines.append(f"| {row['name']} | " + " | ".join([row["note"]] + [""] * (len(keys) - 1)) + " |")
        else:
            cells = [f"{row['metrics'][k]['mean']:.3f} ± {row['metrics'][k]['std']:.3f}" for k in keys]
            lines.append(f"| {row['name']} | " + " | ".join(cells) + " |")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _judge_all(protocols, out: Path) -> dict:
    from protoact.pipeline.llm.judge import judge_parse

    scores = {}
    for p in protocols:
        parse_path = out / "intermediate" / f"{p.slug}.txt"
        try:
            scores[p.slug] = judge_parse(p.protocol_text, parse_path.read_text(encoding="utf-8")).to_dict()
        except Exception as exc:  # one failed judgement must not lose the others
            scores[p.slug] = {"score": None, "error": str(exc)}
    return scores


def _finish(report, summary: Path, html: Path) -> None:
    typer.echo(f"scored {len(report.per_protocol)} protocol(s); wrote {summary} and {html}", err=True)
    _print_table(report.metrics)
    if report.missing:
        typer.echo(f"missing predictions (scored as zero): {', '.join(report.missing)}", err=True)
    if report.failed:
        typer.echo(f"unusable predictions (scored as zero): {', '.join(report.failed)}", err=True)


@app.command()
@cli_errors
def parse(
    protocol: Annotated[Path | None, typer.Argument(help="Free-text protocol file (or use --batch DIR)")] = None,
    notes: Annotated[Path | None, typer.Option("--notes", help="Numbered reviewer notes (RefineChecker input)")] = None,
    kb: Annotated[list[Path] | None, typer.Option("--kb", help="Annotated-example folder(s) for retrieval")] = None,
    backend: Annotated[str, typer.Option("--backend", help="rules | openai | hybrid")] = "rules",
    fmt: Annotated[OutputFormat | None, typer.Option("--format", help="text | json | both | record (default: both; "
                                                      "json with --batch)")] = None,
    out: Annotated[Path | None, typer.Option("--out", help="Write the output here instead of stdout (--batch: the output folder)")] = None,
    no_rag: Annotated[bool, typer.Option("--no-rag", help="Skip retrieval")] = False,
    top_k: Annotated[int, typer.Option("--top-k", min=0)] = 5,
    conventions: Annotated[ConventionSet, typer.Option("--conventions", help="none (default): values the text does not state "
                                                       "are left out or symbolic; biop2e: the BioP2E annotation conventions "
                                                       "supply them, marked in the trace")] = ConventionSet.none,
    batch: Annotated[Path | None, typer.Option("--batch", help="Parse every NAME.txt or <slug>/original_protocol.txt under "
                                               "this folder into --out/NAME.json")] = None,
    progress: Annotated[bool, typer.Option("--progress/--no-progress", help="Progress bar (--batch)")] = True,
    jobs: Annotated[int, typer.Option("--jobs", min=1, help="Worker processes for --batch (default 1; the outputs "
                                                            "are the same with any number)")] = 1,
) -> None:
    """Parse a protocol into Y0 (and Y1 with notes) and a validated action program.

    With --batch, every protocol under the folder is parsed in one process (--jobs N: N processes); a file that fails gets
    OUTDIR/NAME.error.json and the rest go on; the exit code is 1 only when every file failed."""
    if batch is not None:
        from protoact.cli.batch import run_batch

        if protocol is not None or out is None:
            fail("--batch DIR needs --out OUTDIR and no protocol argument")
        if fmt not in (None, OutputFormat.json, OutputFormat.record):
            fail("--batch writes --format json or record")
        ok = run_batch(batch, out, backend=backend, fmt=(fmt or OutputFormat.json).value, conventions=conventions.value,
                       kb=kb, no_rag=no_rag, top_k=top_k, progress=progress, jobs=jobs)
        if not ok:
            raise typer.Exit(1)
        return
    if protocol is None:
        fail("give a protocol file (or --batch DIR --out OUTDIR)")
    fmt = fmt or OutputFormat.both
    from protoact.ir import write_ir
    from protoact.pipeline import run_pipeline
    from protoact.pipeline.backends import get_backend
    from protoact.pipeline.retrieval import open_retriever
    from protoact.pipeline.stages import MAX_PROTOCOL_CHARS
    from protoact.textfiles import read_text_file

    text = read_text_file(protocol, max_bytes=4 * MAX_PROTOCOL_CHARS)
    notes_text = read_text_file(notes) if notes else None
    from protoact.conventions import apply as apply_conventions

    engine = apply_conventions(get_backend(backend), conventions.value)
    retriever = None if no_rag else open_retriever(kb)
    started = time.perf_counter()
    result = run_pipeline(text, notes_text, backend=engine, retriever=retriever, top_k=top_k, use_rag=not no_rag)
    elapsed = (time.perf_counter() - started) * 1000
    parts = []
    if fmt in (OutputFormat.text, OutputFormat.both):
        parts.append("# Y0 (ProtoRAG)\n" + write_ir(result.rag.y0))
        if result.refine is not None:
            parts.append("# Y1 (RefineChecker)\n" + write_ir(result.refine.y1))
            from protoact.refine.accounting import describe

            parts.append("# Notes\n" + "\n".join(line for n in result.refine.notes for line in describe(n)))
    if fmt == OutputFormat.record:
        from protoact.pipeline.record import build_record

        parts.append(json.dumps(build_record(result), indent=2, ensure_ascii=False))
    elif fmt == OutputFormat.json:
        parts.append(json.dumps(result.schema.program, indent=2, ensure_ascii=False))
    elif fmt == OutputFormat.both:
        parts.append("# Action program (ActSchema)\n" + json.dumps(result.schema.program, indent=2, ensure_ascii=False))
    output = "\n\n".join(parts) + "\n"
    if out:
        out.write_text(output, encoding="utf-8")
    else:
        typer.echo(output, nl=False)
    warnings = result.rag.info.warnings + (result.refine.info.warnings if result.refine else []) + result.schema.info.warnings
    for w in warnings:
        typer.echo(f"warning: {w}", err=True)
    refs = ", ".join(r.id for r in result.rag.references) or "none"
    typer.echo(f"parsed in {elapsed:.1f} ms with {engine.name}; references: {refs}", err=True)


def _mount_optional() -> None:
    """Sub-commands owned by other modules (knowledge base, judge)."""
    try:
        from protoact.cli.kb import app as kb_app

        app.add_typer(kb_app, name="kb", help="Manage the knowledge base of annotated examples.")
    except ImportError:
        pass
    try:
        from protoact.cli.judge import judge_command

        app.command(name="judge")(judge_command)
    except ImportError:
        pass
    from protoact.cli.annotate import annotate_command

    app.command(name="annotate")(annotate_command)


_mount_optional()
