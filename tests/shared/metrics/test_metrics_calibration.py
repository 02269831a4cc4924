"""The metrics reproduce ``calibration/osteoclast/expected_metrics.json`` and score GT against itself
perfectly."""

from __future__ import annotations

import json

import pytest
from protoact.metrics import SUMMARY_KEYS, score_program

MODELS = ["gpt-5.3", "qwen3-max", "qwen-max", "deepseek-v3.2", "deepseek-r1", "kimi-k2", "glm-4.5"]
INT_FIELDS = {"tp", "fp", "fn", "count", "distance", "gt_length"}


def test_expected_file_lists_the_seven_models(calibration_dir):
    expected = json.loads((calibration_dir / "expected_metrics.json").read_text(encoding="utf-8"))
    assert sorted(expected) == sorted(MODELS)


@pytest.mark.parametrize("model", MODELS)
def test_calibration_prediction_matches_expected(calibration_dir, model):
    expected = json.loads((calibration_dir / "expected_metrics.json").read_text(encoding="utf-8"))[model]
    gt = json.loads((calibration_dir / "gt_osteoclast.json").read_text(encoding="utf-8"))
    pred = json.loads((calibration_dir / f"{model}_pred_osteoclast.json").read_text(encoding="utf-8"))

    got = score_program(gt, pred, scibert=False).to_dict()

    checked = 0
    for metric, fields in expected.items():
        assert metric in got, metric
        for field, value in fields.items():
            actual = got[metric][field]
            if field in INT_FIELDS:
                assert isinstance(actual, int), (metric, field, actual)
                assert actual == value, (model, metric, field, actual, value)
            else:
                assert actual == pytest.approx(value, abs=1e-9, rel=0), (model, metric, field, actual, value)
            checked += 1
    assert checked == 4 * 6 + 2 * 3 + 3  # every field of every metric was compared


def test_every_ground_truth_scores_perfectly_against_itself(biop2e_programs):
    assert len(biop2e_programs) == 18
    for slug, program in biop2e_programs.items():
        score = score_program(program, program, scibert=False)
        summary = score.summary()
        assert set(summary) == set(SUMMARY_KEYS)
        for key in (
            "action_f1",
            "monitor_f1",
            "action_param_f1",
            "monitor_param_f1",
            "action_bleu",
            "monitor_bleu",
        ):
            assert summary[key] == pytest.approx(1.0, abs=1e-12), (slug, key, summary[key])
        assert summary["ldn"] == 0.0, slug
        assert score.action_param_bleu.count > 0 and score.monitor_param_bleu.count > 0, slug
        assert score.action_primitive.fp == score.action_primitive.fn == 0, slug
        assert summary["action_scibert"] is None and summary["monitor_scibert"] is None
