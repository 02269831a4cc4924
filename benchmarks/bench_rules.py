"""Benchmark of the `rules` backend over BioP2E.

Prints per-stage p50/p95 wall time (warm), peak traced memory, and the dev/kb mean metrics with and
without notes, with and without references, plus ActSchema alone on the gold Y1 annotations.

References come from real knowledge bases built in a temporary folder (protoact.kb, offline MiniLM):
dev retrieves from the 5 kb protocols (the `protoact bench --data dev --kb kb` setup); each kb
protocol retrieves leave-one-out from dev + the other 4 kb protocols (never itself); the project's
examples (third split, `examples/`) retrieve from dev + kb. `--no-rag` skips
the knowledge bases and the with-references rows.

The rules were written and tuned on all three sets (dev, kb and examples/): none of these figures
is a held-out measure. Held-out figures come from data the rules never saw (benchmarks/bench_faithfulness.py
on WLP, and the team's hidden sets).

    .venv/bin/python benchmarks/bench_rules.py [--repeat 20] [--no-rag] [--top-k 5]
"""

from __future__ import annotations

import argparse
import tempfile
import time
import tracemalloc
from pathlib import Path

from protoact.action_space import load_program_file, validate_program
from protoact.config import get_settings
from protoact.ir import parse_ir
from protoact.metrics import aggregate, score_program
from protoact.pipeline import Reference, parse_notes, run_pipeline
from protoact.pipeline.rules import RulesBackend

KEYS = ("action_f1", "monitor_f1", "action_param_f1", "monitor_param_f1", "action_bleu", "monitor_bleu", "ldn")


EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _dirs(split: str) -> list[Path]:
    """BioP2E dev / kb, or "examples": the project's own annotated examples (never seen by the rules)."""
    root = EXAMPLES if split == "examples" else get_settings().data_root / "biop2e" / split
    return sorted(p for p in root.iterdir() if p.is_dir()) if root.is_dir() else []


def _gold(d: Path) -> dict:
    loaded = load_program_file(d / "action_function_annotation.json")
    return getattr(loaded, "program", loaded)


class LeaveOneOut:
    """A retriever over `kb` that never returns chunks of the example at `skip` (the protocol itself)."""

    def __init__(self, kb, skip: Path):
        self.kb, self.skip = kb, skip.resolve()

    def search(self, text: str, k: int) -> list[Reference]:
        got = self.kb.search(text, k + 400)
        return [r for r in got if Path(str(r.metadata.get("source", ""))).resolve() != self.skip][:k]


def _retrievers(tmp: Path) -> dict[str, object]:
    """split -> function(protocol dir) -> retriever."""
    from protoact.kb import KnowledgeBase

    root = get_settings().data_root / "biop2e"
    kb_only = KnowledgeBase(tmp / "kb_only")
    kb_only.add([root / "kb"])
    everything = KnowledgeBase(tmp / "dev_and_kb")
    everything.add([root / "dev", root / "kb"])
    return {"dev": lambda d: kb_only, "kb": lambda d: LeaveOneOut(everything, d), "examples": lambda d: everything}


def _pct(values: list[float], p: float) -> float:
    values = sorted(values)
    return values[min(len(values) - 1, int(round(p * (len(values) - 1))))]


