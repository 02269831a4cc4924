"""Item pairing (METRICS.md 3.1)."""

from __future__ import annotations

import numpy as np
from protoact.metrics import pair_actions, pair_monitors, value_pairs
from protoact.metrics.pairing import jaccard, match_text, token_set
from scipy.optimize import linear_sum_assignment


def shake(obj):
    return {"action": "shake", "object": obj}


def test_match_text_uses_fixed_key_order_and_skips_missing():
    item = {"action": "transfer", "target": "T", "source": "S", "object": "O"}
    assert match_text(item, ("object", "source", "target")) == "O S T"
    assert match_text({"action": "transfer", "target": "T"}, ("object", "source", "target")) == "T"


def test_token_set_is_lower_cased_regex_tokens():
    assert token_set({"object": "DMEM/F12 Medium, PBS"}, ("object",)) == frozenset(
        {"dmem/f12", "medium", ",", "pbs"}
    )


def test_jaccard():
    assert jaccard(frozenset("ab"), frozenset("bc")) == 1 / 3
    assert jaccard(frozenset(), frozenset()) == 0.0


def test_hungarian_beats_document_order_for_frequent_names():
    gt = [
        {"action": "aspirate", "object": "PBS", "amount": "2mL"},
        {"action": "aspirate", "object": "medium", "amount": "5mL"},
    ]
    pred = [
        {"action": "aspirate", "object": "medium", "amount": "5mL"},
        {"action": "aspirate", "object": "PBS", "amount": "2mL"},
    ]
    pairs = pair_actions(gt, pred)
    assert [(g["object"], p["object"]) for g, p in pairs] == [("PBS", "PBS"), ("medium", "medium")]


def test_other_names_pair_in_document_order():
    gt = [{"action": "pick_and_place", "object": "A"}, {"action": "pick_and_place", "object": "B"}]
    pred = [
        {"action": "pick_and_place", "object": "B"},
        {"action": "pick_and_place", "object": "A"},
        {"action": "pick_and_place", "object": "C"},
    ]
    pairs = pair_actions(gt, pred)
    assert [(g["object"], p["object"]) for g, p in pairs] == [("A", "B"), ("B", "A")]


def test_names_are_stripped_and_groups_yield_min_count():
    gt = [
        {"action": " shake ", "object": "dish"},
        shake("tube"),
        {"action": "repeat", "back": "shake", "count": 2},
    ]
    pred = [shake("dish")]
    pairs = pair_actions(gt, pred)
    assert len(pairs) == 1
    assert pairs[0][0]["object"] == "dish"


def test_zero_similarity_pairs_still_count():
    pairs = pair_actions([shake("dish")], [shake("tube")])
    assert value_pairs(pairs, "action") == [("dish", "tube")]


def test_ties_follow_scipy_on_gt_rows_pred_columns():
    gt = [shake("dish a"), shake("dish b"), shake("dish c")]
    pred = [shake("dish x"), shake("dish")]
    keys = ("object",)
    cost = np.array([[1 - jaccard(token_set(g, keys), token_set(p, keys)) for p in pred] for g in gt])
    rows, cols = linear_sum_assignment(cost)
    expected = [(gt[r]["object"], pred[c]["object"]) for r, c in zip(rows, cols, strict=True)]
    got = [(g["object"], p["object"]) for g, p in pair_actions(gt, pred)]
    assert got == expected
    # every gt row ties; scipy keeps the first two rows in document order
    assert got == [("dish a", "dish x"), ("dish b", "dish")]


def test_all_zero_cost_ties_give_identity():
    gt = [shake("dish"), shake("dish")]
    pred = [{"action": "shake", "object": "dish", "n": "1"}, {"action": "shake", "object": "dish", "n": "2"}]
    assert [p["n"] for _, p in pair_actions(gt, pred)] == ["1", "2"]


def test_monitors_hungarian_by_type_and_unknown_types_in_order():
    gt = [
        {"type": "wait_time", "time": "5min", "device": "incubator"},
        {"type": "wait_time", "time": "30min", "device": "water bath"},
        {"type": "custom", "x": "1"},
        {"type": "custom", "x": "2"},
    ]
    pred = [
        {"type": "custom", "x": "2"},
        {"type": "wait_time", "time": "30min", "device": "water bath"},
        {"type": "wait_time", "time": "5min", "device": "incubator"},
        {"type": "custom", "x": "1"},
    ]
    pairs = [(g.get("time", g.get("x")), p.get("time", p.get("x"))) for g, p in pair_monitors(gt, pred)]
    assert pairs == [("5min", "5min"), ("30min", "30min"), ("1", "2"), ("2", "1")]


def test_value_pairs_only_keys_on_both_sides():
    pairs = [
        (
            {"action": "set_device", "device": "centrifuge", "speed": "1000r/min"},
            {"action": "set_device", "device": "centrifuge", "time": "5min"},
        )
    ]
    assert value_pairs(pairs, "action") == [("centrifuge", "centrifuge")]
