"""Find a word in a window of a text the way a `\\b`-bounded, case-insensitive pattern does, without one.

The provenance check looks up the words of every value name in its sentence: the words of a batch of
new protocols are new, and compiling a pattern per word (`re.compile(r"\\bcuvette(?:s|es)?\\b", re.I)`)
cost more than the rest of the lookup. `find_word` gives the same answer as that pattern's
`search(text, pos, endpos)` by `str.find` on the lowered window. It applies to ASCII words only, where
`re`'s case folding is `str.lower`, except for four letters (`re` also matches i to U+0130 and
U+0131, s to U+017F and k to U+212A): a window holding one of them, or a word that is not ASCII, is
asked of the pattern itself. `tests/shared/nlp/test_wordfind.py` compares the two on random texts.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from functools import lru_cache

# the characters IGNORECASE matches to an ASCII letter whose str.lower() is not that letter
_FOLDED_ELSEWHERE = ("\u0130", "\u0131", "\u017f", "\u212a")


def _is_word(ch: str) -> bool:
    return ch.isalnum() or ch == "_"  # `\w` of a str pattern, character for character


def _boundary(text: str, i: int, endpos: int) -> bool:
    """`\\b` at offset i of a search limited to text[:endpos] (it sees the text before pos)."""
    left = i > 0 and _is_word(text[i - 1])
    right = i < endpos and _is_word(text[i])
    return left != right


@lru_cache(maxsize=4096)
def _pattern(word: str, plural: bool, ends: bool) -> re.Pattern[str]:
    return re.compile(r"\b" + re.escape(word) + (r"(?:s|es)?" if plural else "") + (r"\b" if ends else ""), re.I)


def _fast(word: str, window: str) -> bool:
    return word.isascii() and (window.isascii() or not any(ch in window for ch in _FOLDED_ELSEWHERE))


def iter_words(text: str, word: str, pos: int = 0, endpos: int | None = None, *, plural: bool = False,
               ends: bool = True) -> Iterator[tuple[int, int]]:
    """The spans of `re.compile(r"\\b" + re.escape(word) + [r"(?:s|es)?" if plural] + [r"\\b" if ends],
    re.I).finditer(text, pos, endpos)`, in order."""
    endpos = len(text) if endpos is None else min(endpos, len(text))
    pos = max(0, pos)
    if not word:
        raise ValueError("an empty word")
    window = text[pos:endpos]
    if not _fast(word, window):
        yield from (m.span() for m in _pattern(word, plural, ends).finditer(text, pos, endpos))
        return
    low, wanted, n = window.lower(), word.lower(), len(word)
    k = low.find(wanted)
    while k >= 0:
        p = pos + k
        end = _end_at(text, low, pos, p + n, endpos, plural, _boundary if ends else None) if _boundary(text, p, endpos) else None
        if end is not None:
            yield (p, end)
            # finditer goes on after the match (a match is never empty: the word is not)
            k = low.find(wanted, end - pos)
        else:
            k = low.find(wanted, k + 1)


def _end_at(text: str, low: str, pos: int, e0: int, endpos: int, plural: bool,
            ends_here: Callable[[str, int, int], bool] | None) -> int | None:
    """Where the match that has its word at [.., e0) ends: the optional plural ending tried as `re` tries
    it ("s", then "es", then none), each kept only where `ends_here(text, end, endpos)` holds (when given)."""
    candidates = []
    if plural:
        if e0 < endpos and low[e0 - pos] == "s":
            candidates.append(e0 + 1)
        if e0 + 2 <= endpos and low[e0 - pos:e0 - pos + 2] == "es":
            candidates.append(e0 + 2)
    candidates.append(e0)
    return next((end for end in candidates if ends_here is None or ends_here(text, end, endpos)), None)


def find_word(text: str, word: str, pos: int = 0, endpos: int | None = None, *, plural: bool = False,
              ends: bool = True) -> tuple[int, int] | None:
    """The span of the first match of `iter_words`, or None."""
    return next(iter_words(text, word, pos, endpos, plural=plural, ends=ends), None)



@lru_cache(maxsize=4096)
def _name_pattern(words: tuple[str, ...]) -> re.Pattern[str]:
    return re.compile(r"(?<![\w-])" + r"[\s-]+".join(re.escape(w) for w in words) + r"(?:s|es)?(?![\w-])", re.I)


def _free_after(text: str, i: int, endpos: int) -> bool:
    """`(?![\\w-])` at offset i of a search limited to text[:endpos]."""
    return i >= endpos or not (_is_word(text[i]) or text[i] == "-")


def find_name(text: str, words: list[str] | tuple[str, ...], pos: int = 0,
              endpos: int | None = None) -> tuple[int, int] | None:
    """The span of the first match of `(?<![\\w-])W1[\\s-]+W2 ... Wn(?:s|es)?(?![\\w-])` (IGNORECASE) in
    text[pos:endpos]: a name written word for word, with spaces or hyphens between its words, the
    last one maybe plural. Same answer as that pattern's `search`, including its backtracking."""
    words = tuple(words)
    endpos = len(text) if endpos is None else min(endpos, len(text))
    pos = max(0, pos)
    if not words or not all(words):
        raise ValueError("a name needs words")
    window = text[pos:endpos]
    if not all(_fast(w, window) for w in words):
        m = _name_pattern(words).search(text, pos, endpos)
        return m.span() if m else None
    low = window.lower()
    wanted = [w.lower() for w in words]

    def at(k: int, i: int) -> int | None:
        """Where a match ends that has words[k:] from offset i on (words[k] starting at i)."""
        if not low.startswith(wanted[k], i - pos):
            return None
        e = i + len(wanted[k])
        if e > endpos:
            return None
        if k + 1 < len(wanted):
            run = e
            while run < endpos and (text[run].isspace() or text[run] == "-"):
                run += 1
            for nxt in range(run, e, -1):  # the separator is greedy, and gives back as `re` backtracks
                end = at(k + 1, nxt)
                if end is not None:
                    return end
            return None
        return _end_at(text, low, pos, e, endpos, True, _free_after)

    k = low.find(wanted[0])
    while k >= 0:
        p = pos + k
        if p == 0 or not (_is_word(text[p - 1]) or text[p - 1] == "-"):
            end = at(0, p)
            if end is not None:
                return (p, end)
        k = low.find(wanted[0], k + 1)
    return None

