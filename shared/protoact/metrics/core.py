"""Scoring of one predicted action program against its ground truth, and aggregation.

See ``../shared/METRICS.md``. Every metric flattens the stages first; only the Levenshtein metric
looks at order.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from protoact.metrics.bleu import sentence_bleu
from protoact.metrics.counts import PRF, LevenshteinScore, multiset_prf, normalized_levenshtein
from protoact.metrics.flatten import ACTION_KEY, TYPE_KEY, action_name, flatten, monitor_type, param_keys
from protoact.metrics.pairing import pair_actions, pair_monitors, value_pairs

SUMMARY_KEYS = (
    "action_f1",
    "monitor_f1",
    "action_param_f1",
    "monitor_param_f1",
    "action_bleu",
    "monitor_bleu",
    "ldn",
    "action_scibert",
    "monitor_scibert",
)


@dataclass(frozen=True)
class BleuScore:
    """Sum and count of value BLEU scores; ``mean`` is sum/count, and 0.0 when count is 0 (no
    value pairs, e.g. an empty prediction: it scores zero rather than being left out)."""

    sum: float
    count: int

    @property
    def mean(self) -> float:
        return self.sum / self.count if self.count else 0.0

    def to_dict(self) -> dict:
        return {"sum": self.sum, "count": self.count, "mean": self.mean}


@dataclass(frozen=True)
class ProtocolScore:
    action_primitive: PRF
    monitor_type: PRF
    action_param_key: PRF
    monitor_param_key: PRF
    action_param_bleu: BleuScore
    monitor_param_bleu: BleuScore
    action_levenshtein: LevenshteinScore
    action_scibert: Any  # protoact.metrics.scibert.SciBertResult
    monitor_scibert: Any

    def to_dict(self) -> dict:
        """Nested dict in the shape of ``expected_metrics.json`` plus the two SciBERT entries."""
        return {
            "action_primitive": self.action_primitive.to_dict(),
            "monitor_type": self.monitor_type.to_dict(),
            "action_param_key": self.action_param_key.to_dict(),
            "monitor_param_key": self.monitor_param_key.to_dict(),
            "action_param_bleu": self.action_param_bleu.to_dict(),
            "monitor_param_bleu": self.monitor_param_bleu.to_dict(),
            "action_levenshtein": self.action_levenshtein.to_dict(),
            "action_scibert": self.action_scibert.to_dict(),
            "monitor_scibert": self.monitor_scibert.to_dict(),
        }

    def summary(self) -> dict[str, float | None]:
        """Flat per-protocol table row with the keys of :data:`SUMMARY_KEYS`."""
        return {
            "action_f1": self.action_primitive.f1,
            "monitor_f1": self.monitor_type.f1,
            "action_param_f1": self.action_param_key.f1,
            "monitor_param_f1": self.monitor_param_key.f1,
            "action_bleu": self.action_param_bleu.mean,
            "monitor_bleu": self.monitor_param_bleu.mean,
            "ldn": self.action_levenshtein.normalized,
            "action_scibert": self.action_scibert.mean,
            "monitor_scibert": self.monitor_scibert.mean,
        }


def _bleu(pairs: list[tuple[Any, Any]]) -> BleuScore:
    return BleuScore(math.fsum(sentence_bleu(g, p) for g, p in pairs), len(pairs))


_default_scorer: Any = None


def _resolve_scorer(scibert: Any) -> Any:
    """None -> the process-wide scorer from settings; False -> skip; str/Path -> a scorer for it."""
    global _default_scorer
    from protoact.metrics.scibert import SciBertScorer

    if scibert is None:
        if _default_scorer is None:
            _default_scorer = SciBertScorer()
        return _default_scorer
    if isinstance(scibert, str | Path):
        return SciBertScorer(scibert)
    return scibert


def _scibert(scorer: Any, pairs: list[tuple[Any, Any]]) -> Any:
    from protoact.metrics.scibert import SciBertResult

    if scorer is False:
        return SciBertResult(mean=None, count=len(pairs), reason="SciBERTScore not requested (scibert=False)")
    return scorer.score(pairs)


def score_program(
    gt: Mapping[str, Any], pred: Mapping[str, Any] | None, *, scibert: Any = None
) -> ProtocolScore:
    """Score ``pred`` against ``gt`` (both ``{"stages": [{"monitor": [...], "subtasks": [...]}]}``).

    ``scibert``: a :class:`~protoact.metrics.scibert.SciBertScorer` (reused, with its cache), a
    local model path, ``False`` to skip the metric, or ``None`` (default) for a shared scorer built
    from the setting ``scibert_model_path`` - when that is unset the metric is reported unavailable
    (None with a reason) without importing torch. A missing/empty prediction scores zero (F1 0,
    BLEU 0 with count 0, ldn 1.0).
    """
    gt_monitors, gt_actions = flatten(gt)
    pred_monitors, pred_actions = flatten(pred)

    gt_names = [action_name(a) for a in gt_actions]
    pred_names = [action_name(a) for a in pred_actions]

    action_pairs = value_pairs(pair_actions(gt_actions, pred_actions), ACTION_KEY)
    monitor_pairs = value_pairs(pair_monitors(gt_monitors, pred_monitors), TYPE_KEY)

    scorer = _resolve_scorer(scibert) if scibert is not False else False

    return ProtocolScore(
        action_primitive=multiset_prf(gt_names, pred_names),
        monitor_type=multiset_prf(
            (monitor_type(m) for m in gt_monitors), (monitor_type(m) for m in pred_monitors)
        ),
        action_param_key=multiset_prf(
            (k for a in gt_actions for k in param_keys(a, ACTION_KEY)),
            (k for a in pred_actions for k in param_keys(a, ACTION_KEY)),
        ),
        monitor_param_key=multiset_prf(
            (k for m in gt_monitors for k in param_keys(m, TYPE_KEY)),
            (k for m in pred_monitors for k in param_keys(m, TYPE_KEY)),
        ),
        action_param_bleu=_bleu(action_pairs),
        monitor_param_bleu=_bleu(monitor_pairs),
        action_levenshtein=normalized_levenshtein(gt_names, pred_names),
        action_scibert=_scibert(scorer, action_pairs),
        monitor_scibert=_scibert(scorer, monitor_pairs),
    )


def aggregate(
    per_protocol: Mapping[str, Mapping[str, float | None]],
) -> dict[str, dict[str, float | int | None]]:
    """Mean and POPULATION standard deviation (ddof=0) of each metric across protocols.

    ``per_protocol`` maps a protocol id to its flat summary (:meth:`ProtocolScore.summary`).
    ``None`` values (e.g. an unavailable SciBERTScore) are skipped; ``n`` is the number of values
    used, and ``mean``/``std`` are None when ``n`` is 0. Metrics appear in :data:`SUMMARY_KEYS`
    order, followed by any other keys found.
    """
    keys = list(SUMMARY_KEYS)
    for row in per_protocol.values():
        keys.extend(k for k in row if k not in keys)
    out: dict[str, dict[str, float | int | None]] = {}
    for key in keys:
        values = [float(row[key]) for row in per_protocol.values() if row.get(key) is not None]
        n = len(values)
        if n == 0:
            out[key] = {"mean": None, "std": None, "n": 0}
            continue
        mean = math.fsum(values) / n
        std = math.sqrt(math.fsum((v - mean) ** 2 for v in values) / n)
        out[key] = {"mean": mean, "std": std, "n": n}
    return out
