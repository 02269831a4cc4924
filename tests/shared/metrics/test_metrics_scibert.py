"""SciBERTScore pooling and cosine, on a tiny randomly initialised BERT saved to a temp folder.

The tiny model stands in for SciBERT only to test the scorer's mechanics (loading by local path,
mean pooling incl. [CLS]/[SEP], attention-mask-aware batching, cosine, caching); its numbers are
never reported as SciBERTScore.
"""

from __future__ import annotations

import math

import pytest
from protoact.metrics import SciBertScorer, score_program

torch = pytest.importorskip("torch")
transformers = pytest.importorskip("transformers")

WORDS = [
    "pbs",
    "culture",
    "dish",
    "medium",
    "centrifuge",
    "tube",
    "2ml",
    "5min",
    "37",
    "incubator",
    "shake",
    "aspirate",
    "cells",
    "the",
    "of",
]


@pytest.fixture(scope="module")
def tiny_bert(tmp_path_factory):
    path = tmp_path_factory.mktemp("tiny_bert")
    vocab = ["[PAD]", "[UNK]", "[CLS]", "[SEP]", "[MASK]", *WORDS, *"abcdefghijklmnopqrstuvwxyz0123456789"]
    (path / "vocab.txt").write_text("\n".join(vocab) + "\n", encoding="utf-8")
    tokenizer = transformers.BertTokenizerFast(vocab_file=str(path / "vocab.txt"), do_lower_case=True)
    torch.manual_seed(0)
    config = transformers.BertConfig(
        vocab_size=len(vocab),
        hidden_size=32,
        num_hidden_layers=2,
        num_attention_heads=2,
        intermediate_size=64,
        max_position_embeddings=64,
    )
    model = transformers.BertModel(config)
    model.save_pretrained(path)
    tokenizer.save_pretrained(path)
    return path


def _manual_embedding(path, text):
    tok = transformers.AutoTokenizer.from_pretrained(str(path))
    model = transformers.AutoModel.from_pretrained(str(path)).eval()
    enc = tok(text, return_tensors="pt")
    with torch.no_grad():
        hidden = model(**enc).last_hidden_state[0]
    return hidden.mean(dim=0).double()  # all tokens, [CLS] and [SEP] included


def test_identical_strings_have_cosine_one(tiny_bert):
    scorer = SciBertScorer(tiny_bert)
    assert scorer.similarity("culture dish", "culture dish") == pytest.approx(1.0, abs=1e-12)
    result = scorer.score([("PBS", "PBS"), ("centrifuge tube", "centrifuge tube")])
    assert result.available and result.count == 2
    assert result.mean == pytest.approx(1.0, abs=1e-12)


def test_mean_pooling_includes_special_tokens(tiny_bert):
    scorer = SciBertScorer(tiny_bert)
    (vec,) = scorer.encode(["culture dish medium"])
    assert torch.allclose(vec, _manual_embedding(tiny_bert, "culture dish medium"), atol=1e-6)


def test_padding_in_a_batch_does_not_change_an_embedding(tiny_bert):
    alone = SciBertScorer(tiny_bert).encode(["pbs"])[0]
    batched = SciBertScorer(tiny_bert, batch_size=8).encode(
        ["pbs", "the cells of the culture dish in the incubator"]
    )[0]
    assert torch.allclose(alone, batched, atol=1e-6)


def test_score_is_mean_cosine_and_cache_reused(tiny_bert):
    scorer = SciBertScorer(tiny_bert)
    pairs = [("pbs", "medium"), ("culture dish", "centrifuge tube"), ("pbs", "pbs")]
    result = scorer.score(pairs)
    a, b, c, d = (
        _manual_embedding(tiny_bert, t) for t in ("pbs", "medium", "culture dish", "centrifuge tube")
    )
    cos = torch.nn.functional.cosine_similarity
    expected = (float(cos(a, b, dim=0)) + float(cos(c, d, dim=0)) + 1.0) / 3
    assert result.mean == pytest.approx(expected, abs=1e-6)
    assert -1.0 <= result.mean <= 1.0 and not math.isclose(result.mean, 1.0)
    assert set(scorer._cache) == {"pbs", "medium", "culture dish", "centrifuge tube"}


def test_score_program_with_a_model_path(tiny_bert):
    gt = {
        "stages": [
            {
                "monitor": [{"type": "resource_ready", "prepare": "PBS"}],
                "subtasks": [{"action": "shake", "object": "culture dish"}],
            }
        ]
    }
    scorer = SciBertScorer(tiny_bert)
    score = score_program(gt, gt, scibert=scorer)
    assert score.summary()["action_scibert"] == pytest.approx(1.0, abs=1e-12)
    assert score.summary()["monitor_scibert"] == pytest.approx(1.0, abs=1e-12)
    by_path = score_program(gt, gt, scibert=str(tiny_bert))
    assert by_path.action_scibert.mean == pytest.approx(1.0, abs=1e-12)
    empty = score_program(gt, {"stages": []}, scibert=scorer)
    assert empty.action_scibert.mean == 0.0 and empty.action_scibert.count == 0


def test_unavailable_without_a_path(monkeypatch):
    monkeypatch.delenv("PROTOACT_SCIBERT_MODEL_PATH", raising=False)
    scorer = SciBertScorer(None, use_settings=False)
    result = scorer.score([("a", "a")])
    assert result.mean is None and not result.available
    assert "unavailable" in result.reason and "PROTOACT_SCIBERT_MODEL_PATH" in result.reason


def test_unavailable_with_a_missing_or_broken_folder(tmp_path):
    result = SciBertScorer(tmp_path / "nope").score([("a", "a")])
    assert result.mean is None and "not a folder" in result.reason
    (tmp_path / "broken").mkdir()
    result = SciBertScorer(tmp_path / "broken").score([("a", "a")])
    assert result.mean is None and "cannot load" in result.reason


def test_default_scorer_from_settings_is_unavailable_when_unset(monkeypatch):
    from protoact.config import get_settings

    if get_settings().scibert_model_path is not None:
        pytest.skip("PROTOACT_SCIBERT_MODEL_PATH is set in this environment")
    gt = {"stages": [{"subtasks": [{"action": "shake", "object": "dish"}]}]}
    s = score_program(gt, gt)
    assert s.action_scibert.mean is None and "PROTOACT_SCIBERT_MODEL_PATH" in s.action_scibert.reason
    assert s.to_dict()["action_scibert"]["count"] == 1
