"""The offline, deterministic `rules` backend (no LLM). See `backend.py` and NOTES.md."""

from protoact.pipeline.rules.backend import RulesBackend

__all__ = ["RulesBackend"]
