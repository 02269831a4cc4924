"""Pairing of ground-truth and predicted items for the value metrics (METRICS.md, 3.1).

Items are grouped by label (action name stripped of surrounding white space; monitor type). For the
labels in :data:`ACTION_MATCH_KEYS` / :data:`MONITOR_MATCH_KEYS` the pairs are a minimum-cost
assignment (``scipy.optimize.linear_sum_assignment``) on ``1 - Jaccard`` of the lower-cased token
sets of the item's values for those keys joined with spaces; the cost matrix has ground-truth rows
and predicted columns, both in document order, so ties are broken exactly as scipy breaks them on
that matrix. Other labels pair the k-th ground-truth occurrence with the k-th predicted one. Each
group yields ``min(#gt, #pred)`` pairs; pairs with zero similarity count.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping, Sequence
from typing import Any

from protoact.metrics.flatten import action_name, monitor_type
from protoact.metrics.tokenize import tokenize

ACTION_MATCH_KEYS: dict[str, tuple[str, ...]] = {
    "transfer": ("object", "source", "target"),
    "shake": ("object",),
    "transfer_liquid": ("source", "target"),
    "aspirate": ("object", "amount"),
    "dispense": ("place", "amount"),
    "discard_medium": ("object",),
    "start_device": ("device",),
}

MONITOR_MATCH_KEYS: dict[str, tuple[str, ...]] = {
    "device_state": ("device", "state"),
    "wait_time": ("time", "device"),
    "visual_state": ("observe",),
    "resource_ready": ("prepare",),
}

Pair = tuple[dict, dict]


def match_text(item: Mapping[str, Any], keys: Sequence[str]) -> str:
    """The item's values for ``keys`` (those present), joined with spaces, in key order."""
    return " ".join(str(item[key]) for key in keys if key in item and item[key] is not None)


def token_set(item: Mapping[str, Any], keys: Sequence[str]) -> frozenset[str]:
    return frozenset(tokenize(match_text(item, keys).lower()))


def jaccard(a: frozenset[str], b: frozenset[str]) -> float:
    """|a & b| / |a | b|; 0.0 when both sets are empty."""
    union = len(a | b)
    return len(a & b) / union if union else 0.0


def _group(
    items: Sequence[dict], label: Callable[[Mapping[str, Any]], Hashable]
) -> dict[Hashable, list[dict]]:
    groups: dict[Hashable, list[dict]] = {}
    for item in items:
        groups.setdefault(label(item), []).append(item)
    return groups


def hungarian_pairs(gt: Sequence[dict], pred: Sequence[dict], keys: Sequence[str]) -> list[Pair]:
    """Minimum-cost assignment on ``1 - jaccard`` (gt rows, pred columns, document order)."""
    if not gt or not pred:
        return []
    import numpy as np
    from scipy.optimize import linear_sum_assignment

    gt_sets = [token_set(item, keys) for item in gt]
    pred_sets = [token_set(item, keys) for item in pred]
    cost = np.array([[1.0 - jaccard(g, p) for p in pred_sets] for g in gt_sets], dtype=float)
    rows, cols = linear_sum_assignment(cost)
    return [(gt[r], pred[c]) for r, c in zip(rows.tolist(), cols.tolist(), strict=True)]


def in_order_pairs(gt: Sequence[dict], pred: Sequence[dict]) -> list[Pair]:
    """The k-th ground-truth item with the k-th predicted item."""
    return list(zip(gt, pred, strict=False))


def _pair_items(
    gt: Sequence[dict],
    pred: Sequence[dict],
    label: Callable[[Mapping[str, Any]], Hashable],
    match_keys: Mapping[str, Sequence[str]],
) -> list[Pair]:
    gt_groups, pred_groups = _group(gt, label), _group(pred, label)
    pairs: list[Pair] = []
    for name, gt_items in gt_groups.items():  # ground-truth first-appearance order
        pred_items = pred_groups.get(name)
        if not pred_items:
            continue
        keys = match_keys.get(name) if isinstance(name, str) else None
        if keys is not None:
            pairs.extend(hungarian_pairs(gt_items, pred_items, keys))
        else:
            pairs.extend(in_order_pairs(gt_items, pred_items))
    return pairs


def pair_actions(gt: Sequence[dict], pred: Sequence[dict]) -> list[Pair]:
    """Pairs of (ground-truth action, predicted action) as described in the module docstring."""
    return _pair_items(gt, pred, action_name, ACTION_MATCH_KEYS)


def pair_monitors(gt: Sequence[dict], pred: Sequence[dict]) -> list[Pair]:
    """Pairs of (ground-truth monitor, predicted monitor); types outside the four known ones pair
    in order."""
    return _pair_items(gt, pred, monitor_type, MONITOR_MATCH_KEYS)


def value_pairs(pairs: Sequence[Pair], label_key: str) -> list[tuple[Any, Any]]:
    """(gt value, pred value) for every key present on both sides of each pair, except ``label_key``,
    in ground-truth key order."""
    out: list[tuple[Any, Any]] = []
    for g, p in pairs:
        for key, value in g.items():
            if key != label_key and key in p:
                out.append((value, p[key]))
    return out
