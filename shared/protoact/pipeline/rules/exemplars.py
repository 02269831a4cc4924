"""Using ProtoRAG retrieved chunks as exemplars. NOT IMPLEMENTED YET: both functions are identity
stubs, so references currently have no effect (RulesBackend.ablation_support["rag"] is False)."""

from __future__ import annotations

from protoact.ir import IntermediateParse
from protoact.pipeline.types import Reference


def lexicon_from(references: list[Reference]) -> dict[str, str]:
    return {}


def apply_names(y0: IntermediateParse, lexicon: dict[str, str]) -> IntermediateParse:
    return y0
