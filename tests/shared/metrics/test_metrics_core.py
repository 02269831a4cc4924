"""score_program / aggregate: shape, robustness, empty predictions, no torch on the import path."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest
from protoact.metrics import SUMMARY_KEYS, aggregate, score_program

GT = {
    "stages": [
        {
            "monitor": [{"type": "resource_ready", "prepare": "PBS, culture dish"}],
            "subtasks": [
                {"action": "aspirate", "object": "PBS", "amount": "2mL"},
                {"action": "dispense", "place": "culture dish", "amount": "2mL"},
                {"action": "shake", "object": "culture dish"},
            ],
        },
        {
            "monitor": [{"type": "wait_time", "time": "5min", "device": "incubator"}],
            "subtasks": [{"action": " repeat ", "back": "aspirate", "count": 2}],
        },
    ]
}


def test_perfect_score_and_shapes():
    score = score_program(GT, GT, scibert=False)
    d = score.to_dict()
    assert list(d) == [
        "action_primitive",
        "monitor_type",
        "action_param_key",
        "monitor_param_key",
        "action_param_bleu",
        "monitor_param_bleu",
        "action_levenshtein",
        "action_scibert",
        "monitor_scibert",
    ]
    assert d["action_primitive"] == {"tp": 4, "fp": 0, "fn": 0, "precision": 1.0, "recall": 1.0, "f1": 1.0}
    assert d["action_param_key"]["tp"] == 7
    assert d["monitor_param_key"]["tp"] == 3
    assert d["action_param_bleu"] == {"sum": 7.0, "count": 7, "mean": 1.0}
    assert d["monitor_param_bleu"] == {"sum": 3.0, "count": 3, "mean": 1.0}
    assert d["action_levenshtein"] == {"distance": 0, "gt_length": 4, "normalized": 0.0}
    assert d["action_scibert"]["mean"] is None and "not requested" in d["action_scibert"]["reason"]
    json.dumps(d)  # plain JSON-serialisable
    summary = score.summary()
    assert tuple(summary) == SUMMARY_KEYS
    assert summary["ldn"] == 0.0 and summary["action_bleu"] == 1.0


@pytest.mark.parametrize("pred", [{"stages": []}, {}, None, {"stages": None}])
def test_empty_prediction_scores_zero(pred):
    score = score_program(GT, pred, scibert=False)
    s = score.summary()
    for key in (
        "action_f1",
        "monitor_f1",
        "action_param_f1",
        "monitor_param_f1",
        "action_bleu",
        "monitor_bleu",
    ):
        assert s[key] == 0.0, key
    assert s["ldn"] == 1.0
    assert score.action_param_bleu.count == 0 and score.monitor_param_bleu.count == 0
    assert score.action_primitive.fn == 4


def test_malformed_stages_and_items_are_tolerated():
    pred = {
        "stages": [
            {"subtasks": [{"action": "aspirate", "object": "PBS", "amount": "2mL"}, "junk", None]},
            {"monitor": [{"type": "resource_ready", "prepare": "PBS"}, 7]},
            "not a stage",
            {"monitor": "not a list", "subtasks": {"action": "shake"}},
        ]
    }
    score = score_program(GT, pred, scibert=False)
    assert (score.action_primitive.tp, score.action_primitive.fp, score.action_primitive.fn) == (1, 0, 3)
    assert (score.monitor_type.tp, score.monitor_type.fp, score.monitor_type.fn) == (1, 0, 1)
    assert score.action_param_bleu.count == 2 and score.action_param_bleu.sum == 2.0
    # "PBS, culture dish" (4 tokens) vs "PBS": unigram only, p1 = 1, BP = exp(1 - 4)
    assert score.monitor_param_bleu.sum == pytest.approx(math.exp(-3))
    assert score.action_levenshtein.distance == 3


def test_key_and_value_counts_on_a_partial_prediction():
    pred = {
        "stages": [
            {
                "monitor": [{"type": "wait_time", "time": "5 min"}],
                "subtasks": [
                    {"action": "dispense", "place": "culture dish", "amount": "2mL", "speed": "slow"},
                    {"action": "aspirate", "object": "PBS", "amount": "2mL"},
                    {"action": "repeat", "back": "aspirate", "count": "2"},
                ],
            }
        ]
    }
    score = score_program(GT, pred, scibert=False)
    assert (score.action_primitive.tp, score.action_primitive.fp, score.action_primitive.fn) == (3, 0, 1)
    assert (score.action_param_key.tp, score.action_param_key.fp, score.action_param_key.fn) == (6, 1, 1)
    assert (score.monitor_param_key.tp, score.monitor_param_key.fp, score.monitor_param_key.fn) == (1, 0, 2)
    # aspirate 2 + dispense 2 + repeat 2 (count 2 vs "2" -> same token) value pairs
    assert score.action_param_bleu.count == 6 and score.action_param_bleu.sum == 6.0
    # "5min" vs "5 min": one-token reference, unigram only, no match
    assert (score.monitor_param_bleu.sum, score.monitor_param_bleu.count) == (0.0, 1)
    # gt: aspirate dispense shake repeat ; pred: dispense aspirate repeat
    assert score.action_levenshtein.distance == 2
    assert score.summary()["ldn"] == 0.5


def test_aggregate_population_std_and_none_skipping():
    rows = {
        "p1": {"action_f1": 1.0, "ldn": 0.0, "action_scibert": None},
        "p2": {"action_f1": 0.0, "ldn": 0.5, "action_scibert": 0.9},
        "p3": {"action_f1": 0.5, "ldn": 1.0, "action_scibert": None},
    }
    agg = aggregate(rows)
    assert agg["action_f1"]["mean"] == 0.5
    assert agg["action_f1"]["std"] == pytest.approx(math.sqrt(1 / 6))  # ddof=0
    assert agg["action_f1"]["n"] == 3
    assert agg["action_scibert"] == {"mean": 0.9, "std": 0.0, "n": 1}
    assert agg["monitor_scibert"] == {"mean": None, "std": None, "n": 0}
    assert list(agg)[: len(SUMMARY_KEYS)] == list(SUMMARY_KEYS)


def test_aggregate_of_real_summaries():
    a = score_program(GT, GT, scibert=False).summary()
    b = score_program(GT, {"stages": []}, scibert=False).summary()
    agg = aggregate({"a": a, "b": b})
    assert agg["action_f1"] == {"mean": 0.5, "std": 0.5, "n": 2}
    assert agg["ldn"] == {"mean": 0.5, "std": 0.5, "n": 2}


def test_import_and_scoring_do_not_import_torch():
    code = (
        "import sys, json\n"
        "from protoact.metrics import score_program\n"
        f"g = json.loads({json.dumps(json.dumps(GT))})\n"
        "s = score_program(g, g)\n"
        "assert s.summary()['action_scibert'] is None, s.action_scibert\n"
        "print('torch' in sys.modules, 'transformers' in sys.modules)\n"
    )
    env = {k: v for k, v in __import__("os").environ.items() if k != "PROTOACT_SCIBERT_MODEL_PATH"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert out.stdout.split() == ["False", "False"]
