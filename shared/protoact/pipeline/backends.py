"""Backend registry: name -> factory. Backends are imported lazily so that the rules backend never
pays for LangChain and the openai backend never pays for anything it doesn't use."""

from __future__ import annotations

from protoact.config import ProtoActSettings, get_settings
from protoact.errors import InputError
from protoact.pipeline.types import Backend

BACKENDS = ("rules", "openai", "hybrid")


def get_backend(name: str, settings: ProtoActSettings | None = None) -> Backend:
    settings = settings or get_settings()
    if name == "rules":
        from protoact.pipeline.rules import RulesBackend

        return RulesBackend()
    if name == "openai":
        from protoact.pipeline.llm import OpenAIBackend

        return OpenAIBackend.from_settings(settings)
    if name == "hybrid":
        from protoact.pipeline.hybrid import HybridBackend

        return HybridBackend.from_settings(settings)
    raise InputError(f"unknown backend {name!r}; choose one of: {', '.join(BACKENDS)}")
