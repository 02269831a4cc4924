"""Metric benchmark: (1) the osteoclast calibration table against expected_metrics.json,
(2) wall time of scoring every BioP2E ground truth against itself (non-SciBERT metrics).

    .venv/bin/python benchmarks/bench_metrics.py [--data-root ../shared]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from protoact.action_space import load_program_file
from protoact.config import get_settings

KEYS = ("action_f1", "monitor_f1", "action_param_f1", "monitor_param_f1", "action_bleu", "monitor_bleu", "ldn")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--data-root", type=Path, default=get_settings().data_root)
    args = parser.parse_args()
    cal = args.data_root / "calibration" / "osteoclast"

    t0 = time.perf_counter()
    from protoact.metrics import score_program
    import_s = time.perf_counter() - t0

    programs = [load_program_file(p).program for p in sorted(args.data_root.glob("biop2e/*/*/action_function_annotation.json"))]
    t0 = time.perf_counter()
    for p in programs:
        score_program(p, p, scibert=False)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    for p in programs:
        score_program(p, p, scibert=False)
    warm = time.perf_counter() - t0
    print(f"scoring all {len(programs)} BioP2E ground truths against themselves (no SciBERT): "
          f"first pass {first:.3f} s (cold: includes the scipy import; package import {import_s:.3f} s before it), "
          f"warm {warm:.3f} s\n")

    expected = json.loads((cal / "expected_metrics.json").read_text())
    gt = load_program_file(cal / "gt_osteoclast.json").program
    print("osteoclast calibration (ours | expected), worst abs difference over all counts and floats")
    print(f"{'model':<15}" + "".join(f"{k:>17}" for k in KEYS) + "   max|diff|")
    for model, exp in expected.items():
        got = score_program(gt, load_program_file(cal / f"{model}_pred_osteoclast.json").program, scibert=False)
        detail, summary = got.to_dict(), got.summary()
        diff = max(abs(float(detail[sec][k]) - float(v)) for sec, vals in exp.items() for k, v in vals.items())
        print(f"{model:<15}" + "".join(f"{summary[k]:>17.4f}" for k in KEYS) + f"   {diff:.2e}")

if __name__ == "__main__":
    main()
