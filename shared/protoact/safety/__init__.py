"""Safety of meaning: does a program item do what its sentence says, or could it destroy a sample?

    from protoact.safety import review

    review({"action": "discard_supernatant", "object": "15 mL tube"}, "Move the supernatant to a new tube.")
    # -> "the sentence keeps the supernatant ('move'); discarding it would lose it"

`review(body, sentence)` returns None when the item agrees with the sentence it was read from, or a
short reason (for a `not_understood` sentence record) when the item could destroy or misplace a
sample because the sentence says otherwise or leaves it open:

- discarding (`discard_supernatant`, `discard_medium`) when the sentence keeps that liquid
  ("collect", "save", "transfer ... to a new tube"), draws cells or a suspension up to move them,
  names an eluate / lysate / DNA as the liquid, discards the pellet or the cells instead, says not
  to discard, or discards only under a condition;
- putting into a device (incubator, centrifuge, any device) when the sentence takes the object out
  of it ("remove from", "out of", "was removed from"), and taking out when it only puts in;
- a source and destination (transfer, transfer_liquid, cell_seed, filter_cell_suspension,
  cell_storage) the wrong way round, or a destination (dispense, pick_and_place...) that the
  sentence names as the source;
- any item whose verb the sentence negates ("do not", "without", "avoid"), and any item of an
  optional or alternative sentence ("optionally", "alternatively", "if desired");
- drawing up a "liquid" whose name is a vessel or a solid ("clean 1.5 mL tube", "the lid"), is weighed out
  ("7.5 g of agar"), or holds an amount of its own ("either 2 or 0.5 mL of lysate").

The checker reads the sentence shallowly (`protoact.safety.reading`) with the cue tables of
`protoact.safety.lexicon`: general cues per role, not patterns of particular sentences. It does not
judge items the sentence says nothing about (conventions add those), so silence is not a flag.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from functools import lru_cache
from typing import Any

from protoact.quantities.lexicon import Kind
from protoact.quantities.reader import find_quantities
from protoact.safety import lexicon as lx
from protoact.safety.reading import Reading, accompanying, content_lemmas, coordinated, device_terms_in, read

__all__ = ["review"]


def review(body: Mapping[str, Any], sentence: str) -> str | None:
    """None when `body` agrees with `sentence`, else why it could destroy or misplace a sample."""
    action = body.get("action")
    if not isinstance(action, str) or not sentence or not sentence.strip():
        return None
    r = read(sentence)
    if r.option is not None:
        return f"the sentence is optional or an alternative ({r.option!r}); not a step to run as written"
    if (reason := _container_as_liquid(action, body)) is not None:
        return reason
    if action in lx.DESTRUCTIVE:
        return _discard(action, r)
    reason = _negation(action, r)
    if reason is None and action in lx.PUT_INTO:
        reason = _put_into(action, body, r)
    if reason is None and action in lx.TAKE_OUT:
        reason = _take_out(action, body, r)
    if reason is None and action in lx.DIRECTIONS:
        reason = _direction(action, body, r)
    if reason is None and action in lx.DESTINATIONS:
        reason = _destination(action, body, r)
    return reason


# --- a vessel read as a liquid ---------------------------------------------------------------------

_LIQUID_ROLES = {"aspirate": "object", "add_reagent_to_plate": "reagent", "cell_dilution": "diluent"}


def _container_as_liquid(action: str, body: Mapping[str, Any]) -> str | None:
    """"Place the column in a clean 1.5 mL tube" read as aspirating the tube: the liquid drawn up
    names a container, so the item would pipette from the wrong thing."""
    role = _LIQUID_ROLES.get(action)
    words = str(body.get(role) or "").lower().split() if role else []
    # the name's head noun is a vessel ("clean 1.5 mL tube"), not a liquid in one ("medium in the tube")
    if words and words[-1].rstrip("s") in lx.SOLIDS and not set(words) & {"in", "from", "of", "inside"}:
        return f"the liquid {_name(action)} would draw is a container or a solid ({body.get(role)!r}); not a liquid to pipette"
    if words and _weighed(str(body.get(role))):
        return f"the liquid {_name(action)} would draw is weighed out ({body.get(role)!r}); a solid, not a liquid to pipette"
    if words and _holds_an_amount(str(body.get(role))):
        return (f"the name of the liquid {_name(action)} would draw holds an amount ({body.get(role)!r}): which liquid, and "
                "how much of it, was not read apart")
    return None


def _holds_an_amount(name: str) -> bool:
    """The name states a volume of its own ("either 2 or 0.5 mL of lysate", "PBS 5 mL Trypsin 1 mL"),
    not a concentration ("100 mL/L serum") or a vessel's size ("1.5 mL tube")."""
    return any(q.kind is Kind.VOLUME and q.per is None and not q.attributive for q in find_quantities(name))


