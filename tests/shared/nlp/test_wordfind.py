"""wordfind answers as the `\\b`-bounded IGNORECASE pattern it stands for, on random texts."""

import random
import re

import pytest

from protoact.nlp.wordfind import find_name, find_word, iter_words

# letters of the words, their plural endings, word and non-word neighbours, and the four characters
# that `re` folds to an ASCII letter although str.lower() does not
ALPHABET = "tubesTUBES-_ 9.é\u0130\u0131\u017f\u212a"
WORDS = ["tube", "TUBE", "tub", "be", "s", "es", "t-b", "-tube", "tube-", "9", "é", "_t"]


def pattern(word: str, plural: bool, ends: bool) -> re.Pattern[str]:
    return re.compile(r"\b" + re.escape(word) + (r"(?:s|es)?" if plural else "") + (r"\b" if ends else ""), re.I)


def window(rng: random.Random, text: str) -> tuple[int, int]:
    """Half the time the whole text, else a random window of it."""
    if rng.random() < 0.5:
        return 0, len(text)
    pos = rng.randint(0, len(text))
    return pos, rng.randint(pos, len(text))


@pytest.mark.parametrize("seed", range(4))
def test_iter_words_equals_the_pattern_on_random_texts(seed):
    rng = random.Random(seed)
    for _ in range(3000):
        word = rng.choice(WORDS)
        # texts made of the word (in any case), plural endings, neighbours and the four folded letters
        text = "".join(rng.choice([word, word.upper(), word.title(), "s", "es", " ", " ", rng.choice(ALPHABET)])
                       for _ in range(rng.randint(0, 8)))
        plural, ends = rng.random() < 0.5, rng.random() < 0.7
        pos, endpos = window(rng, text)
        expected = [m.span() for m in pattern(word, plural, ends).finditer(text, pos, endpos)]
        assert list(iter_words(text, word, pos, endpos, plural=plural, ends=ends)) == expected, (text, word, pos, endpos)


def test_find_word_in_a_sentence():
    text = "Spin the Tubes, then the tubesheet; cap each tube."
    assert text[slice(*find_word(text, "tube", plural=True))] == "Tubes"
    assert find_word(text, "tube", 10, plural=True) == (text.index("tube."), text.index("tube.") + 4)
    assert find_word(text, "tube", 10, 34, plural=True) is None  # "tubesheet" is another word
    # the window's end is the text's end: "tubesheet" cut after "tubes" is the plural
    assert find_word(text, "tube", 10, 30, plural=True) == (25, 30)
    assert find_word(text, "tub", plural=False, ends=False) == (9, 12)  # a prefix, as r"\btub" finds it


def test_the_text_before_the_window_decides_the_boundary():
    # `\b` at pos sees the character before pos: "ntube" has no word boundary before "tube"
    assert find_word("ntube", "tube", 1) is None
    assert find_word("n tube", "tube", 2) == (2, 6)



NAME_WORDS = [("tube",), ("tube", "rack"), ("T", "-b"), ("-", "tube"), ("be", "s"), ("tube", "es", "e"), ("é", "t")]
NAME_ALPHABET = "tubesrackTUBE- \t_9é\u0130\u017f"


def name_pattern(words):
    return re.compile(r"(?<![\w-])" + r"[\s-]+".join(re.escape(w) for w in words) + r"(?:s|es)?(?![\w-])", re.I)


@pytest.mark.parametrize("seed", range(4))
def test_find_name_equals_the_pattern_on_random_texts(seed):
    rng = random.Random(100 + seed)
    for _ in range(3000):
        words = rng.choice(NAME_WORDS)
        # texts built from the name's own words and separators, so that most of them nearly match
        # texts that write the name (words in any case, separators, endings) among other characters
        pieces = []
        for _ in range(rng.randint(0, 3)):
            pieces += [rng.choice([w, w.upper(), w.title()]) + rng.choice([" ", "-", " - ", "\t", "", "s "]) for w in words]
            pieces += [rng.choice(["s", "es", "", rng.choice(NAME_ALPHABET)]) for _ in range(rng.randint(0, 2))]
        text = "".join(pieces)
        pos, endpos = window(rng, text)
        m = name_pattern(words).search(text, pos, endpos)
        assert find_name(text, words, pos, endpos) == (m.span() if m else None), (text, words, pos, endpos)


def test_find_name_across_hyphens_and_line_breaks():
    text = "Keep on ice. Place the Tube-\nRacks on the bench."
    assert text[slice(*find_name(text, ["tube", "rack"]))] == "Tube-\nRacks"
    assert find_name("the tube racking", ["tube", "rack"]) is None
