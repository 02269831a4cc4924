"""Sentence BLEU of a predicted parameter value against the ground-truth value (METRICS.md, 3.3).

Equivalent to NLTK's ``sentence_bleu([ref], hyp, weights=(0.5, 0.5),
smoothing_function=SmoothingFunction(epsilon=0.1).method1)`` with weights ``(1.0,)`` when either
side has exactly one token, written out here so the project does not depend on NLTK:

* 0 when either side is empty or no unigram of the hypothesis matches the reference;
* modified (clipped) n-gram precision ``p_n = matches_n / max(1, hyp_ngrams_n)``;
* a zero bigram match count is replaced by ``0.1`` (method 1, epsilon 0.1);
* brevity penalty ``exp(1 - r/c)`` when ``c <= r`` (``c`` hypothesis length, ``r`` reference
  length), else 1;
* score ``BP * exp(sum_n w_n * log p_n)``. Case-sensitive.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence

from protoact.metrics.tokenize import tokenize

EPSILON = 0.1


def _ngrams(tokens: Sequence[str], n: int) -> Counter:
    return Counter(tuple(tokens[i : i + n]) for i in range(len(tokens) - n + 1))


def _modified_precision(reference: Sequence[str], hypothesis: Sequence[str], n: int) -> tuple[int, int]:
    hyp = _ngrams(hypothesis, n)
    ref = _ngrams(reference, n)
    matches = sum(min(count, ref[gram]) for gram, count in hyp.items())
    return matches, max(1, sum(hyp.values()))


def sentence_bleu_tokens(reference: Sequence[str], hypothesis: Sequence[str]) -> float:
    """BLEU of the token list ``hypothesis`` against the token list ``reference``."""
    r, c = len(reference), len(hypothesis)
    if r == 0 or c == 0:
        return 0.0
    order = 1 if (r == 1 or c == 1) else 2
    weight = 1.0 / order
    log_sum = 0.0
    for n in range(1, order + 1):
        matches, total = _modified_precision(reference, hypothesis, n)
        if matches == 0:
            if n == 1:
                return 0.0
            log_sum += weight * math.log(EPSILON / total)
        else:
            log_sum += weight * math.log(matches / total)
    bp = 1.0 if c > r else math.exp(1.0 - r / c)
    return bp * math.exp(log_sum)


def sentence_bleu(reference: object, hypothesis: object) -> float:
    """BLEU of the predicted value ``hypothesis`` against the ground-truth value ``reference``.

    Values are tokenised with :func:`protoact.metrics.tokenize.tokenize` (non-strings via ``str``).
    """
    return sentence_bleu_tokens(tokenize(reference), tokenize(hypothesis))
