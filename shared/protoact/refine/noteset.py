"""A reviewer-note test set: notes with the outcome they must get and the revised parse expected,
run against a backend (the test suite and `benchmarks/bench_notes.py` share this).

A case names its protocol as a folder with `original_protocol.txt` (relative to the project root)
or as lines of a WLP file under the data root (`wlp: {file: protocol_N, lines: [a, b]}`); the
expected revision is given as the actions (and monitor items) it adds and removes relative to Y0.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from protoact.ir import write_ir
from protoact.pipeline.types import Backend, Note, NoteAccount


@dataclass
class CaseResult:
    id: str
    expected: str
    account: NoteAccount | None
    problems: list[str] = field(default_factory=list)

    @property
    def outcome_right(self) -> bool:
        return self.account is not None and str(self.account.outcome) == self.expected

    @property
    def ok(self) -> bool:
        return self.outcome_right and not self.problems


def load_cases(path: Path) -> list[dict[str, Any]]:
    return list(yaml.safe_load(path.read_text(encoding="utf-8"))["cases"])


def protocol_text(case: dict[str, Any], project_root: Path, data_root: Path) -> str | None:
    """The protocol a case is about (None when its data is not on this machine)."""
    if "protocol" in case:
        return (project_root / case["protocol"] / "original_protocol.txt").read_text(encoding="utf-8")
    spec = case["wlp"]
    path = data_root / "wlp" / spec.get("split", "dev") / f"{spec['file']}.txt"
    if not path.is_file():
        return None
    lines = path.read_text(encoding="utf-8").splitlines()
    a, b = spec["lines"]
    return "\n".join(f"{k}. {lines[k]}" for k in range(a, b + 1))


def _program_items(backend: Backend, ir: Any) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    program, _ = backend.to_program(ir)
    actions = [a for st in program["stages"] for a in st["subtasks"]]
    monitors = [m for st in program["stages"] for m in st["monitor"]]
    return actions, monitors


def _key(item: dict[str, Any]) -> str:
    return repr(sorted(item.items()))


def _difference(a: list[dict[str, Any]], b: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Items of `a` not in `b` (as multisets)."""
    left = Counter(_key(x) for x in b)
    out = []
    for x in a:
        k = _key(x)
        if left[k]:
            left[k] -= 1
        else:
            out.append(x)
    return out


def _fits(item: dict[str, Any], pattern: dict[str, Any]) -> bool:
    return all(str(item.get(k)) == str(v) for k, v in pattern.items())


def _compare(found: list[dict[str, Any]], patterns: list[dict[str, Any]], what: str) -> list[str]:
    problems = []
    rest = list(found)
    for p in patterns:
        hit = next((x for x in rest if _fits(x, p)), None)
        if hit is None:
            problems.append(f"expected {what} {p}, not found in {rest}")
        else:
            rest.remove(hit)
    if rest:
        problems.append(f"unexpected {what}: {rest}")
    return problems


def run_case(case: dict[str, Any], backend: Backend, project_root: Path, data_root: Path) -> CaseResult | None:
    """Run one case (None when its protocol is not available here)."""
    from protoact.pipeline.stages import refine_checker

    text = protocol_text(case, project_root, data_root)
    if text is None:
        return None
    y0, _, history = backend.parse(text, [])
    note = Note(1, str(case["note"]))
    result = refine_checker(y0, [note], history, backend=backend, protocol=text)
    account = result.notes[0]
    out = CaseResult(case["id"], case["outcome"], account)
    acts0, mons0 = _program_items(backend, y0)
    acts1, mons1 = _program_items(backend, result.y1)
    if case["outcome"] in ("already_satisfied", "not_applied"):
        if write_ir(result.y1) != write_ir(y0):
            out.problems.append("the revised parse differs from Y0 although nothing was to change")
    else:
        out.problems += _compare(_difference(acts1, acts0), case.get("added", []), "added action")
        out.problems += _compare(_difference(acts0, acts1), case.get("removed", []), "removed action")
        if "monitors_added" in case:
            out.problems += _compare(_difference(mons1, mons0), case["monitors_added"], "added monitor")
    if case.get("reason") and str(case["reason"]).lower() not in (account.reason or "").lower():
        out.problems.append(f"the reason should mention {case['reason']!r}: {account.reason!r}")
    if case["outcome"] == "already_satisfied" and not account.evidence:
        out.problems.append("already_satisfied without evidence")
    if case["outcome"] in ("partially_applied", "not_applied") and not account.reason:
        out.problems.append("no reason given")
    return out
