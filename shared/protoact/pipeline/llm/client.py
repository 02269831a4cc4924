"""One chat call to an OpenAI-compatible endpoint through LangChain (`langchain_openai.ChatOpenAI`),
with the project's retry policy and error mapping.

- Timeouts, connection failures, 429 and 5xx are retried with exponential backoff (honouring a
  `Retry-After` header), at most `max_retries` times; then `TransientBackendError`.
- Any other refusal (400, 401, 404, 422...) is a `BackendError` at once, carrying the HTTP status in
  `details` so that callers can fall back (e.g. to another structured-output form).
- Token usage of every successful call is returned, so stages can add it up.
"""

from __future__ import annotations

import random
import re
import time
from dataclasses import dataclass, field
from typing import Any

from protoact.errors import BackendError, ConfigurationError, TransientBackendError
from protoact.pipeline.types import Message

TRANSIENT_STATUS = {408, 409, 425, 429, 500, 502, 503, 504}
# Some servers answer a request form they do not support with a 5xx (llama-cpp-python: 500 with a
# validation error for response_format type "json_schema"). Retrying cannot help; the caller may
# fall back to another form.
_FORM_REFUSAL = re.compile(r"response_format|tool_choice|json_schema|literal_error|validation error", re.I)


@dataclass
class ChatReply:
    content: str
    tool_arguments: dict[str, Any] | None = None  # the first tool call's parsed arguments
    tool_error: str | None = None  # why a tool call could not be read
    finish_reason: str | None = None
    prompt_tokens: int | None = None
    completion_tokens: int | None = None
    attempts: int = 1


@dataclass
class Usage:
    """Running totals for one stage."""

    prompt_tokens: int | None = None
    completion_tokens: int | None = None
    calls: int = 0
    retries: int = 0
    notes: list[str] = field(default_factory=list)

    def add(self, reply: ChatReply) -> None:
        self.calls += 1
        self.retries += reply.attempts - 1
        if reply.prompt_tokens is not None:
            self.prompt_tokens = (self.prompt_tokens or 0) + reply.prompt_tokens
        if reply.completion_tokens is not None:
            self.completion_tokens = (self.completion_tokens or 0) + reply.completion_tokens


def _to_langchain(messages: list[Message]) -> list[Any]:
    from langchain_core.messages import AIMessage, HumanMessage, SystemMessage

    kinds = {"system": SystemMessage, "user": HumanMessage, "assistant": AIMessage}
    out = []
    for m in messages:
        role = m.get("role")
        if role not in kinds:
            raise BackendError(f"conversation message with unknown role {role!r}")
        out.append(kinds[role](content=m.get("content", "")))
    return out


def _status_of(exc: Exception) -> int | None:
    status = getattr(exc, "status_code", None)
    if status is None:
        response = getattr(exc, "response", None)
        status = getattr(response, "status_code", None)
    return int(status) if isinstance(status, int) else None


def _retry_after(exc: Exception) -> float | None:
    response = getattr(exc, "response", None)
    headers = getattr(response, "headers", None)
    if not headers:
        return None
    value = headers.get("retry-after")
    try:
        return float(value) if value is not None else None
    except ValueError:
        return None


def _short(exc: Exception) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text[:300]}"