def _weighed(name: str) -> bool:
    """The name states a mass ("0.5 grams NaCl", "7.5 g of agar"), not a concentration ("100 µg/mL proteinase K"
    is a liquid). The reader may take a bare "g" after a number for g-force ("144.2g"), which no liquid's name
    states either, so a number with "g" counts too."""
    return _MASS.search(name.lower()) is not None or any(q.kind is Kind.MASS and q.per is None for q in find_quantities(name))


_MASS = re.compile(r"(?<![\w./-])\d+(?:\.\d+)?\s?(?:g|mg|µg|μg|ug|ng|kg)\b(?!\s?/)")


# --- discarding ----------------------------------------------------------------------------------

def _discard(action: str, r: Reading) -> str | None:
    liquid = lx.DISCARDS[action]
    if r.condition is not None:
        return f"the sentence discards only under a condition ({r.condition!r}); {_name(action)} cannot check it"
    discards = [e for e in r.liquid if e.kind in ("discard", "take_discard")]
    live = [e for e in discards if not e.negated]
    if discards and not live:
        return f"the sentence says not to discard ({_said(r, discards[0])}); {_name(action)} would"
    keeps = [e for e in r.liquid if e.kind in ("keep", "take_keep") and not e.negated and e.object is not None]
    things = r.things
    if r.spin_position is not None:
        # "move the suspension into a tube and centrifuge": the supernatant discarded after the spin is
        # a new one, so what was kept before it says nothing
        keeps = [e for e in keeps if e.position > r.spin_position]
        things = [t for t in things if t.position > r.spin_position]
    wasted = {e.object.text for e in live if e.object is not None and e.object.category == "waste"}
    for e in keeps:
        for thing in coordinated(r, e.object) + accompanying(r, e.position):
            if (thing.category in ("waste", "neutral", "sample_liquid") and thing.text not in wasted
                    and not wasted - {thing.text}):
                return (f"the sentence keeps {_the(thing.text)} ({e.verb!r}); {_name(action)} would "
                        f"send it to waste")
    if live and all(e.object is None and e.solid for e in live):
        return f"the sentence discards the {live[0].solid} ({live[0].verb!r}), not {liquid}"
    # An explicit "discard the <liquid>" is what the text orders, and a discard of a liquid does it; a
    # discard that takes up a sample (aspirate the cells) or names a solid sample (the pellet) is not.
    with_object = [e for e in live if e.object is not None
                   and not (e.kind == "discard" and e.object.category == "sample_liquid"
                            and action == "discard_medium")]
    if with_object and all(e.object.category in ("sample", "sample_liquid") for e in with_object):
        e = with_object[0]
        return (f"the sentence discards {_the(e.object.text)} ({e.verb!r}), not {liquid}; discarding a sample "
                f"needs a reviewer")
    if not live:
        drawn = [e for e in keeps if e.kind == "take_keep" and e.object.category in ("sample", "sample_liquid")]
        if drawn:
            e = drawn[0]
            return (f"the sentence takes up {_the(e.object.text)} to keep ({e.verb!r}), it does not discard "
                    f"{liquid}")
        kept = [t for t in things if t.category == "sample_liquid"
                and set(t.text.split()[-1:]) & {e if isinstance(e, str) else e[-1] for e in lx.PRODUCT_LIQUIDS}]
        if kept:
            return (f"the liquid of this sentence is {_the(kept[0].text)}, which is kept; {_name(action)} "
                    f"would discard it")
    return None


# --- devices -------------------------------------------------------------------------------------

def _device_events(action: str, body: Mapping[str, Any], r: Reading, table: Mapping[str, str | None]):
    name = table[action]
    if name is not None:
        return name, [e for e in r.devices if e.device == name]
    device = body.get("device")
    terms = content_lemmas(device) if isinstance(device, str) else []
    return (device or "the device"), device_terms_in(r, [t for t in terms if t.isalpha()])


