"""The `openai` backend: the three ProtoAct stages on any OpenAI-compatible chat endpoint.

- ProtoRAG: system prompt (conventions + the action space from `schemas/action_space.yaml`), then a
  user turn with the retrieved references and the protocol; the reply is read with
  `parse_ir(strict=False)` -> Y0. An unreadable reply is sent back with the reader's error for at
  most `repair_rounds` more tries.
- RefineChecker: continues that conversation with the numbered notes; the reply is the whole
  revised parse (Y1) plus a JSON account of every note. A note the model does not account for is
  reported `not_applied` with the reason.
- ActSchema: asks for the action program as structured output (see `structured.py` for the forms)
  and checks it with `validate_program`; violations go back to the model for at most
  `repair_rounds` rounds.

Every failure is a `BackendError` (or `TransientBackendError` once retries are spent); a program
that still has violations after the repair rounds is returned with its violations recorded, and
`protoact.pipeline.act_schema` refuses it (ValidationFailed) unless asked not to.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from typing import Any, ClassVar

from protoact.action_space import ActionSpace, load_action_space, validate_program
from protoact.config import ProtoActSettings, get_settings
from protoact.errors import BackendError, ConfigurationError, IRSyntaxError, TransientBackendError
from protoact.ir import IntermediateParse, parse_ir, write_ir
from protoact.pipeline.llm.client import ChatClient, ChatReply, Usage
from protoact.pipeline.llm.prompts import render
from protoact.pipeline.llm.structured import (
    AUTO_ORDER,
    FORM_REFUSED_STATUS,
    MODES,
    decoding_schema,
    extract_json,
    request_for,
)
from protoact.pipeline.types import Message, Note, NoteAccount, NoteOutcome, Reference, StageInfo

DEFAULT_REFERENCE_CHARS = 12_000
MAX_LISTED_VIOLATIONS = 25

_OUTCOME_WORDS = {
    "applied": NoteOutcome.APPLIED, "fixed": NoteOutcome.APPLIED, "done": NoteOutcome.APPLIED,
    "changed": NoteOutcome.APPLIED, "revised": NoteOutcome.APPLIED,
    "already_satisfied": NoteOutcome.ALREADY_SATISFIED, "satisfied": NoteOutcome.ALREADY_SATISFIED,
    "already_applied": NoteOutcome.ALREADY_SATISFIED, "already_addressed": NoteOutcome.ALREADY_SATISFIED,
    "not_applied": NoteOutcome.NOT_APPLIED, "rejected": NoteOutcome.NOT_APPLIED, "ignored": NoteOutcome.NOT_APPLIED,
    "skipped": NoteOutcome.NOT_APPLIED,
}
# Where the parse part of a RefineChecker reply ends: a fence, a bare JSON line, or a part heading.
_ACCOUNT_START = re.compile(r"^\s*(?:```|[\[{]|(?:part\s*)?2[.):]\s|#+\s|\**note account)", re.I | re.M)


def _msg(role: str, content: str) -> Message:
    return {"role": role, "content": content}


class OpenAIBackend:
    name = "openai"
    ablation_support: ClassVar[dict[str, bool]] = {"rag": True, "refine": True, "schema": True}

    def __init__(self, client: ChatClient, *, space: ActionSpace | None = None, structured_mode: str = "auto",
                 repair_rounds: int = 2, max_tokens: int | None = None,
                 reference_chars: int = DEFAULT_REFERENCE_CHARS) -> None:
        if structured_mode not in MODES:
            raise ConfigurationError(f"unknown structured-output mode {structured_mode!r}; choose one of: {', '.join(MODES)}")
        self.client = client
        self.space = space or load_action_space()
        self.structured_mode = structured_mode
        self.repair_rounds = max(0, int(repair_rounds))
        self.max_tokens = max_tokens
        self.reference_chars = reference_chars
        self._accepted_mode: str | None = None  # what `auto` settled on

    @classmethod
    def from_settings(cls, settings: ProtoActSettings | None = None, **overrides: Any) -> OpenAIBackend:
        s = settings or get_settings()
        client = ChatClient(base_url=s.llm_base_url or "", model=s.llm_model or "", api_key=s.llm_api_key,
                            timeout_s=s.llm_timeout_s, max_retries=s.llm_max_retries,
                            temperature=s.llm_temperature)
        kwargs: dict[str, Any] = {
            "space": load_action_space(s.action_space_path),
            "structured_mode": s.llm_structured_output or "auto",
            "repair_rounds": s.llm_repair_rounds,
            "max_tokens": s.llm_max_tokens,
        }
        kwargs.update(overrides)
        return cls(client, **kwargs)

    @property
    def model(self) -> str | None:
        return self.client.model

    # -- shared pieces -----------------------------------------------------------------------

    def _info(self, stage: str, usage: Usage, **extra: Any) -> StageInfo:
        info = StageInfo(stage=stage, backend=self.name, model=self.model, prompt_tokens=usage.prompt_tokens,
                         completion_tokens=usage.completion_tokens, warnings=list(usage.notes))
        info.extra.update({"calls": usage.calls, "retries": usage.retries, **extra})
        return info

    def _chat(self, messages: list[Message], usage: Usage, **kwargs: Any) -> ChatReply:
        reply = self.client.chat(messages, max_tokens=self.max_tokens, **kwargs)
        usage.add(reply)
        return reply

    def _system_parse(self) -> str:
        return render("parse_system", action_space=self.space.describe())

    def _references_block(self, references: list[Reference], usage: Usage) -> str:
        if not references:
            return ""
        parts, used = [], 0
        for i, ref in enumerate(references, start=1):
            text = ref.text.strip()
            if used + len(text) > self.reference_chars:
                usage.notes.append(f"only {i - 1} of {len(references)} references fit the "
                                   f"{self.reference_chars}-character reference budget")
                break
            parts.append(f"Example {i} ({ref.source}):\n{text}")
            used += len(text)
        return render("references", examples="\n\n".join(parts)) if parts else ""

    def _read_parse(self, messages: list[Message], usage: Usage, cut: Callable[[str], str] = lambda t: t,
                    ) -> tuple[IntermediateParse, ChatReply, int]:
        """Ask until the reply reads as a parse (at most 1 + repair_rounds calls)."""
        turns = list(messages)
        for attempt in range(self.repair_rounds + 1):
            reply = self._chat(turns, usage)
            if reply.finish_reason == "length":
                problem = "the answer was cut off at the token limit"
            else:
                try:
                    return parse_ir(cut(reply.content).strip(), strict=False), reply, attempt
                except IRSyntaxError as exc:
                    problem = str(exc)
            turns += [_msg("assistant", reply.content), _msg("user", render("repair_parse", error=problem))]
        raise BackendError(f"the model ({self.model}) gave no readable Monitor Condition/Subtask parse in "
                           f"{self.repair_rounds + 1} tries; last problem: {problem}")

    def structured_json(self, messages: list[Message], schema: dict[str, Any], name: str, usage: Usage,
                        check: Callable[[Any], list[str]], repair: Callable[[list[str]], str],
                        ) -> tuple[Any, list[str], int, str]:
        """Ask for a JSON value matching `schema`; `check` lists what is wrong with a candidate.
        Returns (last value or None, its problems, repair rounds used, form used)."""
        turns = list(messages)
        value: Any = None
        problems: list[str] = []
        mode = self.structured_mode
        for attempt in range(self.repair_rounds + 1):
            reply, mode = self._structured_call(turns, schema, name, usage)
            raw = json.dumps(reply.tool_arguments, ensure_ascii=False) if reply.tool_arguments is not None else reply.content
            if reply.tool_arguments is not None:
                value, problems = reply.tool_arguments, check(reply.tool_arguments)
            elif reply.finish_reason == "length":
                value, problems = None, ["the answer was cut off at the token limit"]
            else:
                try:
                    value = extract_json(reply.content)
                except ValueError as exc:
                    value, problems = None, [reply.tool_error or str(exc)]
                else:
                    problems = check(value)
            if not problems:
                return value, [], attempt, mode
            if attempt < self.repair_rounds:
                turns += [_msg("assistant", raw or "(empty)"), _msg("user", repair(problems))]
        return value, problems, self.repair_rounds, mode

    def _structured_call(self, messages: list[Message], schema: dict[str, Any], name: str,
                         usage: Usage) -> tuple[ChatReply, str]:
        if self.structured_mode != "auto":
            order: tuple[str, ...] = (self.structured_mode,)
        else:
            order = (self._accepted_mode,) if self._accepted_mode else AUTO_ORDER
        refused = []
        for i, mode in enumerate(order):
            try:
                reply = self._chat(messages, usage, **request_for(mode, schema, name))
            except TransientBackendError:
                raise
            except BackendError as exc:
                details = exc.details if isinstance(exc.details, dict) else {}
                status = details.get("status")
                refused_form = status in FORM_REFUSED_STATUS or details.get("form_refused")
                if self.structured_mode == "auto" and refused_form and i + 1 < len(order):
                    refused.append(f"{mode} ({status})")
                    continue
                raise
            if refused:
                usage.notes.append(f"server refused structured-output form(s) {', '.join(refused)}; using {mode}")
            self._accepted_mode = mode
            return reply, mode
        raise BackendError("no structured-output form was accepted")  # not reached: the last form re-raises

    # -- ProtoRAG ----------------------------------------------------------------------------

    def parse(self, protocol: str, references: list[Reference]) -> tuple[IntermediateParse, StageInfo, list[Message]]:
        usage = Usage()
        system = self._system_parse()
        user = render("parse_user", references=self._references_block(references, usage), protocol=protocol.strip())
        y0, _, rounds = self._read_parse([_msg("system", system), _msg("user", user)], usage)
        history = [_msg("system", system), _msg("user", user), _msg("assistant", write_ir(y0))]
        return y0, self._info("proto_rag", usage, repair_rounds=rounds, references=len(references)), history

    # -- RefineChecker -----------------------------------------------------------------------

    def _base_conversation(self, y0: IntermediateParse, history: list[Message], protocol: str) -> list[Message]:
        """The conversation to continue: the given history when it ends with Y0, else a fresh one."""
        canonical = write_ir(y0)
        if history and history[-1].get("role") == "assistant":
            try:
                if parse_ir(_parse_part(history[-1].get("content", "")).strip(), strict=False) == y0:
                    return list(history)
            except IRSyntaxError:
                pass
        head = [m for m in history if m.get("role") in ("system", "user")][:2] if history else []
        if len(head) < 2:
            head = [_msg("system", self._system_parse()),
                    _msg("user", render("parse_user", references="", protocol=protocol.strip()))]
        return [*head, _msg("assistant", canonical)]

    def refine(self, y0: IntermediateParse, notes: list[Note], history: list[Message],
               protocol: str) -> tuple[IntermediateParse, list[NoteAccount], StageInfo, list[Message]]:
        usage = Usage()
        base = self._base_conversation(y0, history, protocol)
        listed = "\n".join(f"{n.number}. {n.text}" for n in notes)
        ask = _msg("user", render("refine_user", notes=listed))
        y1, reply, rounds = self._read_parse([*base, ask], usage, cut=_parse_part)
        accounts = _read_accounts(reply.content, notes, y1, usage)
        account_json = json.dumps([{"note": a.number, "outcome": str(a.outcome), "subtasks": a.subtasks,
                                    "reason": a.reason} for a in accounts], ensure_ascii=False)
        answer = _msg("assistant", f"{write_ir(y1)}\n\n```json\n{account_json}\n```")
        info = self._info("refine_checker", usage, repair_rounds=rounds, notes=len(notes))
        return y1, accounts, info, [*base, ask, answer]

    # -- ActSchema ---------------------------------------------------------------------------

    def _program_messages(self, y1: IntermediateParse) -> list[Message]:
        return [_msg("system", render("schema_system", action_space=self.space.describe())),
                _msg("user", render("schema_user", parse=write_ir(y1)))]

    def _program_problems(self, value: Any) -> list[str]:
        return [str(v) for v in validate_program(value, self.space)]

    def to_program(self, y1: IntermediateParse) -> tuple[dict[str, Any], StageInfo]:
        usage = Usage()

        def repair(problems: list[str]) -> str:
            shown = problems[:MAX_LISTED_VIOLATIONS]
            more = f"\n- ... and {len(problems) - len(shown)} more" if len(problems) > len(shown) else ""
            return render("repair_program", violations="\n".join(f"- {p}" for p in shown) + more)

        program, problems, rounds, mode = self.structured_json(
            self._program_messages(y1), decoding_schema(self.space), "action_program", usage,
            self._program_problems, repair)
        if not isinstance(program, dict):
            raise BackendError(f"the model ({self.model}) gave no JSON action program in {rounds + 1} tries; "
                               f"last problem: {problems[0] if problems else 'not a JSON object'}")
        info = self._info("act_schema", usage, repair_rounds=rounds, structured_mode=mode)
        if problems:
            info.warnings.append(f"{len(problems)} violation(s) left after {rounds} repair round(s)")
        return program, info

    def to_program_unconstrained(self, y1: IntermediateParse) -> tuple[dict[str, Any], StageInfo]:
        """The --no-schema ablation: the same prompt, no structured output, no validation feedback."""
        usage = Usage()
        reply = self._chat(self._program_messages(y1), usage)
        try:
            program = extract_json(reply.content)
        except ValueError as exc:
            raise BackendError(f"the model ({self.model}) gave no JSON action program: {exc}") from None
        if not isinstance(program, dict):
            raise BackendError(f"the model ({self.model}) answered JSON that is not an object")
        return program, self._info("act_schema", usage, repair_rounds=0, structured_mode="none")


def _parse_span(text: str) -> tuple[int, int]:
    """Where the revised parse sits in a RefineChecker reply (it ends where the note account starts)."""
    first_block = re.search(r"^\W*monitor(?:ing)? condition", text, re.I | re.M)
    start = first_block.start() if first_block else 0
    m = _ACCOUNT_START.search(text, start)
    return start, (m.start() if m else len(text))


def _parse_part(text: str) -> str:
    start, end = _parse_span(text)
    return text[start:end]


def _read_accounts(text: str, notes: list[Note], y1: IntermediateParse, usage: Usage) -> list[NoteAccount]:
    by_number = {n.number: n for n in notes}
    raw: Any = None
    for candidate in (text[_parse_span(text)[1]:], text):
        try:
            raw = extract_json(candidate)
            break
        except ValueError:
            continue
    if isinstance(raw, dict):
        raw = raw.get("notes") or raw.get("account") or [raw]
    accounts: dict[int, NoteAccount] = {}
    if not isinstance(raw, list):
        usage.notes.append("the model's reply had no JSON account of the notes")
        raw = []
    valid_subtasks = {sub.number for _, sub in y1.iter_subtasks()}
    for item in raw:
        if not isinstance(item, dict):
            continue
        number = item.get("note", item.get("number"))
        try:
            number = int(number)
        except (TypeError, ValueError):
            continue
        if number not in by_number or number in accounts:
            continue
        word = re.sub(r"[\s-]+", "_", str(item.get("outcome", "")).strip().lower())
        outcome = _OUTCOME_WORDS.get(word)
        reason = item.get("reason")
        reason = str(reason) if reason not in (None, "") else None
        if outcome is None:
            outcome, reason = NoteOutcome.NOT_APPLIED, f"the model gave no usable outcome ({item.get('outcome')!r})"
        subtasks = []
        for s in item.get("subtasks") or []:
            try:
                if int(s) in valid_subtasks:
                    subtasks.append(int(s))
            except (TypeError, ValueError):
                continue
        accounts[number] = NoteAccount(number, by_number[number].text, outcome, subtasks=sorted(set(subtasks)),
                                       reason=reason)
    for n in notes:
        if n.number not in accounts:
            accounts[n.number] = NoteAccount(n.number, n.text, NoteOutcome.NOT_APPLIED,
                                             reason="the model gave no account of this note")
    return [accounts[n.number] for n in notes]
