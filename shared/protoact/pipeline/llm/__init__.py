"""The `openai` backend (any OpenAI-compatible chat endpoint, through LangChain) and the LLM judge.

Imports are lazy so that `python -m protoact.pipeline.llm.local_model` and the rules backend never
pay for LangChain.
"""

from __future__ import annotations

from typing import Any

__all__ = ["ChatClient", "JudgeResult", "OpenAIBackend", "judge_parse"]


def __getattr__(name: str) -> Any:
    if name == "OpenAIBackend":
        from protoact.pipeline.llm.backend import OpenAIBackend

        return OpenAIBackend
    if name == "ChatClient":
        from protoact.pipeline.llm.client import ChatClient

        return ChatClient
    if name in ("JudgeResult", "judge_parse"):
        from protoact.pipeline.llm import judge

        return getattr(judge, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
