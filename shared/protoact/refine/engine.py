"""RefineChecker's engine: notes -> clauses -> checked edits -> Y1 and one true account per note.

For every clause of a note the engine first checks the parse as it is. If the check holds, the
clause is already satisfied and the steps that show it are its evidence. If not, the clause plans
its edits; they are made on a copy, and the check runs again on the copy: only when it now holds is
the copy kept (the clause is applied). A clause whose edits cannot be made, or whose check still
fails after them, leaves nothing behind.

The note's outcome follows from its clauses and from what of it could not be read:
- `already_satisfied`: every clause held before any edit (evidence: the steps and the checks);
- `applied`: every clause holds now and at least one needed an edit;
- `partially_applied`: some clause was applied, another failed or part of the note was not read
  (the account says what is left);
- `not_applied`: nothing was changed, with the reason (and the parse is exactly as before).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from protoact.ir import IntermediateParse
from protoact.pipeline.types import Note, NoteAccount, NoteOutcome
from protoact.refine import compose
from protoact.refine.checks import Clause, Env, Unresolvable, bind_repeat
from protoact.refine.draft import Draft
from protoact.refine.edits import EditError
from protoact.refine.reader import NotePlan, read_note, stated_operations

Reader = Callable[[Note, str], NotePlan]


@dataclass
class ClauseResult:
    clause: Clause
    status: str  # "satisfied" | "applied" | "failed"
    evidence: list[int] = field(default_factory=list)  # step ids
    edits: list[dict[str, Any]] = field(default_factory=list)
    touched: list[int] = field(default_factory=list)  # step ids the edits added or changed
    detail: str = ""


@dataclass
class NoteRun:
    note: Note
    outcome: NoteOutcome
    results: list[ClauseResult]
    unread: list[str]
    reason: str
    left: list[str]


def rules_reader(note: Note, protocol: str) -> NotePlan:
    return read_note(note.text, protocol)


def run_clause(clause: Clause, draft: Draft, env: Env) -> tuple[ClauseResult, Draft]:
    """Check, and if needed edit a copy and check again; returns the result and the draft to keep."""
    before = compose.view(draft)
    verdict = clause.check(draft, before, env)
    if verdict.holds:
        return ClauseResult(clause, "satisfied", verdict.evidence, detail=verdict.detail), draft
    plan = clause.plan(draft, before, env)
    if not plan.edits:
        return ClauseResult(clause, "failed", detail=plan.reason or verdict.detail), draft
    trial = draft.copy()
    added: dict[int, list[int]] = {}
    try:
        touched: list[int] = []
        for k, edit in enumerate(plan.edits):
            bind_repeat(edit, k, trial, added)
            added[k] = edit.apply(trial)
            touched += added[k]
    except (EditError, Unresolvable, KeyError, ValueError) as exc:
        return ClauseResult(clause, "failed", detail=f"the edit could not be made: {exc}"), draft
    after = compose.view(trial)
    check = clause.check(trial, after, env)
    if not check.holds:
        return ClauseResult(clause, "failed", detail=f"an edit was tried but the parse still does not meet the note "
                                                     f"({check.detail}); nothing was changed"), draft
    numbers = trial.numbers()
    edits = [e.to_dict(numbers) for e in plan.edits]
    return ClauseResult(clause, "applied", check.evidence, edits, touched, check.detail), trial


def run_note(note: Note, draft: Draft, protocol: str, reader: Reader = rules_reader) -> tuple[NoteRun, Draft]:
    plan = reader(note, protocol)
    if plan.problem:
        return NoteRun(note, NoteOutcome.NOT_APPLIED, [], plan.unread, plan.problem, []), draft
    env = Env(protocol=protocol, note=note.number, stated=stated_operations)
    working = draft
    results: list[ClauseResult] = []
    for clause in plan.clauses:
        result, working = run_clause(clause, working, env)
        results.append(result)
    applied = [r for r in results if r.status == "applied"]
    failed = [r for r in results if r.status == "failed"]
    satisfied = [r for r in results if r.status == "satisfied"]
    left = [f"{r.clause.describe()}: {r.detail}" for r in failed] + [f"not understood: {u}" for u in plan.unread]
    if not results:
        reason = "not understood: " + " / ".join(plan.unread) if plan.unread else "the note asks for nothing"
        return NoteRun(note, NoteOutcome.NOT_APPLIED, [], plan.unread, reason, left), draft
    if applied and (failed or plan.unread):
        outcome, reason = NoteOutcome.PARTIALLY_APPLIED, _done(applied) + "; left: " + "; ".join(left)
    elif applied:
        outcome, reason = NoteOutcome.APPLIED, _done(applied)
    elif satisfied and not failed and not plan.unread:
        outcome, reason = NoteOutcome.ALREADY_SATISFIED, "already in the parse: " + "; ".join(r.detail for r in satisfied)
    else:
        outcome = NoteOutcome.NOT_APPLIED
        reason = "; ".join(left)
        if satisfied:
            reason += "; (already in the parse: " + "; ".join(r.detail for r in satisfied) + ")"
        working = draft
    return NoteRun(note, outcome, results, plan.unread, reason, left), working


def _done(applied: list[ClauseResult]) -> str:
    return "; ".join(f"{r.clause.describe()}: {r.detail}" for r in applied)


def refine_notes(y0: IntermediateParse, notes: list[Note], protocol: str, reader: Reader = rules_reader,
                 ) -> tuple[IntermediateParse, list[NoteAccount], list[str]]:
    """Y1, one account per note (in the order given), and warnings."""
    draft = Draft.from_ir(y0)
    runs: list[NoteRun] = []
    for note in notes:
        run, draft = run_note(note, draft, protocol, reader)
        runs.append(run)
    y1 = draft.to_ir()
    numbers = draft.numbers()
    accounts = [_account(run, numbers) for run in runs]
    warnings = [f"note {a.number} {a.outcome}: {a.reason}" for a in accounts
                if a.outcome in (NoteOutcome.NOT_APPLIED, NoteOutcome.PARTIALLY_APPLIED)]
    return y1, accounts, warnings


def _numbers(ids: list[int], numbers: dict[int, int]) -> list[int]:
    return sorted({numbers[i] for i in ids if i in numbers})


def _account(run: NoteRun, numbers: dict[int, int]) -> NoteAccount:
    evidence = []
    edits: list[dict[str, Any]] = []
    touched: list[int] = []
    for r in run.results:
        if r.status == "satisfied":
            evidence.append({"check": r.clause.describe(), "holds": r.detail, "subtasks": _numbers(r.evidence, numbers)})
        if r.status == "applied":
            edits.extend(r.edits)
            touched += r.touched + r.evidence
            evidence.append({"check": r.clause.describe(), "holds": r.detail, "subtasks": _numbers(r.evidence, numbers)})
    if run.outcome == NoteOutcome.ALREADY_SATISFIED:
        subtasks = _numbers([i for r in run.results for i in r.evidence], numbers)
    elif run.outcome in (NoteOutcome.APPLIED, NoteOutcome.PARTIALLY_APPLIED):
        subtasks = _numbers(touched, numbers)
    else:
        subtasks = []
        evidence = []
    return NoteAccount(run.note.number, run.note.text, run.outcome, subtasks=subtasks, reason=run.reason,
                       evidence=evidence, edits=edits, left=run.left if run.outcome != NoteOutcome.ALREADY_SATISFIED else [])
