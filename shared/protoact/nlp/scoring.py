"""Scoring predicted entities against gold ones: exact and partial span match, per type and micro.

- exact: a prediction counts when a gold entity has the same type, start and end;
- partial: a prediction counts when it overlaps a gold entity of the same type (each gold entity
  and each prediction is matched at most once, greedily in text order), as in the WNUT-2020 task.

Precision = matched predictions / predictions, recall = matched gold / gold, F1 their harmonic mean.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from protoact.nlp.brat import Entity, Relation


@dataclass
class Counts:
    gold: int = 0
    predicted: int = 0
    matched: int = 0

    @property
    def precision(self) -> float:
        return self.matched / self.predicted if self.predicted else 0.0

    @property
    def recall(self) -> float:
        return self.matched / self.gold if self.gold else 0.0

    @property
    def f1(self) -> float:
        p, r = self.precision, self.recall
        return 2 * p * r / (p + r) if p + r else 0.0

    def to_dict(self) -> dict:
        return {"gold": self.gold, "predicted": self.predicted, "matched": self.matched,
                "precision": self.precision, "recall": self.recall, "f1": self.f1}


@dataclass
class EntityScores:
    """Per-type counts for one matching mode; `micro` adds all types up."""

    per_type: dict[str, Counts] = field(default_factory=dict)

    @property
    def micro(self) -> Counts:
        total = Counts()
        for c in self.per_type.values():
            total.gold += c.gold
            total.predicted += c.predicted
            total.matched += c.matched
        return total

    def add(self, other: EntityScores) -> None:
        for t, c in other.per_type.items():
            mine = self.per_type.setdefault(t, Counts())
            mine.gold += c.gold
            mine.predicted += c.predicted
            mine.matched += c.matched


def score_entities(gold: Sequence[Entity], predicted: Sequence[Entity], *, partial: bool = False,
                   types: Iterable[str] | None = None) -> EntityScores:
    """Scores of one document (add documents up with `EntityScores.add`)."""
    keep = set(types) if types is not None else None
    gold = [e for e in gold if keep is None or e.type in keep]
    predicted = [e for e in predicted if keep is None or e.type in keep]
    scores = EntityScores()
    for t in sorted({e.type for e in gold} | {e.type for e in predicted}):
        scores.per_type[t] = Counts()
    for e in gold:
        scores.per_type[e.type].gold += 1
    for e in predicted:
        scores.per_type[e.type].predicted += 1
    if partial:
        matched = _overlap_matches(gold, predicted)
    else:
        gold_keys = Counter((e.type, e.start, e.end) for e in gold)
        matched = Counter()
        for e in predicted:
            key = (e.type, e.start, e.end)
            if gold_keys[key] > 0:
                gold_keys[key] -= 1
                matched[e.type] += 1
    for t, n in matched.items():
        scores.per_type[t].matched += n
    return scores


def _overlap_matches(gold: Sequence[Entity], predicted: Sequence[Entity]) -> Counter:
    matched: Counter = Counter()
    used: set[int] = set()
    by_type: dict[str, list[tuple[int, Entity]]] = {}
    for i, g in enumerate(sorted(gold, key=lambda e: (e.start, e.end))):
        by_type.setdefault(g.type, []).append((i, g))
    for p in sorted(predicted, key=lambda e: (e.start, e.end)):
        for i, g in by_type.get(p.type, ()):
            if i not in used and g.start < p.end and p.start < g.end:
                used.add(i)
                matched[p.type] += 1
                break
    return matched


def format_table(scores: EntityScores, title: str) -> str:
    rows = [f"{title}", f"{'type':<16}{'gold':>7}{'pred':>7}{'P':>8}{'R':>8}{'F1':>8}"]
    for t, c in sorted(scores.per_type.items(), key=lambda kv: -kv[1].gold):
        rows.append(f"{t:<16}{c.gold:>7}{c.predicted:>7}{c.precision:>8.3f}{c.recall:>8.3f}{c.f1:>8.3f}")
    m = scores.micro
    rows.append(f"{'micro':<16}{m.gold:>7}{m.predicted:>7}{m.precision:>8.3f}{m.recall:>8.3f}{m.f1:>8.3f}")
    return "\n".join(rows)


def score_relations(gold: Sequence[Relation], predicted: Sequence[Relation]) -> EntityScores:
    """Per relation type: a predicted link counts when a gold one has the same type and the same
    head and argument entities (type and exact span)."""
    scores = EntityScores()
    for r in gold:
        scores.per_type.setdefault(r.type, Counts()).gold += 1
    for r in predicted:
        scores.per_type.setdefault(r.type, Counts()).predicted += 1
    remaining = Counter(_relation_key(r) for r in gold)
    for r in predicted:
        key = _relation_key(r)
        if remaining[key] > 0:
            remaining[key] -= 1
            scores.per_type[r.type].matched += 1
    return scores


def _relation_key(r: Relation) -> tuple:
    return (r.type, r.head.type, r.head.start, r.head.end, r.argument.type, r.argument.start, r.argument.end)
