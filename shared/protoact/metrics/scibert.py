"""SciBERTScore (METRICS.md, 4): cosine similarity of mean-pooled SciBERT encodings of value pairs.

The paper uses ``allenai/scibert_scivocab_uncased``. Its weights are not downloaded here: the
scorer takes a LOCAL model folder (argument, or setting ``PROTOACT_SCIBERT_MODEL_PATH``) and,
without one, reports itself as unavailable (value ``None`` plus a reason) rather than substituting
another model. torch and transformers are imported only when a model is actually loaded.

Encoding: each value (``str`` of it) is tokenised with the model's tokenizer (with special tokens,
truncated to the model's maximum length), the ``last_hidden_state`` is mean-pooled over all its
tokens including [CLS] and [SEP] (padding excluded via the attention mask, so batching does not
change a vector), and the score of a pair is the cosine similarity of the two vectors. The metric
is the mean over pairs. Encodings of repeated strings are cached.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

PAPER_MODEL = "allenai/scibert_scivocab_uncased"


@dataclass(frozen=True)
class SciBertResult:
    """Mean cosine over ``count`` value pairs; ``mean`` is None (with ``reason``) when unavailable.

    With the model available and no pairs, ``mean`` is 0.0 (as for BLEU)."""

    mean: float | None
    count: int
    sum: float | None = None
    reason: str | None = None

    @property
    def available(self) -> bool:
        return self.mean is not None

    def to_dict(self) -> dict:
        return {"sum": self.sum, "count": self.count, "mean": self.mean, "reason": self.reason}


class SciBertUnavailable(RuntimeError):
    """Raised by :meth:`SciBertScorer.encode` when no usable model is configured."""


class SciBertScorer:
    """Lazily loaded SciBERT encoder with a per-instance cache of string encodings.

    ``model_path``: a local folder loadable by ``AutoTokenizer``/``AutoModel``; when omitted, the
    setting ``scibert_model_path`` is used; when that is unset too, the scorer is unavailable.
    """

    def __init__(
        self,
        model_path: str | Path | None = None,
        *,
        batch_size: int = 32,
        device: str = "cpu",
        use_settings: bool = True,
    ) -> None:
        if model_path is None and use_settings:
            from protoact.config import get_settings

            model_path = get_settings().scibert_model_path
        self.model_path: Path | None = Path(model_path) if model_path is not None else None
        self.batch_size = batch_size
        self.device = device
        self._tokenizer: Any = None
        self._model: Any = None
        self._cache: dict[str, Any] = {}
        self._load_error: str | None = None

    # -- availability -------------------------------------------------------------------------
    @property
    def unavailable_reason(self) -> str | None:
        """Why the scorer cannot run (None when it can, as far as is known before loading)."""
        if self.model_path is None:
            return (
                f"SciBERTScore unavailable: no local model path for {PAPER_MODEL} "
                "(set PROTOACT_SCIBERT_MODEL_PATH or pass model_path)"
            )
        if not self.model_path.is_dir():
            return f"SciBERTScore unavailable: model path {self.model_path} is not a folder"
        return self._load_error

    def _load(self) -> None:
        if self._model is not None:
            return
        reason = self.unavailable_reason
        if reason is not None:
            raise SciBertUnavailable(reason)
        try:
            import torch
            from transformers import AutoModel, AutoTokenizer

            tokenizer = AutoTokenizer.from_pretrained(str(self.model_path), local_files_only=True)
            model = AutoModel.from_pretrained(str(self.model_path), local_files_only=True)
        except Exception as exc:  # a broken folder is "unavailable", with the reason
            self._load_error = f"SciBERTScore unavailable: cannot load {self.model_path}: {exc}"
            raise SciBertUnavailable(self._load_error) from exc
        model.eval()
        model.to(self.device)
        self._torch = torch
        self._tokenizer = tokenizer
        self._model = model

    # -- encoding -----------------------------------------------------------------------------
    def _max_length(self) -> int:
        limit = getattr(self._tokenizer, "model_max_length", None)
        pos = getattr(self._model.config, "max_position_embeddings", None)
        candidates = [v for v in (limit, pos) if isinstance(v, int) and 0 < v < 100_000]
        return min(candidates) if candidates else 512

    def _encode_batch(self, texts: list[str]) -> Any:
        torch = self._torch
        enc = self._tokenizer(
            texts,
            padding=True,
            truncation=True,
            max_length=self._max_length(),
            return_tensors="pt",
        )
        enc = {k: v.to(self.device) for k, v in enc.items()}
        with torch.no_grad():
            hidden = self._model(**enc).last_hidden_state  # (batch, seq, dim)
        mask = enc["attention_mask"].unsqueeze(-1).to(hidden.dtype)
        pooled = (hidden * mask).sum(dim=1) / mask.sum(dim=1).clamp(min=1.0)
        return pooled.to(torch.float64).cpu()

    def encode(self, texts: Iterable[Any]) -> list[Any]:
        """Mean-pooled vectors (float64 torch tensors) of ``texts``, using and filling the cache."""
        self._load()
        strings = [t if isinstance(t, str) else str(t) for t in texts]
        missing = list(dict.fromkeys(s for s in strings if s not in self._cache))
        for start in range(0, len(missing), self.batch_size):
            chunk = missing[start : start + self.batch_size]
            vectors = self._encode_batch(chunk)
            for text, vector in zip(chunk, vectors, strict=True):
                self._cache[text] = vector
        return [self._cache[s] for s in strings]

    def similarity(self, a: Any, b: Any) -> float:
        va, vb = self.encode([a, b])
        return _cosine(va, vb)

    def score(self, pairs: Sequence[tuple[Any, Any]]) -> SciBertResult:
        """Mean cosine over (gt value, pred value) pairs, or an unavailable result."""
        try:
            self._load()
        except SciBertUnavailable as exc:
            return SciBertResult(mean=None, count=len(pairs), reason=str(exc))
        if not pairs:
            return SciBertResult(mean=0.0, count=0, sum=0.0)
        vectors = self.encode([v for pair in pairs for v in pair])
        total = math.fsum(_cosine(vectors[2 * i], vectors[2 * i + 1]) for i in range(len(pairs)))
        return SciBertResult(mean=total / len(pairs), count=len(pairs), sum=total)


def _cosine(a: Any, b: Any) -> float:
    na = float(a.norm())
    nb = float(b.norm())
    if na == 0.0 or nb == 0.0:
        return 0.0
    return float((a @ b) / (na * nb))


def unavailable(count: int, reason: str) -> SciBertResult:
    return SciBertResult(mean=None, count=count, reason=reason)
