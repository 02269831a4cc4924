"""Tokeniser of the ProtoAct metrics (METRICS.md, section 3.4).

A token is a run of ASCII letters/digits, optionally joined by ``-`` or ``/`` to further runs and
optionally followed by ``%`` or ``℃``; any other non-space character is a token by itself. So
``20mL``, ``37℃``, ``1000r/min`` and ``DMEM/F12`` are one token each, while ``37°C`` is three.
"""

from __future__ import annotations

import re

TOKEN_PATTERN = r"[A-Za-z0-9]+(?:[-/][A-Za-z0-9]+)*(?:[%℃])?|[^\sA-Za-z0-9]"
TOKEN_RE = re.compile(TOKEN_PATTERN)


def tokenize(text: object) -> list[str]:
    """Return the tokens of ``text`` (non-strings are converted with ``str``; ``None`` gives [])."""
    if text is None:
        return []
    if not isinstance(text, str):
        text = str(text)
    return TOKEN_RE.findall(text)
