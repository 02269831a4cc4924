"""Multiset P/R/F1 (METRICS.md, 1 and 2) and normalised Levenshtein distance (METRICS.md, 5)."""

from __future__ import annotations

from collections import Counter
from collections.abc import Hashable, Iterable, Sequence
from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class PRF:
    """Multiset counts and the precision/recall/F1 derived from them (0 when a denominator is 0)."""

    tp: int
    fp: int
    fn: int

    @property
    def precision(self) -> float:
        return self.tp / (self.tp + self.fp) if self.tp + self.fp else 0.0

    @property
    def recall(self) -> float:
        return self.tp / (self.tp + self.fn) if self.tp + self.fn else 0.0

    @property
    def f1(self) -> float:
        p, r = self.precision, self.recall
        return 2 * p * r / (p + r) if p + r else 0.0

    def to_dict(self) -> dict:
        return {**asdict(self), "precision": self.precision, "recall": self.recall, "f1": self.f1}


def multiset_prf(gt: Iterable[Hashable], pred: Iterable[Hashable]) -> PRF:
    """For every label L: TP += min(gt[L], pred[L]), FP += (pred-gt)+, FN += (gt-pred)+."""
    g, p = Counter(gt), Counter(pred)
    tp = fp = fn = 0
    for label in g.keys() | p.keys():
        a, b = g[label], p[label]
        tp += min(a, b)
        fp += max(b - a, 0)
        fn += max(a - b, 0)
    return PRF(tp, fp, fn)


def levenshtein(a: Sequence[Hashable], b: Sequence[Hashable]) -> int:
    """Edit distance with unit insertion, deletion and substitution costs."""
    if len(a) < len(b):
        a, b = b, a
    previous = list(range(len(b) + 1))
    for i, x in enumerate(a, 1):
        current = [i]
        for j, y in enumerate(b, 1):
            current.append(min(previous[j] + 1, current[j - 1] + 1, previous[j - 1] + (x != y)))
        previous = current
    return previous[-1]


@dataclass(frozen=True)
class LevenshteinScore:
    distance: int
    gt_length: int

    @property
    def normalized(self) -> float:
        """distance / gt_length. With an empty ground truth: 0.0 if the prediction is empty too,
        otherwise the raw distance (as if divided by 1)."""
        return self.distance / self.gt_length if self.gt_length else float(self.distance)

    def to_dict(self) -> dict:
        return {"distance": self.distance, "gt_length": self.gt_length, "normalized": self.normalized}


def normalized_levenshtein(gt: Sequence[Hashable], pred: Sequence[Hashable]) -> LevenshteinScore:
    return LevenshteinScore(levenshtein(gt, pred), len(gt))