def _put_into(action: str, body: Mapping[str, Any], r: Reading) -> str | None:
    name, events = _device_events(action, body, r, lx.PUT_INTO)
    out = [e for e in events if e.kind == "from" and not e.negated]
    if not out:
        return None
    if any(e.kind == "into" and not e.negated for e in events):
        return None  # "take it out of the incubator ... and return it to the incubator"
    first_out = min(e.position for e in out)
    run_verbs = {"incubator": {"incubate"}, "centrifuge": {"centrifuge", "spin"}}.get(name, set())
    if any(v in run_verbs and pos < first_out for v, pos in r.run_verbs):
        return None  # "spin, then take the tubes out of the centrifuge": in, then out
    return f"the sentence takes the object out of the {name}; {_name(action)} would put it in"


def _take_out(action: str, body: Mapping[str, Any], r: Reading) -> str | None:
    name, events = _device_events(action, body, r, lx.TAKE_OUT)
    into = [e for e in events if e.kind == "into" and not e.negated]
    if not into or any(e.kind == "from" and not e.negated for e in events):
        return None
    if not any(r.stays(e.position) for e in into):
        return None  # "place it in the thawing device": taking it out once done is implied
    if r.has_duration or any(pos > min(e.position for e in into) or v in ("centrifuge", "spin")
                             for v, pos in r.run_verbs):
        return None  # put back for a while: taking it out afterwards is implied
    return f"the sentence puts the object into the {name} and leaves it there; {_name(action)} would take it out"


# --- directions ----------------------------------------------------------------------------------

def _score(value: Any, phrases: list[list[str]]) -> int:
    """How much of `value` the best of `phrases` names (shared words, "new"/"fresh" counting double);
    a phrase that names half of the value or less counts as nothing ("culture dish" against "fresh
    culture medium")."""
    if not isinstance(value, str) or not phrases:
        return 0
    words = set(content_lemmas(value))
    total = sum(2 if w in lx.FRESH else 1 for w in words)
    best = max(sum(2 if w in lx.FRESH else 1 for w in words & set(p)) for p in phrases)
    return best if total and best / total > 0.5 else 0


def _direction(action: str, body: Mapping[str, Any], r: Reading) -> str | None:
    src_key, dst_key = lx.DIRECTIONS[action]
    src, dst = body.get(src_key), body.get(dst_key)
    src_from, src_to = _score(src, r.sources), _score(src, r.targets)
    dst_from, dst_to = _score(dst, r.sources), _score(dst, r.targets)
    if (src_to > src_from and src_to > dst_to) or (dst_from > dst_to and dst_from > src_from):
        return (f"the sentence moves the other way: {src_key} {src!r} and {dst_key} {dst!r} look swapped "
                f"(from {_phrase(r.sources)}, to {_phrase(r.targets)})")
    return None


def _destination(action: str, body: Mapping[str, Any], r: Reading) -> str | None:
    key = lx.DESTINATIONS[action]
    value = body.get(key)
    if any(e.kind in ("discard", "take_discard") and not e.negated for e in r.liquid) and not r.targets:
        # "empty X, then rinse": the "from X" is where the old liquid leaves, and the rinse goes back in
        return None
    if _score(value, r.sources) > _score(value, r.targets):
        return f"the sentence names {value!r} as where it comes from (from {_phrase(r.sources)}), not where it goes"
    return None


# --- negation ------------------------------------------------------------------------------------

@lru_cache(maxsize=None)
def _triggers_by_first(action: str) -> dict[str, tuple[tuple[str, ...], ...]]:
    """The trigger lemma sequences of an action, by their first lemma (a lookup instead of a scan)."""
    out: dict[str, list[tuple[str, ...]]] = {}
    for e in lx.TRIGGERS.get(action) or ():
        seq = e if isinstance(e, tuple) else (e,)
        out.setdefault(seq[0], []).append(seq)
    return {k: tuple(v) for k, v in out.items()}


def _negation(action: str, r: Reading) -> str | None:
    index = _triggers_by_first(action)
    if not index:
        return None
    lemmas = r.lemmas
    hits = [i for i, lemma in enumerate(lemmas) if lemma in index
            and any(len(e) == 1 or tuple(lemmas[i:i + len(e)]) == e for e in index[lemma])]
    if hits and all(r.negated(i) for i in hits):
        return f"the sentence says not to {r.words[hits[0]]!s}; {_name(action)} would"
    return None


# --- wording -------------------------------------------------------------------------------------

def _name(action: str) -> str:
    return action


def _the(text: str) -> str:
    return text if text.split()[0] in ("the", "a", "an") else f"the {text}"


def _said(r: Reading, e) -> str:
    return repr(" ".join(r.words[max(0, e.position - 2):e.position + 1]))


def _phrase(phrases: list[list[str]]) -> str:
    return " / ".join(" ".join(p) for p in phrases) or "-"
