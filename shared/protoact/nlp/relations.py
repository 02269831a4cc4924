"""Learned links between entities of one segment: Acts-on, Site, Using, Setting, Measure, Mod-Link...

Every ordered pair of entities in a segment whose type pair occurs in training, with at most 7
entities between them, is a candidate. A
linear classifier (trained with scikit-learn's SGD logistic regression, run here with numpy) scores
each candidate over the relation types and "none", from the pair's types, order, distance, the
entities and words between them and the words themselves. Each argument keeps at most its one best
incoming link from an action and one from another entity.
"""

from __future__ import annotations

import bisect
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from protoact.nlp.brat import Entity, Relation
from protoact.nlp.tokenize import Token

RELATIONS_FILE = "relations.npz"
NONE = "none"
_MIN_PAIR_COUNT = 3
# at most this many entities between a head and its argument (99.6% of the training links)
_MAX_GAP = 7


def _bucket(n: int) -> str:
    return str(n) if n < 4 else "4+"


def pair_features(head: Entity, argument: Entity, between: Sequence[Entity], words_between: Sequence[str],
                  word_before_argument: str, nearest: bool) -> list[str]:
    pair = f"{head.type}>{argument.type}"
    side = "after" if argument.start > head.start else "before"
    actions_between = sum(e.type == "Action" for e in between)
    feats = [f"tp={pair}", f"tp_side={pair}|{side}", f"tp_gap={pair}|{side}|{_bucket(len(between))}",
             f"tp_act={pair}|{side}|{_bucket(actions_between)}", f"tp_near={pair}|{nearest}",
             f"hw={head.type}|{head.text.lower()}", f"aw={argument.type}|{argument.text.lower().split()[-1]}",
             f"pre={pair}|{word_before_argument}"]
    feats += [f"btw_type={pair}|{t}" for t in {e.type for e in between}]
    feats += [f"btw_word={side}|{w}" for w in set(words_between[:6])]
    if not words_between:
        feats.append(f"adjacent={pair}|{side}")
    return feats


def candidates(entities: Sequence[Entity], tokens: Sequence[Token], allowed: set[tuple[str, str]]):
    """(head index, argument index, features) of every candidate pair of one segment's entities."""
    starts = [t.start for t in tokens]
    lowers = [t.text.lower() for t in tokens]
    out = []
    for i, head in enumerate(entities):
        for j in range(max(0, i - _MAX_GAP - 1), min(len(entities), i + _MAX_GAP + 2)):
            argument = entities[j]
            if i == j or (head.type, argument.type) not in allowed:
                continue
            lo, hi = (i, j) if i < j else (j, i)
            between = entities[lo + 1:hi]
            a_end = bisect.bisect_left(starts, entities[lo].end)
            b_start = bisect.bisect_left(starts, entities[hi].start)
            words_between = lowers[a_end:b_start]
            arg_first = bisect.bisect_left(starts, argument.start)
            before = lowers[arg_first - 1] if arg_first > 0 else "<s>"
            nearest = not any(e.type == head.type for e in between)
            out.append((i, j, pair_features(head, argument, between, words_between, before, nearest)))
    return out


class RelationLinker:
    def __init__(self, path: Path):
        with np.load(path) as npz:
            names = npz["features"].tobytes().decode("utf-8").split("\n")
            self.classes = npz["classes"].tobytes().decode("utf-8").split("\n")
            self.weights = npz["weights"].astype(np.float32)
            self.bias = npz["bias"].astype(np.float32)
            pairs = npz["pairs"].tobytes().decode("utf-8").split("\n")
        self.index = {n: i for i, n in enumerate(names)}
        self.allowed = {tuple(p.split(">", 1)) for p in pairs}
        self._none = self.classes.index(NONE) if NONE in self.classes else -1

    def link(self, entities: Sequence[Entity], tokens: Sequence[Token]) -> list[Relation]:
        found = candidates(entities, tokens, self.allowed)
        if not found:
            return []
        ids, starts = [], []
        index = self.index
        for _, _, feats in found:
            starts.append(len(ids))
            ids.append(len(self.weights) - 1)  # the all-zero row
            ids += [k for k in map(index.get, feats) if k is not None]
        scores = np.add.reduceat(self.weights[ids], starts) + self.bias
        best = scores.argmax(axis=1)
        margin = scores[np.arange(len(found)), best] - (scores[:, self._none] if self._none >= 0 else 0)
        # an argument takes at most one link from an action (a role or setting) and one from another
        # entity (its measure, modifier link, part-of...)
        chosen: dict[tuple[int, bool], tuple[float, int, int]] = {}
        for (i, j, _), label, m in zip(found, best.tolist(), margin.tolist(), strict=True):
            key = (j, entities[i].type == "Action")
            if label != self._none and (key not in chosen or m > chosen[key][0]):
                chosen[key] = (m, i, label)
        return [Relation(self.classes[label], entities[i], entities[j])
                for (j, _), (_, i, label) in sorted(chosen.items())]


def train_linker(examples: Sequence[tuple[Sequence[Entity], Sequence[Token], Sequence[Relation]]], out: Path,
                 *, seed: int = 0) -> None:
    """From (entities, tokens, gold relations) of segments; writes `relations.npz`."""
    from sklearn.feature_extraction import DictVectorizer
    from sklearn.linear_model import SGDClassifier

    pair_counts: Counter = Counter()
    for _, _, relations in examples:
        pair_counts.update((r.head.type, r.argument.type) for r in relations)
    allowed = {p for p, n in pair_counts.items() if n >= _MIN_PAIR_COUNT}
    rows, labels = [], []
    for entities, tokens, relations in examples:
        gold = {(r.head, r.argument): r.type for r in relations}
        for i, j, feats in candidates(entities, tokens, allowed):
            rows.append(dict.fromkeys(feats, 1))
            labels.append(gold.get((entities[i], entities[j]), NONE))
    vectorizer = DictVectorizer()
    x = vectorizer.fit_transform(rows).tocsr()
    # scikit-learn's SGD takes 32-bit sparse indices only
    x.indices, x.indptr = x.indices.astype(np.int32), x.indptr.astype(np.int32)
    model = SGDClassifier(loss="log_loss", alpha=2e-6, max_iter=50, tol=1e-4, random_state=seed)
    model.fit(x, labels)
    coef, intercept = model.coef_, model.intercept_
    if len(model.classes_) == 2:  # one weight vector for the second class against the first
        coef, intercept = np.vstack([np.zeros_like(coef), coef]), np.concatenate([[0.0], intercept])
    weights = coef.T.astype(np.float32)  # (features, classes)
    keep = np.abs(weights).max(axis=1) > 1e-3
    names = [n for n, k in zip(vectorizer.get_feature_names_out(), keep, strict=True) if k]
    weights = np.vstack([weights[keep], np.zeros((1, weights.shape[1]), dtype=np.float32)])

    def packed(items) -> np.ndarray:
        return np.frombuffer("\n".join(items).encode("utf-8"), dtype=np.uint8)

    np.savez_compressed(out, features=packed(names), classes=packed(list(model.classes_)),
                        weights=weights.astype(np.float16), bias=intercept.astype(np.float32),
                        pairs=packed(sorted(f"{h}>{a}" for h, a in allowed)))
