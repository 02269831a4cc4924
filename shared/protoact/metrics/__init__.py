"""Evaluation metrics of the ProtoAct paper (see ``../shared/METRICS.md``).

Importing this package does not import torch or transformers; SciBERTScore loads them lazily.
"""

from protoact.metrics.bleu import sentence_bleu, sentence_bleu_tokens
from protoact.metrics.core import SUMMARY_KEYS, BleuScore, ProtocolScore, aggregate, score_program
from protoact.metrics.counts import PRF, LevenshteinScore, levenshtein, multiset_prf, normalized_levenshtein
from protoact.metrics.flatten import flatten
from protoact.metrics.pairing import pair_actions, pair_monitors, value_pairs
from protoact.metrics.scibert import SciBertResult, SciBertScorer
from protoact.metrics.tokenize import TOKEN_PATTERN, tokenize

__all__ = [
    "PRF",
    "SUMMARY_KEYS",
    "TOKEN_PATTERN",
    "BleuScore",
    "LevenshteinScore",
    "ProtocolScore",
    "SciBertResult",
    "SciBertScorer",
    "aggregate",
    "flatten",
    "levenshtein",
    "multiset_prf",
    "normalized_levenshtein",
    "pair_actions",
    "pair_monitors",
    "score_program",
    "sentence_bleu",
    "sentence_bleu_tokens",
    "tokenize",
    "value_pairs",
]
