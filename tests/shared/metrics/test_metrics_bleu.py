"""Sentence BLEU edge cases with hand-computed values."""

from __future__ import annotations

import math

import pytest
from protoact.metrics import sentence_bleu, sentence_bleu_tokens


def test_identical_single_token():
    assert sentence_bleu("20mL", "20mL") == 1.0


def test_identical_multi_token():
    assert sentence_bleu("culture dish", "culture dish") == 1.0


def test_single_token_hypothesis_is_unigram_only_with_brevity_penalty():
    # p1 = 1/1, c = 1, r = 2 -> BP = exp(1 - 2/1)
    assert sentence_bleu("culture dish", "dish") == pytest.approx(math.exp(-1), abs=1e-15)


def test_single_token_reference_is_unigram_only():
    # p1 = 1/2 (only "dish" matches), c = 2 > r = 1 -> BP = 1; no bigram term
    assert sentence_bleu("dish", "culture dish") == pytest.approx(0.5, abs=1e-15)


@pytest.mark.parametrize(("ref", "hyp"), [("", "dish"), ("dish", ""), ("", ""), ("  ", "a b")])
def test_empty_side_scores_zero(ref, hyp):
    assert sentence_bleu(ref, hyp) == 0.0


def test_no_unigram_match_scores_zero():
    assert sentence_bleu("culture dish", "centrifuge tube") == 0.0


def test_case_sensitive():
    assert sentence_bleu("PBS", "pbs") == 0.0


def test_zero_bigram_matches_smoothed_to_point_one():
    # p1 = 2/2, bigram ("dish","culture") unmatched -> p2 = 0.1/1; BP = 1
    assert sentence_bleu("culture dish", "dish culture") == pytest.approx(math.sqrt(0.1), abs=1e-15)


def test_clipping_and_smoothing_denominator():
    # hyp "a a a": p1 = min(3, 1)/3, bigrams (a,a) x2 unmatched -> p2 = 0.1/2; c = 3 > r = 2
    assert sentence_bleu_tokens(["a", "b"], ["a", "a", "a"]) == pytest.approx(
        math.sqrt(1 / 3 * 0.05), abs=1e-15
    )


def test_brevity_penalty_short_hypothesis():
    # p1 = 2/2, p2 = 1/1, c = 2, r = 4 -> BP = exp(1 - 4/2)
    assert sentence_bleu("a b c d", "a b") == pytest.approx(math.exp(-1), abs=1e-15)


def test_no_penalty_for_long_hypothesis():
    # p1 = 2/3, p2 = 1/2, c = 3 > r = 2
    assert sentence_bleu("a b", "a b c") == pytest.approx(math.sqrt(2 / 3 * 1 / 2), abs=1e-15)


def test_tokenisation_applies():
    # "37°C" is three tokens, "37℃" one -> unigram only, no match
    assert sentence_bleu("37°C", "37℃") == 0.0
    # "1000r/min at 4℃" vs "1000r/min" -> unigram only, p1 = 1, BP = exp(1 - 3)
    assert sentence_bleu("1000r/min at 4℃", "1000r/min") == pytest.approx(math.exp(-2), abs=1e-15)


def test_non_string_values_are_stringified():
    assert sentence_bleu(2, "2") == 1.0
