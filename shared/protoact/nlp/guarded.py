"""A compiled pattern that skips texts it cannot match, without changing any result.

Most rewriting patterns of the rules parser match in few texts, yet `pattern.sub(repl, text)` scans every
text in full (a pattern opening with `\\b` or a lookbehind gets no fast literal search from `re`). Every
match of a pattern contains certain literal characters (the "/" of "w/o", the "->" of an arrow); a text
without any of them has no match, and `str.__contains__` says so far faster than the regex engine.

`guarded(pattern)` works those literals out from the pattern itself (its parse tree, so they follow any
change to the pattern) and wraps it: `sub`, `subn`, and `search`, `finditer`, `findall` over a whole
text answer "no match" at once for a text lacking them, and ask the pattern otherwise (`match`,
`fullmatch` and scans of a window always ask it). Under IGNORECASE a literal is looked up in
`text.lower()` and never holds "i" or "s" (Python's `re` also matches them to the dotless i and the long
s, which `str.lower` leaves alone). A pattern with no usable literal, or needing one of more than
MAX_LITERALS, is asked every time. The guard is a necessary condition only: every answer is the pattern's.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from typing import Any

try:  # Python 3.11+
    from re import _constants as _c  # type: ignore[attr-defined]
    from re import _parser as _p  # type: ignore[attr-defined]
except ImportError:  # pragma: no cover - older Pythons
    import sre_constants as _c  # type: ignore[no-redef]
    import sre_parse as _p  # type: ignore[no-redef]

# letters that IGNORECASE matches to a character whose str.lower() is not that letter
_UNSAFE_FOLDED = frozenset("is")
_Need = tuple[tuple[str, bool], ...]  # any of these (literal, folded) must occur in a matching text


def _needs(items: Any, folded: bool) -> _Need | None:
    """What every match of the parsed sequence `items` must contain (None: nothing known)."""
    best: _Need | None = None
    run: list[str] = []

    def close() -> None:
        nonlocal best, run
        if run:
            need = (("".join(run), folded),)
            if best is None or _strength(need) > _strength(best):
                best = need
        run = []

    def consider(need: _Need | None) -> None:
        nonlocal best
        if need is not None and (best is None or _strength(need) > _strength(best)):
            best = need

    for op, av in items:
        if op is _c.LITERAL:
            ch = chr(av)
            if folded and (ch.lower() in _UNSAFE_FOLDED or not ch.isascii()):
                close()
                continue
            run.append(ch.lower() if folded else ch)
            continue
        close()
        if op is _c.SUBPATTERN:
            _group, add, remove, sub = av
            inner = (folded or bool(add & re.IGNORECASE)) and not bool(remove & re.IGNORECASE)
            consider(_needs(sub, inner))
        elif op is _c.BRANCH:
            alternatives = [_needs(b, folded) for b in av[1]]
            if all(a is not None for a in alternatives):
                consider(tuple(x for a in alternatives for x in a))  # type: ignore[union-attr]
        elif op in (_c.MAX_REPEAT, _c.MIN_REPEAT, getattr(_c, "POSSESSIVE_REPEAT", None)):
            low, _high, sub = av
            if low >= 1:
                consider(_needs(sub, folded))
        # anything else (a class, an assertion, a back reference) requires no literal that is known here
    close()
    return best


def _strength(need: _Need) -> int:
    """A need of one long literal skips more texts than one of many short ones."""
    return min(len(lit) for lit, _f in need) * 10 - len(need)


def needed_literals(pattern: re.Pattern[str]) -> _Need | None:
    """Literals one of which every match of `pattern` contains, with whether each is looked up folded."""
    if not isinstance(pattern.pattern, str):
        return None
    try:
        parsed = _p.parse(pattern.pattern, pattern.flags & ~re.UNICODE)
    except Exception:  # noqa: BLE001 - an unusual pattern is simply not guarded
        return None
    return _needs(parsed, bool(pattern.flags & re.IGNORECASE))


# more literals than this and the test costs about what the scan it would spare costs: no guard
MAX_LITERALS = 3


class Guarded:
    """A compiled pattern behind a test for its literals (see the module docstring)."""

    __slots__ = ("pattern", "_plain", "_folded", "guards")

    def __init__(self, pattern: re.Pattern[str]) -> None:
        self.pattern = pattern
        need = needed_literals(pattern)
        if need is None or len(need) > MAX_LITERALS:
            need = ()
        self._plain = tuple(lit for lit, folded in need if not folded)  # looked up in the text
        self._folded = tuple(lit for lit, folded in need if folded)  # looked up in text.lower()
        self.guards = bool(need)

    def may_match(self, text: str) -> bool:
        if not (self._plain or self._folded):
            return True
        for lit in self._plain:
            if lit in text:
                return True
        if self._folded:
            low = text.lower()
            for lit in self._folded:
                if lit in low:
                    return True
        return False

    def sub(self, repl: str | Callable[[re.Match[str]], str], text: str, count: int = 0) -> str:
        return self.pattern.sub(repl, text, count) if self.may_match(text) else text

    def subn(self, repl: str | Callable[[re.Match[str]], str], text: str, count: int = 0) -> tuple[str, int]:
        return self.pattern.subn(repl, text, count) if self.may_match(text) else (text, 0)

    # A scan of a window (pos, endpos) of a long text, and an anchored match, cost less than the test of
    # the whole text for the literals: those are asked of the pattern directly.

    def search(self, text: str, *args: int) -> re.Match[str] | None:
        return self.pattern.search(text, *args) if args or self.may_match(text) else None

    def match(self, text: str, *args: int) -> re.Match[str] | None:
        return self.pattern.match(text, *args)

    def fullmatch(self, text: str, *args: int) -> re.Match[str] | None:
        return self.pattern.fullmatch(text, *args)

    def finditer(self, text: str, *args: int) -> Iterator[re.Match[str]]:
        return self.pattern.finditer(text, *args) if args or self.may_match(text) else iter(())

    def findall(self, text: str, *args: int) -> list[Any]:
        return self.pattern.findall(text, *args) if args or self.may_match(text) else []

    def __getattr__(self, name: str) -> Any:  # split, groupindex, flags, ...: the pattern's own
        return getattr(self.pattern, name)

    def __repr__(self) -> str:
        return f"guarded({self.pattern!r})"


def guarded(pattern: re.Pattern[str]) -> Guarded | re.Pattern[str]:
    """`pattern` behind the test for its literals; `pattern` itself when it has none to test for."""
    wrapped = Guarded(pattern)
    return wrapped if wrapped.guards else pattern
