"""The `hybrid` backend: the rules parse and check; an LLM reads only what the rules cannot.

- ProtoRAG and ActSchema are the rules backend's.
- RefineChecker: every note goes through the rules note reader first. Only the notes it cannot read
  (or reads only in part) go to the configured OpenAI-compatible LLM, all in one request with the
  protocol and the numbered parse; the model answers with edits (`protoact.refine.llm_edits`), not
  with a new parse. Valid edits become clauses that the same engine applies and checks; an invalid
  edit is rejected with the reason. So an LLM's note is `applied` only when the parse shows it.
- With `llm_sentences` (setting `hybrid_llm_sentences`), protocol sentences the rules parser left
  out are sent the same way after parsing, as notes of their own ("the protocol says ...").

It costs a fraction of the `openai` backend's tokens: no call at all when the rules read every note.
"""

from __future__ import annotations

import re
from typing import Any, ClassVar

from protoact.config import ProtoActSettings, get_settings
from protoact.errors import BackendError, ConfigurationError, TransientBackendError
from protoact.ir import IntermediateParse, write_ir
from protoact.pipeline.types import Message, Note, NoteAccount, NoteOutcome, Reference, StageInfo

_UNPARSED = re.compile(r"^clause not recognised, left out: '(.+)'$")
# Notes the model cannot help with either: the reader's own verdicts on the text as such.
_FINAL = ("the note is empty", "the note has no words", "the note is not in English")


