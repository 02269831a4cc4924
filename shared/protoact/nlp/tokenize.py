"""Tokens and segments for the tagger, for any layout of protocol text.

Tokens are finer than words: numbers, letters and each other symbol are separate tokens, so that
entity boundaries inside a written chunk ("14,000xg", "~5min", "1-2mL", "37°C") fall between
tokens. A number keeps its inner thousands separators and decimal points ("14,000", "0,5", "1.2").
`segments` cuts a text into the units the tagger reads one at a time: lines, then sentences inside a
long line, then table cells, so that one step per line (WLP), numbered paragraphs, prose, bullets and
tables all reach the model as step-sized pieces.
"""

from __future__ import annotations

import re
from typing import NamedTuple

# one token: a number with inner separators, a run of letters (with inner apostrophes, as in 5'),
# or any single other visible character
_TOKEN = re.compile(
    r"\d+(?:[.,]\d+)*"
    r"|(?<=\d)[xX×](?=[^\W\d_]{2})"  # the "x" of "1xPBS", "10XTE"
    r"|[A-Z]?[a-z]{4,}(?=[A-Z])"  # a word glued to a capitalised one ("addingM9")
    r"|[^\W\d_]+"
    r"|\S",
)
# a sentence ends at . ! ? followed by space and an upper-case letter, digit or opening bracket;
# a short abbreviation before the full stop ("approx.", "e.g.", "Fig.") does not end one
_SENTENCE_END = re.compile(r"(?<=[.!?])\s+(?=[A-Z0-9(\[])")
_ABBREVIATION = re.compile(r"\b(?:approx|appr|e\.g|i\.e|vs|ca|cf|fig|figs|no|cat|ref|resp|vol|dr|mr|prof)\.$", re.I)
# a list marker is not a sentence ("1. Wash...", "a. Rinse...", "iv. Spin...")
_LIST_MARKER = re.compile(r"\s*(?:\d{1,3}|[A-Za-z]|[ivxIVX]{1,4})\.")
_CELL_SEPARATOR = re.compile(r"\t+|\s*\|\s*")


class Token(NamedTuple):
    start: int
    end: int
    text: str


def tokenize(text: str, start: int = 0, end: int | None = None) -> list[Token]:
    """Tokens of `text[start:end]`, with offsets into `text`."""
    return [Token(m.start(), m.end(), m.group()) for m in _TOKEN.finditer(text, start, len(text) if end is None else end)]


def segments(text: str) -> list[tuple[int, int]]:
    """(start, end) of every non-blank line, sentence or table cell of `text`."""
    out: list[tuple[int, int]] = []
    pos = 0
    for line in text.splitlines(keepends=True):
        line_start, line_end = pos, pos + len(line.rstrip("\r\n"))
        pos += len(line)
        for cell_start, cell_end in _split(text, line_start, line_end, _CELL_SEPARATOR):
            sentence_start = cell_start
            for m in _SENTENCE_END.finditer(text, cell_start, cell_end):
                if (_ABBREVIATION.search(text, max(sentence_start, m.start() - 8), m.start())
                        or _LIST_MARKER.fullmatch(text, sentence_start, m.start())):
                    continue
                out.append((sentence_start, m.start()))
                sentence_start = m.end()
            out.append((sentence_start, cell_end))
    return [(s, e) for s, e in (_strip(text, s, e) for s, e in out) if e > s]


def _split(text: str, start: int, end: int, separator: re.Pattern[str]) -> list[tuple[int, int]]:
    pieces, piece_start = [], start
    for m in separator.finditer(text, start, end):
        pieces.append((piece_start, m.start()))
        piece_start = m.end()
    pieces.append((piece_start, end))
    return pieces


def _strip(text: str, start: int, end: int) -> tuple[int, int]:
    while start < end and text[start].isspace():
        start += 1
    while end > start and text[end - 1].isspace():
        end -= 1
    return start, end
