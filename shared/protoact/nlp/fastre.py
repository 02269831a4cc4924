"""`re` for the rules parser's hot modules: the same functions, answered faster, never differently.

`from protoact.nlp import fastre as re` in a module makes its `re.search(r"...", text)`, `re.match`,
`re.fullmatch`, `re.sub`, `re.subn`, `re.findall`, `re.finditer` and `re.split` calls go through one
bounded cache of compiled patterns (re's own cache lookup costs more per call, and re's cache of 512
entries overflows on the patterns built at run time), each wrapped by `protoact.nlp.guarded`: a text
without the literals every match needs is not scanned. The answers are those of `re` itself. Everything
else (`re.compile`, `re.escape`, flags, `re.Match`, `re.Pattern`) is `re`'s own.
"""

from __future__ import annotations

import re as _re
from functools import lru_cache
from re import *  # noqa: F403 - the rest of `re`, unchanged
from typing import Any

from protoact.nlp.guarded import Guarded, guarded

__all__ = list(_re.__all__)


@lru_cache(maxsize=4096)
def _pattern(pattern: str, flags: int) -> Guarded | _re.Pattern[str]:
    compiled = _re.compile(pattern, flags)
    if not isinstance(pattern, str):
        return compiled
    return guarded(compiled)


def _get(pattern: Any, flags: int) -> Any:
    if isinstance(pattern, _re.Pattern):
        if flags:
            raise ValueError("cannot process flags argument with a compiled pattern")
        return pattern
    return _pattern(pattern, int(flags))


def search(pattern: Any, string: str, flags: int = 0) -> _re.Match[str] | None:
    return _get(pattern, flags).search(string)


def match(pattern: Any, string: str, flags: int = 0) -> _re.Match[str] | None:
    return _get(pattern, flags).match(string)


def fullmatch(pattern: Any, string: str, flags: int = 0) -> _re.Match[str] | None:
    return _get(pattern, flags).fullmatch(string)


def sub(pattern: Any, repl: Any, string: str, count: int = 0, flags: int = 0) -> str:
    return _get(pattern, flags).sub(repl, string, count)


def subn(pattern: Any, repl: Any, string: str, count: int = 0, flags: int = 0) -> tuple[str, int]:
    return _get(pattern, flags).subn(repl, string, count)


def findall(pattern: Any, string: str, flags: int = 0) -> list[Any]:
    return _get(pattern, flags).findall(string)


def finditer(pattern: Any, string: str, flags: int = 0) -> Any:
    return _get(pattern, flags).finditer(string)


def split(pattern: Any, string: str, maxsplit: int = 0, flags: int = 0) -> list[Any]:
    return _get(pattern, flags).split(string, maxsplit)


def __getattr__(name: str) -> Any:  # anything `re` has and the star import left out
    return getattr(_re, name)
