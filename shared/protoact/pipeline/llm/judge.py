"""The LLM judge: rate an intermediate parse against its protocol and the parsing conventions.

`judge_parse(protocol_text, parse_text)` -> `JudgeResult` with a score from 1 to 5 in steps of 0.5,
advantages, main problems and a summary. The reply is asked for as structured output and checked;
junk (no JSON, a score off the scale, missing fields) goes back to the model for at most
`repair_rounds` more tries, then a `BackendError`.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import Any

from protoact.config import ProtoActSettings
from protoact.errors import BackendError, InputError
from protoact.pipeline.llm.backend import OpenAIBackend
from protoact.pipeline.llm.client import Usage
from protoact.pipeline.llm.prompts import render
from protoact.pipeline.types import StageInfo

SCORES = [x / 2 for x in range(2, 11)]  # 1.0, 1.5, ..., 5.0
MAX_POINTS = 6
MAX_POINT_CHARS = 240
MAX_SUMMARY_CHARS = 400
# No `maxLength` in the decoding schema: llama.cpp unrolls it into one nested optional per
# character, and past 256 levels (llama-cpp-python 0.3.38) the grammar is refused and the server
# process dies. Lengths are capped after decoding instead (`_verdict`); max_tokens bounds the reply.
JUDGE_SCHEMA: dict[str, Any] = {
    "type": "object",
    "additionalProperties": False,
    "required": ["score", "advantages", "main_problems", "summary"],
    "properties": {
        "score": {"type": "number", "enum": SCORES},
        "advantages": {"type": "array", "maxItems": MAX_POINTS, "items": {"type": "string"}},
        "main_problems": {"type": "array", "maxItems": MAX_POINTS, "items": {"type": "string"}},
        "summary": {"type": "string", "minLength": 1},
    },
}


@dataclass
class JudgeResult:
    score: float
    advantages: list[str]
    main_problems: list[str]
    summary: str
    info: StageInfo | None = field(default=None, compare=False)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["info"] = self.info.to_dict() if self.info else None
        return d


def _string_list(value: Any) -> list[str] | None:
    if isinstance(value, str):
        return [value] if value.strip() else []
    if isinstance(value, list) and all(isinstance(v, str) for v in value):
        return [v for v in value if v.strip()]
    return None


def check_verdict(value: Any) -> list[str]:
    """What is wrong with a judge reply (empty when usable)."""
    if not isinstance(value, dict):
        return ["the answer must be one JSON object"]
    problems = []
    score = value.get("score")
    if isinstance(score, str):
        try:
            score = float(score.strip())
        except ValueError:
            score = None
    if isinstance(score, bool) or not isinstance(score, int | float):
        problems.append(f"'score' must be a number from 1 to 5, got {value.get('score')!r}")
    elif not 1 <= score <= 5 or float(score) * 2 != int(float(score) * 2):
        problems.append(f"'score' must be one of 1, 1.5, 2, ..., 5, got {score}")
    for key in ("advantages", "main_problems"):
        if _string_list(value.get(key)) is None:
            problems.append(f"'{key}' must be a list of strings")
    if not isinstance(value.get("summary"), str) or not value["summary"].strip():
        problems.append("'summary' must be a non-empty string")
    return problems


def _clip(text: str, limit: int) -> str:
    text = text.strip()
    return text if len(text) <= limit else text[: limit - 1].rstrip() + "…"


def _verdict(value: dict[str, Any]) -> tuple[float, list[str], list[str], str]:
    score = float(value["score"]) if not isinstance(value["score"], str) else float(value["score"].strip())
    points = {key: [_clip(v, MAX_POINT_CHARS) for v in _string_list(value[key]) or []][:MAX_POINTS]
              for key in ("advantages", "main_problems")}
    return score, points["advantages"], points["main_problems"], _clip(value["summary"], MAX_SUMMARY_CHARS)


def judge_parse(protocol_text: str, parse_text: str, *, backend: OpenAIBackend | None = None,
                settings: ProtoActSettings | None = None) -> JudgeResult:
    if not protocol_text or not protocol_text.strip():
        raise InputError("the protocol text is empty")
    if not parse_text or not parse_text.strip():
        raise InputError("the parse text is empty")
    started = time.perf_counter()
    backend = backend or OpenAIBackend.from_settings(settings)
    usage = Usage()
    messages = [{"role": "system", "content": render("judge_system")},
                {"role": "user", "content": render("judge_user", protocol=protocol_text.strip(), parse=parse_text.strip())}]

    def repair(problems: list[str]) -> str:
        return render("judge_repair", error="; ".join(problems))

    value, problems, rounds, mode = backend.structured_json(messages, JUDGE_SCHEMA, "parse_verdict", usage,
                                                            check_verdict, repair)
    if problems:
        raise BackendError(f"the judge model ({backend.model}) gave no usable verdict in {rounds + 1} tries; "
                           f"last problem: {'; '.join(problems)}")
    score, advantages, main_problems, summary = _verdict(value)
    info = StageInfo(stage="judge", backend=backend.name, model=backend.model,
                     duration_ms=(time.perf_counter() - started) * 1000, prompt_tokens=usage.prompt_tokens,
                     completion_tokens=usage.completion_tokens, warnings=list(usage.notes),
                     extra={"calls": usage.calls, "retries": usage.retries, "repair_rounds": rounds,
                            "structured_mode": mode})
    return JudgeResult(score=score, advantages=advantages, main_problems=main_problems, summary=summary, info=info)