class HybridBackend:
    name = "hybrid"
    ablation_support: ClassVar[dict[str, bool]] = {"rag": True, "refine": True, "schema": False}

    def __init__(self, llm: Any, rules: Any | None = None, *, llm_sentences: bool = False) -> None:
        from protoact.pipeline.rules import RulesBackend

        self.llm = llm  # an OpenAIBackend (its client, structured output and repair rounds)
        self.rules = rules or RulesBackend()
        self.llm_sentences = llm_sentences

    @classmethod
    def from_settings(cls, settings: ProtoActSettings | None = None) -> HybridBackend:
        from protoact.pipeline.llm import OpenAIBackend

        s = settings or get_settings()
        try:
            llm = OpenAIBackend.from_settings(s)
        except ConfigurationError as exc:
            raise ConfigurationError(f"the hybrid backend reads the notes the rules cannot with an LLM: {exc}") from exc
        return cls(llm, llm_sentences=bool(getattr(s, "hybrid_llm_sentences", False)))

    @property
    def model(self) -> str | None:
        return self.llm.model

    # ------------------------------------------------------------------ ProtoRAG
    def parse(self, protocol: str, references: list[Reference]) -> tuple[IntermediateParse, StageInfo, list[Message]]:
        y0, info, history = self.rules.parse(protocol, references)
        info.backend = self.name
        if not self.llm_sentences:
            return y0, info, history
        left_out = [m.group(1) for w in info.warnings if (m := _UNPARSED.match(w))]
        if not left_out:
            return y0, info, history
        pseudo = [Note(k, f'The protocol says "{text}", and the parse leaves it out: add what it asks for, if it is a laboratory operation.')
                  for k, text in enumerate(left_out, start=1)]
        y0b, accounts, usage = self._with_llm(y0, pseudo, protocol, everything=True)
        info.extra["llm_sentences"] = [a.to_dict() for a in accounts]
        _add_usage(info, usage)
        return y0b, info, history

    # ------------------------------------------------------------------ RefineChecker
    def refine(self, y0: IntermediateParse, notes: list[Note], history: list[Message],
               protocol: str) -> tuple[IntermediateParse, list[NoteAccount], StageInfo, list[Message]]:
        info = StageInfo(stage="refine_checker", backend=self.name, model=self.model)
        y1, accounts, usage = self._with_llm(y0, notes, protocol)
        _add_usage(info, usage)
        info.warnings.extend(usage.get("warnings", []))
        info.warnings.extend(f"note {a.number} {a.outcome}: {a.reason}" for a in accounts
                             if a.outcome in (NoteOutcome.NOT_APPLIED, NoteOutcome.PARTIALLY_APPLIED))
        info.extra["applied"] = sum(1 for a in accounts if a.outcome == NoteOutcome.APPLIED)
        new_history = [*history, {"role": "user", "content": "\n".join(f"{n.number}. {n.text}" for n in notes)},
                       {"role": "assistant", "content": "(hybrid backend Y1)"}]
        return y1, accounts, info, new_history

    def _with_llm(self, y0: IntermediateParse, notes: list[Note], protocol: str, everything: bool = False,
                  ) -> tuple[IntermediateParse, list[NoteAccount], dict[str, Any]]:
        from protoact.refine import refine_notes
        from protoact.refine.engine import rules_reader

        plans = {n.number: rules_reader(n, protocol) for n in notes}
        hard = [n for n in notes if everything or _needs_llm(plans[n.number])]
        usage: dict[str, Any] = {"calls": 0, "prompt_tokens": 0, "completion_tokens": 0, "llm_notes": [n.number for n in hard],
                                 "warnings": []}
        read = {}
        if hard:
            try:
                read = self._ask(y0, hard, protocol, usage)
            except TransientBackendError:
                raise
            except BackendError as exc:  # refused or unusable: these notes keep the rules' reading
                usage["warnings"].append(f"the LLM gave no usable edits ({exc}); those notes keep the rules reader's outcome")

        def reader(note: Note, text: str) -> Any:
            return read.get(note.number) or plans[note.number]

        y1, accounts, _ = refine_notes(y0, notes, protocol, reader=reader)
        for a in accounts:
            if a.number in read:
                a.reason = f"read by the LLM: {a.reason}"
        return y1, accounts, usage

    def _ask(self, y0: IntermediateParse, notes: list[Note], protocol: str, usage: dict[str, Any]) -> dict[int, Any]:
        from protoact.pipeline.llm.client import Usage
        from protoact.pipeline.llm.prompts import render
        from protoact.refine.llm_edits import answer_schema, problems_of, read_answer

        wanted = {n.number: n.text for n in notes}
        numbers = {s.number for _, s in y0.iter_subtasks()}
        messages = [{"role": "system", "content": render("edit_system", action_space=self.llm.space.describe())},
                    {"role": "user", "content": render("edit_user", protocol=protocol.strip(), parse=write_ir(y0),
                                                       notes="\n".join(f"{n.number}. {n.text}" for n in notes))}]
        counted = Usage()

        def repair(problems: list[str]) -> str:
            return render("repair_edits", problems="\n".join(f"- {p}" for p in problems[:20]))

        value, problems, rounds, mode = self.llm.structured_json(
            messages, answer_schema(), "note_edits", counted, lambda v: problems_of(v, wanted, numbers), repair)
        usage.update({"calls": counted.calls, "prompt_tokens": counted.prompt_tokens or 0,
                      "completion_tokens": counted.completion_tokens or 0, "repair_rounds": rounds, "structured_mode": mode})
        answer = read_answer(value, wanted, numbers)
        if answer.problems:
            raise BackendError(f"the model's edits are unusable: {'; '.join(answer.problems)}")
        if problems:
            usage["warnings"].append(f"after {rounds} repair round(s): {'; '.join(problems[:5])}")
        return answer.plans

    # ------------------------------------------------------------------ ActSchema
    def to_program(self, y1: IntermediateParse) -> tuple[dict[str, Any], StageInfo]:
        program, info = self.rules.to_program(y1)
        info.backend = self.name
        return program, info


def _needs_llm(plan: Any) -> bool:
    """A note the rules reader could not read, or read only in part."""
    if plan.problem:
        return not any(plan.problem.startswith(p) for p in _FINAL)
    return bool(plan.unread)


def _add_usage(info: StageInfo, usage: dict[str, Any]) -> None:
    info.prompt_tokens = (info.prompt_tokens or 0) + int(usage.get("prompt_tokens") or 0)
    info.completion_tokens = (info.completion_tokens or 0) + int(usage.get("completion_tokens") or 0)
    info.extra["calls"] = int(info.extra.get("calls", 0)) + int(usage.get("calls") or 0)
    info.extra["llm_notes"] = usage.get("llm_notes", [])
    for key in ("repair_rounds", "structured_mode"):
        if key in usage:
            info.extra[key] = usage[key]
