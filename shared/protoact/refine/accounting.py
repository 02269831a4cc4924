"""How a note's account reads for a reviewer (the `protoact parse --notes` text output)."""

from __future__ import annotations

from typing import Any

from protoact.pipeline.types import NoteAccount, NoteOutcome


def _numbers(subtasks: list[int]) -> str:
    return ", ".join(map(str, subtasks))


def _edit(e: dict[str, Any]) -> str:
    kind = e.get("edit", "edit")
    where = next((f"{k} subtask {e[k]}" for k in ("after", "before", "subtask") if e.get(k) is not None), "")
    if kind in ("insert", "expand", "replace"):
        acts = "; ".join(a.get("action", "?") + "(" + ", ".join(f"{k}={v}" for k, v in a.items() if k != "action") + ")"
                         for a in e.get("actions", []))
        return f"{kind} {where}: {acts}".replace("  ", " ")
    if kind == "set_value":
        return f"set {e.get('action')}.{e.get('key')} in subtask {e.get('subtask')}: {e.get('from')} -> {e.get('to')}"
    if kind == "remove":
        return f"remove: {e.get('text')}"
    if kind == "repeat":
        first, last = (e.get("subtasks") or [None, None])[:2]
        return f"repeat subtasks {first}-{last}, {e.get('total')} times in total"
    if kind == "add_monitor":
        return f"condition before subtask {e.get('before')}: {e.get('condition')}"
    return f"{kind} {where}".strip()


def describe(account: NoteAccount) -> list[str]:
    """Lines for one note: the outcome, then what shows it (edits, evidence, what is left)."""
    head = f"{account.number}. {account.outcome}"
    if account.subtasks:
        head += f" (subtasks {_numbers(account.subtasks)})"
    lines = [head]
    if account.outcome in (NoteOutcome.APPLIED, NoteOutcome.PARTIALLY_APPLIED):
        lines += [f"   edit: {_edit(e)}" for e in account.edits]
    if account.outcome == NoteOutcome.ALREADY_SATISFIED:
        lines += [f"   evidence: {ev.get('holds')} (subtasks {_numbers(ev.get('subtasks') or [])})" for ev in account.evidence]
    if account.outcome == NoteOutcome.PARTIALLY_APPLIED:
        lines += [f"   left: {left}" for left in account.left]
    if account.outcome == NoteOutcome.NOT_APPLIED:
        lines.append(f"   why: {account.reason}")
    return lines
