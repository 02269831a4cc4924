from __future__ import annotations

import pytest
from protoact.metrics import levenshtein, multiset_prf, normalized_levenshtein


def test_multiset_counts_with_repeated_labels():
    prf = multiset_prf(["a", "a", "a", "b"], ["a", "b", "b", "c"])
    # a: tp 1, fn 2; b: tp 1, fp 1; c: fp 1
    assert (prf.tp, prf.fp, prf.fn) == (2, 2, 2)
    assert prf.precision == 0.5 and prf.recall == 0.5 and prf.f1 == 0.5


def test_multiset_asymmetric():
    prf = multiset_prf(["x", "x"], ["x"])
    assert (prf.tp, prf.fp, prf.fn) == (1, 0, 1)
    assert prf.precision == 1.0 and prf.recall == 0.5
    assert prf.f1 == pytest.approx(2 / 3)


def test_multiset_zero_denominators():
    prf = multiset_prf([], [])
    assert (prf.tp, prf.fp, prf.fn) == (0, 0, 0)
    assert prf.precision == prf.recall == prf.f1 == 0.0
    prf = multiset_prf(["a"], ["b"])
    assert prf.f1 == 0.0
    assert prf.to_dict() == {"tp": 0, "fp": 1, "fn": 1, "precision": 0.0, "recall": 0.0, "f1": 0.0}


def test_levenshtein():
    assert levenshtein("kitten", "sitting") == 3
    assert levenshtein([], ["a", "b"]) == 2
    assert levenshtein(["a", "b", "c"], ["a", "c"]) == 1
    assert levenshtein(["aspirate", "dispense"], ["dispense", "aspirate"]) == 2
    assert levenshtein(["a"], ["a"]) == 0


def test_normalized_levenshtein_divides_by_gt_and_can_exceed_one():
    score = normalized_levenshtein(["a"], ["b", "c", "d"])
    assert (score.distance, score.gt_length, score.normalized) == (3, 1, 3.0)
    assert normalized_levenshtein(["a", "b", "c", "d"], ["a", "b"]).normalized == 0.5
    assert normalized_levenshtein([], []).normalized == 0.0
