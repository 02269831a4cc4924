"""RefineChecker figures.

1. The reviewer-note test set (`tests/shared/refine/reviewer_notes.yaml`, notes written for it on
   `examples/` and WLP dev passages): outcome accuracy (the reported outcome is the true one, and
   the revision is the one expected) and the share of notes applied, per outcome.
2. BioP2E dev and kb with the `rules` backend: the mean metrics without and with RefineChecker
   (the protocols' own reviewer notes), and how each note came out. These notes were seen while
   the note reader was developed (dev's closely, kb's once): the figures are not a measure on
   unseen notes; the team measures that on its hidden protocols.

    .venv/bin/python benchmarks/bench_notes.py [--no-biop2e]
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

from protoact.action_space import load_program_file
from protoact.config import get_settings
from protoact.metrics import score_program
from protoact.pipeline import run_pipeline
from protoact.pipeline.rules import RulesBackend
from protoact.refine.noteset import load_cases, run_case

REPO = Path(__file__).resolve().parent.parent
SET = REPO / "tests" / "shared" / "refine" / "reviewer_notes.yaml"
KEYS = ("action_f1", "monitor_f1", "action_param_f1", "action_bleu", "monitor_bleu", "ldn")
SHORT = {"applied": "A", "already_satisfied": "S", "partially_applied": "P", "not_applied": "N"}


def note_set(backend: RulesBackend) -> None:
    cases = load_cases(SET)
    results = [r for c in cases if (r := run_case(c, backend, REPO, get_settings().data_root)) is not None]
    skipped = len(cases) - len(results)
    right = sum(1 for r in results if r.ok)
    by = Counter(r.expected for r in results)
    print(f"reviewer-note set: {len(results)} notes ({skipped} skipped: data not here)")
    print(f"  outcome accuracy (outcome and revision as expected): {right}/{len(results)} = {right / max(1, len(results)):.1%}")
    print(f"  applied: {by['applied']} ({by['applied'] / max(1, len(results)):.0%}), partially applied: {by['partially_applied']}, "
          f"already satisfied: {by['already_satisfied']}, not applied: {by['not_applied']}")
    for r in results:
        if not r.ok:
            print(f"  WRONG {r.id}: got {r.account.outcome if r.account else None}, expected {r.expected}; {r.problems[:2]}")


def biop2e(backend: RulesBackend, split: str) -> None:
    root = get_settings().data_root / "biop2e" / split
    dirs = sorted(p for p in root.iterdir() if p.is_dir()) if root.is_dir() else []
    if not dirs:
        print(f"BioP2E {split}: not found under {root}")
        return
    rows = {False: [], True: []}
    outcomes = Counter()
    print(f"\nBioP2E {split} (rules backend, no references; the notes were seen while developing)")
    print(f"  {'protocol':36s} {'action_f1 w/o -> with':>22s} {'ldn w/o -> with':>18s}  notes (A applied, S satisfied, P partial, N not)")
    for d in dirs:
        protocol = (d / "original_protocol.txt").read_text(encoding="utf-8")
        notes = (d / "protocol_specific_notes.txt").read_text(encoding="utf-8")
        gt = load_program_file(d / "action_function_annotation.json")
        gt = getattr(gt, "program", gt)
        without = score_program(gt, run_pipeline(protocol, None, backend=backend, use_rag=False).schema.program, scibert=False).summary()
        result = run_pipeline(protocol, notes, backend=backend, use_rag=False)
        with_ = score_program(gt, result.schema.program, scibert=False).summary()
        rows[False].append(without)
        rows[True].append(with_)
        marks = "".join(SHORT[str(n.outcome)] for n in result.refine.notes)
        outcomes.update(str(n.outcome) for n in result.refine.notes)
        print(f"  {d.name:36s} {without['action_f1']:10.3f} -> {with_['action_f1']:.3f} {without['ldn']:10.3f} -> {with_['ldn']:.3f}  {marks}")
    for on in (False, True):
        means = {k: sum(r[k] for r in rows[on]) / len(rows[on]) for k in KEYS}
        print(f"  {'with' if on else 'w/o '} RefineChecker: " + ", ".join(f"{k} {v:.3f}" for k, v in means.items()))
    print("  outcomes: " + ", ".join(f"{k} {v}" for k, v in sorted(outcomes.items())))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--no-biop2e", action="store_true")
    args = parser.parse_args()
    backend = RulesBackend()
    note_set(backend)
    if not args.no_biop2e:
        for split in ("dev", "kb"):
            biop2e(backend, split)


if __name__ == "__main__":
    main()
