"""protoact.nlp.guarded and protoact.nlp.fastre: the same answers as `re`, with texts lacking a needed literal skipped."""

from __future__ import annotations

import re

import pytest
from protoact.nlp import fastre
from protoact.nlp.guarded import Guarded, guarded, needed_literals

SENTENCES = [
    "Spin the tubes at 300 x g for 4 min, then pour off the liquid.",
    "Add 2 mL of buffer w/o calcium and mix up & down.",
    "Keep the plate at RT o/n; next day read at A450.",
    "ıncubate the ſample overnight",  # dotless i and long s: re's IGNORECASE matches them to i and s
    "Move it -> incubator, 37 °C / 5% CO2",
    "",
    "SPIN AGAIN AND DISCARD THE SUP",
]
PATTERNS = [
    re.compile(r"\bRT\b"),
    re.compile(r"\bo/n\b", re.I),
    re.compile(r"\bw/o(?=\s)"),
    re.compile(r"\bup\s*&\s*down\b", re.I),
    re.compile(r"\b(?:spin|centrifug\w*)\b", re.I),
    re.compile(r"\bincubat", re.I),
    re.compile(r"\bsample\b", re.I),
    re.compile(r"(°C|℃)\s*/\s*(?=\d)"),
    re.compile(r"\bdiscard(?:ed)?\s+the\s+sup\b", re.I),
    re.compile(r"\s*(?:->|→)\s*"),
    re.compile(r"\b(?P<verb>(?i:read|measure)\w*|at)\s+A\s?(?P<a>\d{3})"),
    re.compile(r"x?"),  # no literal a match must hold: never skipped
]


@pytest.mark.parametrize("pattern", PATTERNS, ids=lambda p: p.pattern)
def test_guarded_pattern_answers_as_the_pattern(pattern: re.Pattern[str]) -> None:
    g = guarded(pattern)  # the pattern itself where it has no literal to test for
    for text in SENTENCES:
        assert g.sub("#", text) == pattern.sub("#", text)
        assert [m.span() for m in g.finditer(text)] == [m.span() for m in pattern.finditer(text)]
        assert g.findall(text) == pattern.findall(text)
        assert bool(g.search(text)) == bool(pattern.search(text))
        assert bool(g.match(text)) == bool(pattern.match(text))
        assert g.split(text) == pattern.split(text)


def test_literals_come_from_the_pattern() -> None:
    assert needed_literals(re.compile(r"\bw/o(?=\s)")) == (("w/o", False),)
    assert needed_literals(re.compile(r"\btip\s+off\b", re.I)) == (("off", True),)
    # under IGNORECASE "i" and "s" never belong to a literal (re matches them to "ı" and "ſ")
    assert needed_literals(re.compile(r"\bspin\b", re.I)) == (("p", True),)
    assert needed_literals(re.compile(r"\d+\s*mL|\d+\s*µL")) == (("mL", False), ("µL", False))
    assert needed_literals(re.compile(r"(?:a|)b?")) is None


def test_a_text_without_the_literal_is_not_scanned() -> None:
    g = Guarded(re.compile(r"\bRT\b"))
    assert not g.may_match("room temperature")
    assert g.may_match("at RT")
    assert g.sub("room temperature", "at RT overnight") == "at room temperature overnight"


def test_dotless_i_and_long_s_still_match_under_ignorecase() -> None:
    for pattern in (re.compile(r"\bincubate\b", re.I), re.compile(r"\bsample\b", re.I)):
        assert pattern.search(SENTENCES[3]) is not None
        assert guarded(pattern).search(SENTENCES[3]) is not None


def test_fastre_functions_answer_as_re() -> None:
    for text in SENTENCES:
        assert fastre.sub(r"\bsup\b", "supernatant", text, flags=re.I) == re.sub(r"\bsup\b", "supernatant", text, flags=re.I)
        assert bool(fastre.search(r"\bspin\b", text, re.I)) == bool(re.search(r"\bspin\b", text, re.I))
        assert bool(fastre.match(r"spin", text, re.I)) == bool(re.match(r"spin", text, re.I))
        assert fastre.findall(r"\d+", text) == re.findall(r"\d+", text)
        assert fastre.split(r"[,;]\s*", text) == re.split(r"[,;]\s*", text)
        assert fastre.subn(r"\s+", " ", text) == re.subn(r"\s+", " ", text)
    compiled = re.compile(r"\bRT\b")
    assert fastre.search(compiled, "at RT") is not None
    assert fastre.escape("a.b") == re.escape("a.b") and fastre.I is re.I and fastre.compile is re.compile
