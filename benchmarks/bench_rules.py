"""Benchmark of the `rules` backend over BioP2E.

Prints per-stage p50/p95 wall time (warm), peak traced memory, and the dev/kb mean metrics with and
without notes, plus ActSchema alone on the gold Y1 annotations.

    .venv/bin/python benchmarks/bench_rules.py [--repeat 20] [--no-rag]
"""

from __future__ import annotations

import argparse
import statistics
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


def _dirs(split: str) -> list[Path]:
    root = get_settings().data_root / "biop2e" / split
    return sorted(p for p in root.iterdir() if p.is_dir()) if root.is_dir() else []


def _gold(d: Path) -> dict:
    loaded = load_program_file(d / "action_function_annotation.json")
    return getattr(loaded, "program", loaded)


def _kb_references() -> list[Reference]:
    return [Reference(id=d.name, source=str(d), text=(d / "monitor_subtask_annotation.txt").read_text(encoding="utf-8"))
            for d in _dirs("kb")]


def _pct(values: list[float], p: float) -> float:
    values = sorted(values)
    return values[min(len(values) - 1, int(round(p * (len(values) - 1))))]


def timings(backend: RulesBackend, repeat: int, refs: list[Reference]) -> None:
    stages: dict[str, list[float]] = {"parse": [], "refine": [], "to_program": []}
    dirs = _dirs("dev")
    for d in dirs:  # warm-up
        backend.parse((d / "original_protocol.txt").read_text(encoding="utf-8"), refs)
    for _ in range(repeat):
        for d in dirs:
            protocol = (d / "original_protocol.txt").read_text(encoding="utf-8")
            notes = parse_notes((d / "protocol_specific_notes.txt").read_text(encoding="utf-8"))
            t0 = time.perf_counter()
            y0, _, hist = backend.parse(protocol, refs)
            t1 = time.perf_counter()
            y1, _, _, _ = backend.refine(y0, notes, hist, protocol)
            t2 = time.perf_counter()
            backend.to_program(y1)
            t3 = time.perf_counter()
            stages["parse"].append((t1 - t0) * 1000)
            stages["refine"].append((t2 - t1) * 1000)
            stages["to_program"].append((t3 - t2) * 1000)
    print(f"timings over {len(dirs)} dev protocols x {repeat} (warm):")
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


def scores(backend: RulesBackend, refs: list[Reference]) -> None:
    for split in ("dev", "kb"):
        for with_notes in (True, False):
            rows = {}
            invalid = 0
            for d in _dirs(split):
                protocol = (d / "original_protocol.txt").read_text(encoding="utf-8")
                notes = (d / "protocol_specific_notes.txt").read_text(encoding="utf-8") if with_notes else None
                # kb protocols are scored without themselves in the references
                use = [r for r in refs if r.id != d.name]
                result = run_pipeline(protocol, notes, backend=backend, retriever=_Static(use) if use else None)
                invalid += bool(validate_program(result.schema.program))
                rows[d.name] = score_program(_gold(d), result.schema.program, scibert=False).summary()
            _print(f"{split} full pipeline {'with' if with_notes else 'without'} notes", rows, invalid)
        rows = {}
        invalid = 0
        for d in _dirs(split):
            ir = parse_ir((d / "monitor_subtask_annotation.txt").read_text(encoding="utf-8"), strict=False)
            program, _ = backend.to_program(ir)
            invalid += bool(validate_program(program))
            rows[d.name] = score_program(_gold(d), program, scibert=False).summary()
        _print(f"{split} ActSchema on gold Y1", rows, invalid)


class _Static:
    def __init__(self, refs: list[Reference]):
        self.refs = refs

    def search(self, text: str, k: int) -> list[Reference]:
        return self.refs[:k]


def _print(title: str, rows: dict, invalid: int) -> None:
    agg = aggregate(rows)
    print(f"{title} (n={len(rows)}, invalid programs={invalid}):")
    print("  " + "  ".join(f"{k}={agg[k]['mean']:.3f}" for k in KEYS))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--no-rag", action="store_true")
    args = ap.parse_args()
    if not _dirs("dev"):
        raise SystemExit(f"BioP2E not found under {get_settings().data_root}/biop2e")
    backend = RulesBackend()
    refs = [] if args.no_rag else _kb_references()
    timings(backend, args.repeat, refs)
    scores(backend, refs)


if __name__ == "__main__":
    main()