def timings(backend: RulesBackend, repeat: int, retrievers: dict | None, top_k: int) -> None:
    stages: dict[str, list[float]] = {"parse": [], "refine": [], "to_program": []}
    dirs = _dirs("dev")
    # retrieved once beforehand: the parse timing is the backend's, not Chroma's
    refs_for = {d: (retrievers["dev"](d).search((d / "original_protocol.txt").read_text(encoding="utf-8"), top_k)
                    if retrievers else []) for d in dirs}
    for d in dirs:  # warm-up
        backend.parse((d / "original_protocol.txt").read_text(encoding="utf-8"), refs_for[d])
    for _ in range(repeat):
        for d in dirs:
            protocol = (d / "original_protocol.txt").read_text(encoding="utf-8")
            notes = parse_notes((d / "protocol_specific_notes.txt").read_text(encoding="utf-8"))
            t0 = time.perf_counter()
            y0, _, hist = backend.parse(protocol, refs_for[d])
            t1 = time.perf_counter()
            y1, _, _, _ = backend.refine(y0, notes, hist, protocol)
            t2 = time.perf_counter()
            backend.to_program(y1)
            t3 = time.perf_counter()
            stages["parse"].append((t1 - t0) * 1000)
            stages["refine"].append((t2 - t1) * 1000)
            stages["to_program"].append((t3 - t2) * 1000)
    print(f"timings over {len(dirs)} dev protocols x {repeat} (warm, {'with' if retrievers else 'without'} references):")
    for name, vals in stages.items():
        print(f"  {name:11s} p50 {_pct(vals, 0.5):7.2f} ms   p95 {_pct(vals, 0.95):7.2f} ms")
    tracemalloc.start()
    for d in dirs:
        run_pipeline((d / "original_protocol.txt").read_text(encoding="utf-8"),
                     (d / "protocol_specific_notes.txt").read_text(encoding="utf-8"), backend=backend)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    print(f"  peak traced memory (full pipeline over dev): {peak / 1024 / 1024:.2f} MiB")
    big = (dirs[0] / "original_protocol.txt").read_text(encoding="utf-8")
    big = (big + "\n") * (900_000 // (len(big) + 1))
    t0 = time.perf_counter()
    y0, _, _ = backend.parse(big, [])
    print(f"  0.9 MB protocol: parse {time.perf_counter() - t0:.2f} s, {y0.subtask_count} subtasks")


def scores(backend: RulesBackend, retrievers: dict | None, top_k: int) -> None:
    for split in ("dev", "kb", "examples"):
        for with_notes in (True, False):
            for with_refs in ((False, True) if retrievers else (False,)):
                rows = {}
                invalid = 0
                renames = 0
                for d in _dirs(split):
                    protocol = (d / "original_protocol.txt").read_text(encoding="utf-8")
                    notes = (d / "protocol_specific_notes.txt").read_text(encoding="utf-8") if with_notes else None
                    retriever = retrievers[split](d) if with_refs else None
                    result = run_pipeline(protocol, notes, backend=backend, retriever=retriever, top_k=top_k)
                    invalid += bool(validate_program(result.schema.program))
                    renames += int(result.rag.info.extra.get("exemplar_renames", 0))
                    rows[d.name] = score_program(_gold(d), result.schema.program, scibert=False).summary()
                refs_label = ("with references" + (" (leave-one-out)" if split == "kb" else "") +
                              f", {renames} renames") if with_refs else "without references"
                _print(f"{split} full pipeline {'with' if with_notes else 'without'} notes, {refs_label}", rows, invalid)
        rows = {}
        invalid = 0
        for d in _dirs(split):
            ir = parse_ir((d / "monitor_subtask_annotation.txt").read_text(encoding="utf-8"), strict=False)
            program, _ = backend.to_program(ir)
            invalid += bool(validate_program(program))
            rows[d.name] = score_program(_gold(d), program, scibert=False).summary()
        _print(f"{split} ActSchema on gold Y1", rows, invalid)


def _print(title: str, rows: dict, invalid: int) -> None:
    title = f"{title} [tuned on: dev, kb, examples]"
    agg = aggregate(rows)
    print(f"{title} (n={len(rows)}, invalid programs={invalid}):")
    print("  " + "  ".join(f"{k}={agg[k]['mean']:.3f}" for k in KEYS))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--no-rag", action="store_true")
    ap.add_argument("--top-k", type=int, default=5)
    args = ap.parse_args()
    if not _dirs("dev"):
        raise SystemExit(f"BioP2E not found under {get_settings().data_root}/biop2e")
    backend = RulesBackend()
    with tempfile.TemporaryDirectory(prefix="bench_rules_kb_") as tmp:
        retrievers = None if args.no_rag else _retrievers(Path(tmp))
        timings(backend, args.repeat, retrievers, args.top_k)
        scores(backend, retrievers, args.top_k)


if __name__ == "__main__":
    main()