class ChatClient:
    def __init__(self, *, base_url: str, model: str, api_key: str | None, timeout_s: float = 120.0,
                 max_retries: int = 4, temperature: float = 0.0, max_tokens: int | None = None,
                 retry_base_s: float = 0.5, retry_cap_s: float = 20.0) -> None:
        if not base_url:
            raise ConfigurationError("the openai backend needs an endpoint: set PROTOACT_LLM_BASE_URL")
        if not model:
            raise ConfigurationError("the openai backend needs a model name: set PROTOACT_LLM_MODEL")
        self.base_url = base_url
        self.model = model
        self.max_retries = max(0, int(max_retries))
        self.retry_base_s = retry_base_s
        self.retry_cap_s = retry_cap_s
        self.max_tokens = max_tokens
        from langchain_openai import ChatOpenAI

        # Retries are ours (counted, bounded, mapped to project errors), not the SDK's.
        self._llm = ChatOpenAI(base_url=base_url, model=model, api_key=api_key or "not-needed",
                               timeout=timeout_s, max_retries=0, temperature=temperature)

    def chat(self, messages: list[Message], *, response_format: dict[str, Any] | None = None,
             tools: list[dict[str, Any]] | None = None, tool_choice: Any = None,
             max_tokens: int | None = None) -> ChatReply:
        lc_messages = _to_langchain(messages)
        kwargs: dict[str, Any] = {}
        # Sent through extra_body so that they reach the server exactly as written: llama.cpp's
        # {"type": "json_object", "schema": ...} is not an OpenAI-SDK type, and LangChain renames
        # max_tokens to max_completion_tokens, which llama.cpp and other compatible servers ignore.
        extra: dict[str, Any] = {}
        if response_format is not None:
            extra["response_format"] = response_format
        if (max_tokens or self.max_tokens) is not None:
            extra["max_tokens"] = max_tokens or self.max_tokens
        if extra:
            kwargs["extra_body"] = extra
        if tools is not None:
            kwargs["tools"] = tools
        if tool_choice is not None:
            kwargs["tool_choice"] = tool_choice
        attempt = 0
        while True:
            attempt += 1
            try:
                message = self._llm.invoke(lc_messages, **kwargs)
                break
            except Exception as exc:
                transient, status = self._classify(exc)
                form_refused = status is not None and bool(_FORM_REFUSAL.search(str(exc)))
                if not transient or form_refused:
                    raise BackendError(f"LLM endpoint {self.base_url} refused the request ({status or 'no status'}): "
                                       f"{_short(exc)}", details={"status": status, "form_refused": form_refused}) from exc
                if attempt > self.max_retries:
                    raise TransientBackendError(
                        f"LLM endpoint {self.base_url} still failing after {attempt} attempt(s): {_short(exc)}",
                        details={"status": status, "attempts": attempt}) from exc
                delay = min(self.retry_cap_s, self.retry_base_s * 2 ** (attempt - 1))
                hinted = _retry_after(exc)
                if hinted is not None:
                    delay = min(self.retry_cap_s, max(delay, hinted))
                time.sleep(delay * (1 + 0.1 * random.random()))
        return self._reply(message, attempt)

    @staticmethod
    def _classify(exc: Exception) -> tuple[bool, int | None]:
        import httpx
        import openai

        status = _status_of(exc)
        if isinstance(exc, openai.APITimeoutError | openai.APIConnectionError | httpx.TimeoutException
                      | httpx.TransportError | TimeoutError | ConnectionError):
            return True, status
        if isinstance(exc, openai.APIStatusError):
            return (status in TRANSIENT_STATUS or (status or 0) >= 500), status
        return False, status

    @staticmethod
    def _reply(message: Any, attempts: int) -> ChatReply:
        content = message.content if isinstance(message.content, str) else "".join(
            part.get("text", "") if isinstance(part, dict) else str(part) for part in message.content)
        usage = getattr(message, "usage_metadata", None) or {}
        meta = getattr(message, "response_metadata", None) or {}
        reply = ChatReply(content=content or "", finish_reason=meta.get("finish_reason"),
                          prompt_tokens=usage.get("input_tokens"), completion_tokens=usage.get("output_tokens"),
                          attempts=attempts)
        if message.tool_calls:
            reply.tool_arguments = dict(message.tool_calls[0].get("args") or {})
        elif getattr(message, "invalid_tool_calls", None):
            bad = message.invalid_tool_calls[0]
            reply.tool_error = f"tool call arguments are not valid JSON: {bad.get('error') or bad.get('args')!s:.200}"
        return reply
