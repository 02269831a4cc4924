from __future__ import annotations

import pytest
from protoact.metrics import tokenize


@pytest.mark.parametrize("text", ["20mL", "37℃", "1000r/min", "DMEM/F12", "5%", "650g", "2-3"])
def test_one_token(text):
    assert tokenize(text) == [text]


def test_degree_c_is_three_tokens():
    assert tokenize("37°C") == ["37", "°", "C"]


def test_sentence_and_punctuation():
    assert tokenize("add 2mL PBS, then (gently) shake") == [
        "add",
        "2mL",
        "PBS",
        ",",
        "then",
        "(",
        "gently",
        ")",
        "shake",
    ]


def test_non_ascii_letters_are_single_character_tokens():
    assert tokenize("500μL") == ["500", "μ", "L"]


def test_trailing_separator_not_absorbed():
    assert tokenize("a/ b-") == ["a", "/", "b", "-"]


def test_empty_and_non_strings():
    assert tokenize("") == []
    assert tokenize("   ") == []
    assert tokenize(None) == []
    assert tokenize(3) == ["3"]
