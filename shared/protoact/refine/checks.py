"""A note's requirements as checks over the actions of a parse, each with the edits that would
make it hold.

A `Clause` is one thing a note requires ("the supernatant is discarded after the first
centrifugation", "the wash is add PBS / resuspend / centrifuge / discard, done three times").
`check(view)` says whether the parse meets it, with the evidence (the steps that show it);
`plan(view, draft)` gives the edits that would make it hold, or the reason it cannot be made to.
The engine runs `check` on the parse before editing (already satisfied?) and again after editing
(applied?), so an outcome is never claimed that the parse does not show.

Where a clause looks is given by a `Scope` (protocol steps, subtask numbers, quoted text) and an
`Anchor` ("before the first centrifugation", "after 48 h of culture", "at the end of the step").
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from protoact.refine import compose
from protoact.refine.compose import Act, View
from protoact.refine.draft import Draft
from protoact.refine.edits import AddMonitor, Edit, Insert, Remove, Repeat, Replace, SetValue, Split
from protoact.refine.edits import Move as MoveEdit
from protoact.refine.steps import find_step, paragraphs, protocol_steps, step_of_subtasks
from protoact.refine.wants import (
    QUANTITY_KEYS,
    BuildError,
    Context,
    Want,
    build_all,
    same_value,
    there_already,
)


class Unresolvable(Exception):
    """The note refers to something the protocol or the parse does not have (message: what)."""


@dataclass
class Env:
    """What clauses need besides the parse: the protocol text, the note's number, and a way to
    read which operations a piece of protocol text states (the note reader's own)."""

    protocol: str
    note: int | None
    step_labels: dict[int, str] = field(default_factory=dict)  # step id -> protocol step label
    stated: Callable[[str], list[Want]] | None = None


@dataclass
class Verdict:
    holds: bool
    evidence: list[int] = field(default_factory=list)  # step ids
    detail: str = ""


@dataclass
class Plan:
    edits: list[Edit] = field(default_factory=list)
    reason: str = ""  # why no edit can be made (when edits is empty)


# ---------------------------------------------------------------------------- where to look

@dataclass
class Scope:
    steps: list[str] = field(default_factory=list)  # protocol step labels
    subtasks: list[int] = field(default_factory=list)  # subtask numbers of the reviewed revision
    quote: str | None = None

    @property
    def empty(self) -> bool:
        return not (self.steps or self.subtasks or self.quote)

    def describe(self) -> str:
        parts = []
        if self.steps:
            parts.append("step " + ", ".join(self.steps))
        if self.subtasks:
            parts.append("subtask " + ", ".join(map(str, self.subtasks)))
        if self.quote:
            parts.append(f"“{self.quote}”")
        return " / ".join(parts) or "the whole parse"

    def step_ids(self, draft: Draft, view: View, env: Env) -> list[int] | None:
        """The steps in scope (None: the whole parse). Raises Unresolvable."""
        if self.empty:
            return None
        ids: list[int] | None = None
        if self.steps:
            psteps = protocol_steps(env.protocol)
            if not psteps:
                raise Unresolvable(f"the note refers to step {', '.join(self.steps)}, but the protocol has no numbered steps")
            for label in self.steps:
                if find_step(psteps, label) is None:
                    have = ", ".join(p.label for p in psteps)
                    raise Unresolvable(f"the protocol has no step {label} (its steps are {have})")
            labels = step_of_subtasks(draft, env.protocol, psteps)
            env.step_labels = labels
            ids = [s for s in view.step_order if labels.get(s) in self.steps]
            if not ids:
                # the estimate gave the step's subtasks to a neighbour: look at the neighbours
                order = [p.label for p in psteps]
                near = {order[k] for lb in self.steps for k in (order.index(lb) - 1, order.index(lb) + 1) if 0 <= k < len(order)}
                ids = [s for s in view.step_order if labels.get(s) in near]
            if not ids:
                raise Unresolvable(f"no subtask of the parse comes from step {', '.join(self.steps)}")
        if self.subtasks:
            found = []
            for n in self.subtasks:
                step = draft.by_origin(n)
                if step is None:
                    raise Unresolvable(f"the parse has no subtask {n} (it has {sum(1 for s in draft.steps() if s.origin_number)})")
                found.append(step.id)
            ids = found if ids is None else [i for i in ids if i in found] or found
        if self.quote:
            q = _plain(self.quote)
            hits = [s.id for s in draft.steps() if q in _plain(s.text)]
            if not hits:
                hits = _quote_in_protocol(self.quote, draft, view, env, ids)
            if not hits:
                raise Unresolvable(f"the quoted text “{self.quote}” is neither in the protocol nor in the parse")
            ids = hits if ids is None else [i for i in ids if i in hits] or hits
        return ids


def _plain(text: str) -> str:
    return re.sub(r"[^a-z0-9%]+", " ", text.lower()).strip()


_QUOTE_STOP = frozenset(["the", "a", "an", "and", "or", "of", "to", "in", "into", "on", "with", "them", "it", "its", "their", "this", "that", "be", "is", "are"])


def _find_quote(quote: str, protocol: str) -> int:
    """Where the quoted words stand in the protocol: as written, or (reviewers quote loosely) as the
    same content words in order within a short stretch; -1 when not found."""
    plain_protocol = protocol.lower()
    at = plain_protocol.find(quote.lower())
    if at >= 0:
        return at
    words = [w for w in re.findall(r"[a-z0-9%]+", quote.lower()) if w not in _QUOTE_STOP]
    if not words:
        return -1
    for m in re.finditer(re.escape(words[0]), plain_protocol):
        pos, ok = m.end(), True
        for w in words[1:]:
            nxt = plain_protocol.find(w, pos)
            if nxt < 0 or nxt - pos > 40:
                ok = False
                break
            pos = nxt + len(w)
        if ok:
            return m.start()
    return -1


def _quote_in_protocol(quote: str, draft: Draft, view: View, env: Env, scope_ids: list[int] | None) -> list[int]:
    """Steps made from the protocol text the quote names. Known exactly from source spans; otherwise
    the subtasks of that protocol step that share the quote's nouns (a quote may also paraphrase:
    "discard the aorta" for "remove the aorta", then the nouns in the scope are used)."""
    start = _find_quote(quote, env.protocol)
    if start >= 0:
        # every step made from that sentence (an operation's implicit steps share its source)
        hits = [s.id for s in draft.steps() if any(any(a <= start < b for a, b in it.source) for it in s.items or ())]
        if hits:
            return hits
        psteps = protocol_steps(env.protocol)
        hit = next((p for p in psteps if p.span[0] <= start < p.span[1]), None)
        if hit is not None:
            labels = step_of_subtasks(draft, env.protocol, psteps)
            scope_ids = [s for s in view.step_order if labels.get(s) == hit.label]
    if not scope_ids:
        return []
    nouns = [w for w in re.findall(r"[a-z0-9%-]+", quote.lower()) if w not in _QUOTE_STOP and len(w) > 2
             and not re.match(r"(?:discard|remove|add|collect|resuspend|transfer|place|put|wash|rinse|centrifuge|take|move)\w*$", w)]
    if not nouns:
        return []
    by_id = {s.id: s for s in draft.steps()}
    return [i for i in scope_ids if any(n in by_id[i].text.lower() for n in nouns)]


def _region(view: View, ids: list[int] | None) -> tuple[int, int]:
    """The index range [lo, hi) of the actions of the steps in scope (contiguous hull)."""
    if ids is None:
        return 0, len(view.acts)
    idx = [a.index for a in view.acts if a.step in ids]
    if not idx:
        order = view.step_order
        pos = [order.index(s) for s in ids if s in order]
        # steps with no action (a repeat line read as nothing): the place they stand
        after = [a.index for a in view.acts if order.index(a.step) > max(pos)] if pos else []
        at = after[0] if after else len(view.acts)
        return at, at
    return min(idx), max(idx) + 1


# ---------------------------------------------------------------------------- anchors

# How many actions beyond an estimated step boundary a check still looks at.
_SLACK = 3

# A composite operation named as an anchor: its principal action and the actions that belong to it.
RUNS = {
    "centrifuge": ("start_device", {"put_into_centrifuge", "set_centrifuge", "start_device", "take_out_centrifuge"}),
    "incubator": ("start_device", {"put_into_incubator", "set_incubator", "start_device"}),
}


@dataclass
class Anchor:
    side: str = "after"  # "before" | "after" | "start" | "end"
    want: Want | None = None  # the operation named
    ordinal: int = 1  # 1-based; -1 the last; 0 every occurrence
    wait: str | None = None  # "after 48 h of culture": the wait of that length
    run: str | None = None  # the operation is a device run ("centrifugation")
    then: Want | None = None  # an operation that must follow it ("the medium change": removal, then addition)
    subtask: int | None = None  # a subtask of the reviewed revision, by its number
    text: str = ""

    def describe(self) -> str:
        return self.text or self.side


@dataclass
class Spot:
    """A place in the parse: actions [lo, hi) are where the clause looks; new actions go at `index`."""

    index: int
    lo: int
    hi: int
    after_act: int | None = None  # insert after this action's step
    before_act: int | None = None  # insert before this action's step
    block: int | None = None  # insert at the start of this block
    ref: list[int] = field(default_factory=list)  # step ids of the anchor itself (evidence)


def _step_index_fallback(view: View, step_id: int) -> int:
    """The action index a step without actions stands at."""
    order = view.step_order
    k = order.index(step_id)
    later = [a.index for a in view.acts if order.index(a.step) > k]
    return later[0] if later else len(view.acts)


def _wait_blocks(view: View) -> list[int]:
    return [b for b, mons in enumerate(view.monitors) if any(m.get("type") == "wait_time" for m in mons)]


def _segment_end(view: View, index: int, segments: int = 1) -> int:
    """Index of the first action past `segments` wait boundaries after `index`."""
    waits = set(_wait_blocks(view))
    crossed = 0
    block_at = view.acts[index].block if index < len(view.acts) else len(view.monitors)
    for a in view.acts[index:]:
        if a.block != block_at:
            block_at = a.block
            if a.block in waits:
                crossed += 1
                if crossed >= segments:
                    return a.index
    return len(view.acts)


def _segment_start(view: View, index: int) -> int:
    """Index of the first action of the segment (since the last wait boundary) holding `index`."""
    waits = set(_wait_blocks(view))
    block = view.acts[index].block if index < len(view.acts) else (view.acts[-1].block if view.acts else 0)
    start_block = max((b for b in waits if b <= block), default=0)
    return view.first_index_of_block(start_block)


def _run_span(view: View, a: Act, run: str) -> tuple[int, int]:
    """Indexes [first, last] of the device run whose principal action is `a`."""
    members = RUNS[run][1]
    lo = a.index
    while lo - 1 >= 0 and view.acts[lo - 1].name in members and view.acts[lo - 1].name != "start_device":
        lo -= 1
    hi = a.index
    if hi + 1 < len(view.acts) and view.acts[hi + 1].name in ("take_out_centrifuge", "take_out_incubator"):
        hi += 1
    return lo, hi


def _occurrences(view: View, want: Want, lo: int, hi: int) -> list[Act]:
    return [a for a in view.acts[lo:hi] if want.matches(a)]


def resolve(anchor: Anchor | None, view: View, lo: int, hi: int, segments: int = 1, draft: Draft | None = None) -> list[Spot]:
    """The spots an anchor names inside actions [lo, hi). Raises Unresolvable."""
    if anchor is not None and anchor.subtask is not None:
        step = draft.by_origin(anchor.subtask) if draft is not None else None
        if step is None:
            raise Unresolvable(f"the parse has no subtask {anchor.subtask}")
        acts = view.of_step(step.id)
        if anchor.side == "before":
            first = acts[0].index if acts else _step_index_fallback(view, step.id)
            return [Spot(first, _segment_start(view, first) if first < len(view.acts) else first, first,
                         before_act=first if first < len(view.acts) else None, ref=[step.id])]
        end = acts[-1].index + 1 if acts else _step_index_fallback(view, step.id)
        return [Spot(end, end, _segment_end(view, end, segments) if end < len(view.acts) else end,
                     after_act=end - 1 if end > 0 else None, ref=[step.id])]
    if anchor is None or anchor.side == "start":
        return [Spot(lo, lo, min(hi, _segment_end(view, lo, segments)) if hi > lo else hi,
                     before_act=lo if lo < len(view.acts) else None,
                     after_act=None if lo < len(view.acts) else (len(view.acts) - 1 if view.acts else None))]
    if anchor.side == "end":
        last = hi - 1
        return [Spot(hi, _segment_start(view, max(lo, last)) if last >= 0 else lo, hi,
                     after_act=last if last >= lo else None, before_act=None if last >= lo else lo)]
    if anchor.wait:
        blocks = [b for b, mons in enumerate(view.monitors)
                  if any(m.get("type") == "wait_time" and same_value("time", str(m.get("time", "")), anchor.wait) for m in mons)]
        blocks = [b for b in blocks if lo <= view.first_index_of_block(b) <= hi] or blocks
        if not blocks:
            waits = sorted({str(m.get("time")) for mons in view.monitors for m in mons if m.get("type") == "wait_time"})
            raise Unresolvable(f"the parse has no wait of {anchor.wait} to follow"
                               + (f" (its waits: {', '.join(waits)})" if waits else " (it has no waits)"))
        chosen = blocks if anchor.ordinal == 0 else [blocks[anchor.ordinal - 1 if anchor.ordinal > 0 else -1]] \
            if abs(anchor.ordinal) <= len(blocks) else [blocks[-1]]
        spots = []
        for b in chosen:
            i = view.first_index_of_block(b)
            if anchor.side == "before":
                # before the wait's run: before the device is loaded, set and started
                first = i
                while first - 1 >= 0 and view.acts[first - 1].name in ("start_device", "set_incubator", "set_centrifuge",
                                                                       "set_device", "put_into_incubator", "put_into_centrifuge",
                                                                       "put_into_device"):
                    first -= 1
                spots.append(Spot(first, _segment_start(view, max(0, first - 1)), first, before_act=first,
                                  ref=view.steps_of(view.acts[first:i])))
                continue
            spots.append(Spot(i, i, _segment_end(view, i, segments), block=b,
                              ref=[s for s in view.step_order if view.step_block.get(s) == b][:1]))
        return spots
    if anchor.want is None:
        return resolve(None, view, lo, hi, segments)
    # the operation named exactly first ("after the supernatant is discarded" is not after any removal)
    exact = Want(anchor.want.action, anchor.want.slots, (), anchor.want.label, anchor.want.hints)
    hits = (_occurrences(view, exact, lo, hi) or _occurrences(view, anchor.want, lo, hi)
            or _occurrences(view, exact, 0, len(view.acts)) or _occurrences(view, anchor.want, 0, len(view.acts)))
    if anchor.then is not None:
        then = anchor.then
        # the anchor is the pair: the position after the follow-up operation
        hits = [nxt for a in hits for nxt in view.acts[a.index + 1:a.index + 4][:3] if then.matches(nxt)][:len(hits)]
    if not hits:
        raise Unresolvable(f"the parse has no {anchor.want.describe()} to place this {anchor.side}")
    if anchor.ordinal == 0:
        chosen = hits
    elif abs(anchor.ordinal) <= len(hits):
        chosen = [hits[anchor.ordinal - 1 if anchor.ordinal > 0 else -1]]
    else:
        raise Unresolvable(f"the parse has only {len(hits)} {anchor.want.describe()}(s), not a "
                           f"{_ordinal_word(anchor.ordinal)} one")
    spots = []
    for a in chosen:
        first, last = (_run_span(view, a, anchor.run) if anchor.run else (a.index, a.index))
        ref = view.steps_of(view.acts[first:last + 1])
        if anchor.side == "before":
            spots.append(Spot(first, _segment_start(view, first), first, before_act=first, ref=ref))
        else:
            end = last + 1
            spots.append(Spot(end, end, _segment_end(view, end, segments) if end < len(view.acts) else end,
                              after_act=last, ref=ref))
    return spots


def _ordinal_word(n: int) -> str:
    return {1: "first", 2: "second", 3: "third", 4: "fourth", 5: "fifth", -1: "last"}.get(n, f"{n}th")


# ---------------------------------------------------------------------------- alignment

def align(wants: list[Want], acts: list[Act]) -> list[Act | None]:
    """The actions that carry the wanted ones, in order (a longest common subsequence; earliest
    matches preferred); None where a want has no action."""
    n, m = len(wants), len(acts)
    best = [[0] * (m + 1) for _ in range(n + 1)]
    for i in range(n - 1, -1, -1):
        for j in range(m - 1, -1, -1):
            skip = max(best[i + 1][j], best[i][j + 1])
            take = 1 + best[i + 1][j + 1] if wants[i].matches(acts[j]) else -1
            best[i][j] = max(skip, take)
    out: list[Act | None] = []
    i = j = 0
    while i < n:
        if j < m and wants[i].matches(acts[j]) and best[i][j] == 1 + best[i + 1][j + 1]:
            out.append(acts[j])
            i += 1
            j += 1
        elif j < m and best[i][j + 1] == best[i][j]:
            j += 1
        else:
            out.append(None)
            i += 1
    return out


def _starts(wants: list[Want]) -> int:
    return sum(1 for w in wants if w.action == "start_device")


# ---------------------------------------------------------------------------- clauses

@dataclass
class Clause:
    scope: Scope = field(default_factory=Scope)
    anchor: Anchor | None = None
    text: str = ""  # the words of the note this clause reads

    def describe(self) -> str:
        return self.text

    def spots(self, draft: Draft, view: View, env: Env, segments: int = 1, widen: bool = False) -> list[Spot]:
        ids = self.scope.step_ids(draft, view, env)
        lo, hi = _region(view, ids)
        if widen and self.anchor is None and (self.scope.steps or self.scope.quote) and not draft.steps()[0].items:
            # where a protocol step's subtasks begin and end is estimated: a check looks a little wider
            lo, hi = max(0, lo - _SLACK), min(len(view.acts), hi + _SLACK)
        if self.anchor is None:
            return [Spot(lo, lo, hi, before_act=lo if lo < len(view.acts) else None,
                         after_act=(lo - 1 if lo > 0 else None) if lo >= len(view.acts) else None)]
        spots = resolve(self.anchor, view, lo, hi, segments, draft)
        if ids is not None and self.anchor.side == "after":
            for s in spots:
                s.hi = max(s.hi, hi)
        return spots

    def check(self, draft: Draft, view: View, env: Env) -> Verdict:
        raise NotImplementedError

    def plan(self, draft: Draft, view: View, env: Env) -> Plan:
        raise NotImplementedError


def _place(view: View, spot: Spot, after: Act | None = None, before: Act | None = None) -> dict[str, Any]:
    if after is not None:
        return {"after": after.step}
    if before is not None:
        return {"before": before.step}
    if spot.after_act is not None and spot.after_act < len(view.acts):
        return {"after": view.acts[spot.after_act].step}
    if spot.before_act is not None and spot.before_act < len(view.acts):
        return {"before": view.acts[spot.before_act].step}
    if spot.block is not None:
        return {"block": spot.block}
    if view.acts:
        return {"after": view.acts[-1].step}
    return {"block": 0}


@dataclass
class Sequence(Clause):
    """These operations happen, in this order, at the anchor."""

    wants: list[Want] = field(default_factory=list)

    def describe(self) -> str:
        return self.text or ", ".join(w.describe() for w in self.wants)

    def __post_init__(self) -> None:
        # "after the dish is placed in the incubator, the cells are cultured" names the placing twice
        if self.anchor is not None and self.anchor.want is not None and self.anchor.side == "after":
            while self.wants and self.wants[0].action == self.anchor.want.action and len(self.wants) > 1:
                self.wants = self.wants[1:]

    def _spots(self, draft: Draft, view: View, env: Env, widen: bool = False) -> list[Spot]:
        return self.spots(draft, view, env, segments=_starts(self.wants) + 1, widen=widen)

    def _there(self, k: int, matched: list[Act | None], view: View, spot: Spot, env: Env) -> bool:
        """A wanted move to where the vessel already is, at that point, needs no action."""
        prev = next((matched[j] for j in range(k - 1, -1, -1) if matched[j] is not None), None)
        index = prev.index + 1 if prev is not None else spot.index
        return there_already(self.wants[k], Context.before(view, index, env.protocol))

    def _correct_values(self, matched: list[Act | None], window: list[Act], view: View, env: Env,
                        edits: list[Edit]) -> str | None:
        return _correct_values_impl(self.wants, matched, window, view, env, edits)

    def check(self, draft: Draft, view: View, env: Env) -> Verdict:
        try:
            spots = self._spots(draft, view, env, widen=True)
        except Unresolvable as exc:
            return Verdict(False, detail=str(exc))
        evidence: list[int] = []
        for spot in spots:
            window = view.acts[spot.lo:spot.hi]
            matched = align(self.wants, window)
            missing = [w.describe() for k, (w, a) in enumerate(zip(self.wants, matched, strict=True))
                       if a is None and not self._there(k, matched, view, spot, env)]
            missing += [f"a wait of {w.hints['wait']} after it" for w, a in zip(self.wants, matched, strict=True)
                        if a is not None and w.hints.get("wait") and _wait_after(view, a) is None]
            if missing:
                return Verdict(False, detail=f"missing: {', '.join(missing)}")
            evidence += [a.step for a in matched if a is not None and a.step not in evidence]
        return Verdict(True, evidence, f"{self.describe()} found in order")

    def plan(self, draft: Draft, view: View, env: Env) -> Plan:
        try:
            spots = self._spots(draft, view, env)
        except Unresolvable as exc:
            return Plan(reason=str(exc))
        edits: list[Edit] = []
        for spot in spots:
            window = view.acts[spot.lo:spot.hi]
            matched = align(self.wants, window)
            conflict = self._correct_values(matched, window, view, env, edits)
            if conflict:
                return Plan(reason=conflict)
            for w, a in zip(self.wants, matched, strict=True):
                if a is not None and w.hints.get("wait") and _wait_after(view, a) is None:
                    nxt = next((b for b in view.acts[a.index + 1:] if b.step != a.step), None)
                    if nxt is None:
                        return Plan(reason=f"nothing follows the {w.hints['wait']} wait in the parse")
                    edits.append(AddMonitor(env.note, step=nxt.step,
                                            sentence=compose.wait_sentence(a.get("device") or "incubator", w.hints["wait"])))
            built_so_far: list[dict[str, Any]] = []
            k = 0
            while k < len(self.wants):
                if matched[k] is not None:
                    k += 1
                    continue
                group = [self.wants[k]]
                while k + len(group) < len(self.wants) and matched[k + len(group)] is None:
                    group.append(self.wants[k + len(group)])
                prev = next((matched[j] for j in range(k - 1, -1, -1) if matched[j] is not None), None)
                nxt = next((matched[j] for j in range(k + len(group), len(matched)) if matched[j] is not None), None)
                if prev is not None:
                    place, index = {"after": prev.step}, _after_step_index(view, prev.step)
                elif nxt is not None:
                    place, index = {"before": nxt.step}, _step_first_index(view, nxt.step)
                else:
                    natural = None if self.anchor is not None else natural_place(group[0], view, spot)
                    if natural is not None:
                        place, index = natural
                    elif self.anchor is None and spot.hi > spot.lo:
                        last = view.acts[spot.hi - 1]
                        place, index = {"after": last.step}, spot.hi
                    else:
                        place, index = _place(view, spot), spot.index
                ctx = Context.before(view, index, env.protocol)
                for earlier in built_so_far:
                    ctx.observe(earlier)
                try:
                    actions = build_all(group, ctx)
                except BuildError as exc:
                    return Plan(reason=str(exc))
                built_so_far += actions
                if not actions:
                    k += len(group)
                    continue
                edits.append(Insert(env.note, actions=actions, after=place.get("after"), before=place.get("before"),
                                    block=place.get("block"), label=", ".join(w.describe() for w in group)))
                k += len(group)
        if not edits:
            return Plan(reason="nothing to add")
        return Plan(edits)


def _wait_after(view: View, act: Act) -> str | None:
    """The wait the block after `act` starts with, when `act` ends its block."""
    nxt = next((b for b in view.acts[act.index + 1:]), None)
    if nxt is None or nxt.block == act.block:
        return None
    return next((str(m.get("time")) for m in view.monitors[nxt.block] if m.get("type") == "wait_time"), None)


def natural_place(want: Want, view: View, spot: Spot) -> tuple[dict[str, Any], int] | None:
    """Where an operation a note names without saying where belongs: after (or before) the
    operation it depends on, inside the clause's window."""
    window = view.acts[spot.lo:spot.hi]

    def after(pred: Any, lacking: Any = None) -> tuple[dict[str, Any], int] | None:
        for a in window:
            if pred(a):
                following = view.acts[a.index + 1: _segment_end(view, a.index + 1, 1) if a.index + 1 < len(view.acts) else a.index + 1]
                if lacking is not None and any(lacking(b) for b in following[:6]):
                    continue
                return {"after": a.step}, _after_step_index(view, a.step)
        return None

    def before(pred: Any) -> tuple[dict[str, Any], int] | None:
        for a in window:
            if pred(a):
                return {"before": a.step}, _step_first_index(view, a.step)
        return None

    name, slots = want.action, want.slots
    device = slots.get("device")
    if name in ("take_out_centrifuge",):
        return after(lambda a: a.name == "start_device" and a.get("device") == "centrifuge", lambda b: b.name == name)
    if name == "take_out_incubator":
        return after(lambda a: a.name == "start_device" and a.get("device") == "incubator", lambda b: b.name == name)
    if name == "take_out_device":
        return after(lambda a: a.name == "start_device" and (not device or want_same(a.get("device"), device)),
                     lambda b: b.name == name)
    if name == "discard_supernatant":
        return after(lambda a: a.name == "take_out_centrifuge", lambda b: b.name in ("discard_supernatant", "discard_medium"))
    if name == "dispense" and "inner surface" in slots.get("place", ""):
        return after(lambda a: a.name == "filter_cell_suspension", lambda b: b.name == "dispense" and "inner surface" in b.get("place"))
    if name == "resuspension":
        hits = [a for a in window if a.name == "dispense" and "inner surface" not in a.get("place")]
        return ({"after": hits[-1].step}, _after_step_index(view, hits[-1].step)) if hits else None
    if name == "count_cells_trypan_blue":
        return before(lambda a: a.name == "cell_dilution") or after(lambda a: a.name == "resuspension")
    if name in ("set_incubator",) or (name == "start_device" and device == "incubator"):
        return after(lambda a: a.name == "put_into_incubator", lambda b: b.name == name)
    if name == "set_device" or (name == "start_device" and device not in (None, "centrifuge", "incubator")):
        return after(lambda a: a.name == "put_into_device" and (not device or want_same(a.get("device"), device)),
                     lambda b: b.name == name)
    if name == "transfer_liquid":
        return before(lambda a: a.name == "put_into_centrifuge")
    if name == "microscopic_observe" or (name == "transfer" and slots.get("target") == compose.MICROSCOPE_AREA):
        return after(lambda a: a.name in ("take_out_incubator",) or (a.name == "transfer" and a.get("source") == "incubator"))
    return None


def want_same(have: str, wanted: str) -> bool:
    return same_value("device", have, wanted)


# The parameters that say which operation it is; the others are values a note may correct.
_IDENTITY = {"aspirate": ("object", "place"), "transfer": ("object", "target"), "transfer_liquid": ("target",),
             "cell_seed": ("plate",), "cell_dilution": ("target",), "filter_cell_suspension": ("filter_tool",),
             "add_reagent_to_plate": ("object",), "set_centrifuge": (), "set_incubator": (), "set_device": ("device",),
             # what goes into or out of a device is a value: a note naming another vessel corrects it
             "put_into_incubator": (), "take_out_incubator": (), "put_into_centrifuge": (), "take_out_centrifuge": (),
             "put_into_device": ("device",), "take_out_device": ("device",)}


def _identity(w: Want) -> tuple[str, ...]:
    return _IDENTITY.get(w.action, tuple(k for k in w.slots if k not in QUANTITY_KEYS))


def _loose(w: Want) -> Want:
    keep = _identity(w)
    return Want(w.action, {k: v for k, v in w.slots.items() if k in keep}, w.alts, w.label, w.hints)


def _correct_values_impl(wants: list[Want], matched: list[Act | None], window: list[Act], view: View, env: Env,
                         edits: list[Edit]) -> str | None:
    """A wanted operation that is there with other quantities ("add 10 mL", the parse adds 5 mL) is a
    value to correct, not an operation to add: set its values and count it as found."""
    used = {a.index for a in matched if a is not None}
    for k, w in enumerate(wants):
        if matched[k] is not None or not any(key not in _identity(w) for key in w.slots):
            continue
        lo = next((matched[j].index for j in range(k - 1, -1, -1) if matched[j] is not None), -1)
        hi = next((matched[j].index for j in range(k + 1, len(wants)) if matched[j] is not None), 10 ** 9)
        loose = _loose(w)
        cand = next((a for a in window if lo < a.index < hi and a.index not in used and loose.matches(a)), None)
        if cand is None:
            continue
        for key, value in w.slots.items():
            if key in _identity(w):
                continue
            real = _key_for(cand.name, key)
            old = cand.body.get(real)
            if old is not None and same_value(key, str(old), value):
                continue
            if key not in QUANTITY_KEYS and old is not None and str(old) != compose.WORKSPACE and (
                    same_value(key, str(old), value) or same_value(key, value, str(old))):
                continue  # a name the parse has is not renamed by a looser wording; another thing, or a place it did not know, is
            conflict = _contradiction(env.protocol, key, None if old is None else str(old), value, cand)
            if conflict:
                return conflict
            edits.append(SetValue(env.note, step=cand.step, action=cand.name, key=real, old=None if old is None else str(old),
                                  new=value, actions=[dict(x.body) for x in view.of_step(cand.step)]))
        matched[k] = cand
        used.add(cand.index)
    return None


def _step_first_index(view: View, step_id: int) -> int:
    acts = view.of_step(step_id)
    return acts[0].index if acts else len(view.acts)


def _after_step_index(view: View, step_id: int) -> int:
    acts = view.of_step(step_id)
    return acts[-1].index + 1 if acts else len(view.acts)


@dataclass
class Absent(Clause):
    """This operation does not happen at the anchor (the note says it must not)."""

    want: Want | None = None

    def _window(self, draft: Draft, view: View, env: Env) -> list[tuple[Spot, list[Act]]]:
        out = []
        for spot in self.spots(draft, view, env):
            hi = spot.hi
            if self.anchor is not None and self.anchor.side == "after" and spot.index < len(view.acts):
                hi = min(hi, _segment_end(view, spot.index, 1))
            assert self.want is not None
            only = Want(self.want.action, self.want.slots, (), self.want.label, self.want.hints)
            out.append((spot, [a for a in view.acts[spot.lo:hi] if only.matches(a)]))
        return out

    def check(self, draft: Draft, view: View, env: Env) -> Verdict:
        try:
            found = self._window(draft, view, env)
        except Unresolvable as exc:
            return Verdict(False, detail=str(exc))
        bad = [a for _, acts in found for a in acts]
        if bad:
            return Verdict(False, detail=f"{self.want.describe() if self.want else ''} still at subtask(s)")
        evidence = [s for spot, _ in found for s in spot.ref]
        return Verdict(True, evidence, f"no {self.want.describe() if self.want else ''} there")

    def plan(self, draft: Draft, view: View, env: Env) -> Plan:
        try:
            found = self._window(draft, view, env)
        except Unresolvable as exc:
            return Plan(reason=str(exc))
        edits: list[Edit] = []
        for _, acts in found:
            for a in acts:
                said = _stated_in_protocol(a, draft, view, env)
                if said:
                    return Plan(reason=f"the note contradicts the protocol, which says to do this ({said}); nothing was removed")
            for step in dict.fromkeys(a.step for a in acts):
                names = {a.name for a in acts if a.step == step}
                others = [a for a in view.of_step(step) if a.name not in names]
                edits.append(Remove(env.note, step=step, actions=sorted(names) if others else None,
                                    reason=self.describe()))
                feeder = _feeding_aspirate(view, step)
                if feeder is not None and all(e.step != feeder for e in edits if isinstance(e, Remove)):
                    edits.append(Remove(env.note, step=feeder, reason="it only filled the pipette for what was removed"))
                fed = _fed_dispense(view, step)
                if fed is not None and all(e.step != fed for e in edits if isinstance(e, Remove)):
                    edits.append(Remove(env.note, step=fed, reason="it only emptied the pipette filled by what was removed"))
        return Plan(edits) if edits else Plan(reason="nothing to remove")


def _feeding_aspirate(view: View, step: int) -> int | None:
    """The step just before a removed dispense that only filled the pipette for it."""
    acts = view.of_step(step)
    if not acts or acts[0].name != "dispense":
        return None
    order = view.step_order
    k = order.index(step)
    if k == 0:
        return None
    before = view.of_step(order[k - 1])
    return order[k - 1] if len(before) == 1 and before[0].name == "aspirate" else None


def _fed_dispense(view: View, step: int) -> int | None:
    """The step just after a removed aspirate-only step that only emptied the pipette it filled."""
    acts = view.of_step(step)
    if len(acts) != 1 or acts[0].name != "aspirate":
        return None
    order = view.step_order
    k = order.index(step)
    if k + 1 >= len(order):
        return None
    after = view.of_step(order[k + 1])
    return order[k + 1] if len(after) == 1 and after[0].name == "dispense" else None


def _stated_in_protocol(act: Act, draft: Draft, view: View, env: Env) -> str | None:
    """Where the protocol itself states the operation `act` (so that a note removing it contradicts
    the protocol), or None. Known exactly from the item's source span; otherwise read from the
    protocol step the subtask came from."""
    step = draft.step(act.step)
    for item in step.items or ():
        if item.body == act.body:
            if item.added_by is None and item.source:
                a, b = item.source[0]
                return f"“{env.protocol[a:b][:80]}”"
            return None
    if env.stated is None:
        return None
    psteps = protocol_steps(env.protocol) or paragraphs(env.protocol)
    if not psteps:
        return None
    labels = (env.step_labels if protocol_steps(env.protocol) else {}) or step_of_subtasks(draft, env.protocol, psteps)
    ps = find_step(psteps, labels.get(act.step, ""))
    if ps is None:
        return None
    for sentence in re.split(r"(?<=[.;])\s+", ps.text):
        for part in re.split(r",\s*(?:and\s+)?|\s+and\s+(?=[a-z]+\s+the\b)", sentence):
            for w in env.stated(part):
                named = bool(w.slots) or bool(w.hints.get("liquid")) or w.action != "discard_medium"  # "remove" alone says not what
                if named and w.matches(act) and w.action == act.name:
                    return f"step {ps.label}: “{part.strip()[:80]}”"
    return None


# What any wash or rinse cycle is made of besides adding its liquid: agitating and removing it.
_CYCLE_PARTS = {"dispense", "shake", "resuspension", "discard_medium", "discard_supernatant"}


@dataclass
class RepeatSteps(Clause):
    """Subtasks first..last (numbers of the reviewed revision) are done `total` times."""

    first: int = 0
    last: int = 0
    total: int = 2

    def _find(self, draft: Draft, view: View) -> tuple[int, int, Act | None]:
        a, b = draft.by_origin(self.first), draft.by_origin(self.last)
        if a is None or b is None:
            raise Unresolvable(f"the parse has no subtask {self.first if a is None else self.last}")
        end = _after_step_index(view, b.id)
        rep = view.acts[end] if end < len(view.acts) and view.acts[end].name == "repeat" else None
        return a.id, b.id, rep

    def check(self, draft: Draft, view: View, env: Env) -> Verdict:
        try:
            a, b, rep = self._find(draft, view)
        except Unresolvable as exc:
            return Verdict(False, detail=str(exc))
        first = view.of_step(a)
        if rep is None or not first or str(rep.get("count")) != str(self.total - 1) or rep.get("back") != first[0].name:
            return Verdict(False, detail=f"subtasks {self.first}-{self.last} are not repeated to {self.total} in total")
        return Verdict(True, [a, b, rep.step], f"subtasks {self.first}-{self.last} done {self.total} times in total")

    def plan(self, draft: Draft, view: View, env: Env) -> Plan:
        try:
            a, b, rep = self._find(draft, view)
        except Unresolvable as exc:
            return Plan(reason=str(exc))
        first = view.of_step(a)
        if not first:
            return Plan(reason=f"subtask {self.first} does nothing a repeat could go back to")
        return Plan([Repeat(env.note, first=a, last=b, total=self.total, existing=rep.step if rep else None, back=first[0].name)])


@dataclass
class MoveStep(Clause):
    """Subtask `subtask` comes right after (or before) subtask `other` (numbers of the reviewed revision)."""

    subtask: int = 0
    other: int = 0
    side: str = "after"

    def _ids(self, draft: Draft) -> tuple[int, int]:
        a, b = draft.by_origin(self.subtask), draft.by_origin(self.other)
        if a is None or b is None:
            raise Unresolvable(f"the parse has no subtask {self.subtask if a is None else self.other}")
        return a.id, b.id

    def check(self, draft: Draft, view: View, env: Env) -> Verdict:
        try:
            a, b = self._ids(draft)
        except Unresolvable as exc:
            return Verdict(False, detail=str(exc))
        order = view.step_order
        ok = order.index(a) == order.index(b) + 1 if self.side == "after" else order.index(a) + 1 == order.index(b)
        return Verdict(ok, [a, b] if ok else [], f"subtask {self.subtask} is {self.side} subtask {self.other}"
                       if ok else "not in that order")

    def plan(self, draft: Draft, view: View, env: Env) -> Plan:
        try:
            a, b = self._ids(draft)
        except Unresolvable as exc:
            return Plan(reason=str(exc))
        if self.side == "after":
            return Plan([MoveEdit(env.note, step=a, after=b)])
        return Plan([MoveEdit(env.note, step=a, before=b)])


def _rank(best: tuple[int, int, int, float] | None) -> float:
    return -1.0 if best is None else best[3]


@dataclass
class Drop(Clause):
    """The subtasks the note names (by number or quote) are removed."""

    def _targets(self, draft: Draft, view: View, env: Env) -> list[int]:
        wanted = [n for n in self.scope.subtasks]
        return [s.id for s in draft.steps() if s.origin_number in wanted]

    def check(self, draft: Draft, view: View, env: Env) -> Verdict:
        if not self.scope.subtasks:
            return Verdict(False, detail="the note does not say which subtasks to remove")
        left = self._targets(draft, view, env)
        if left:
            return Verdict(False, detail=f"subtask(s) {', '.join(map(str, self.scope.subtasks))} still there")
        return Verdict(True, [], f"subtask(s) {', '.join(map(str, self.scope.subtasks))} removed")

    def plan(self, draft: Draft, view: View, env: Env) -> Plan:
        try:
            self.scope.step_ids(draft, view, env)
        except Unresolvable as exc:
            return Plan(reason=str(exc))
        edits: list[Edit] = []
        for step in self._targets(draft, view, env):
            for a in view.of_step(step):
                said = _stated_in_protocol(a, draft, view, env)
                if said:
                    return Plan(reason=f"the note contradicts the protocol, which says to do this ({said}); nothing was removed")
            edits.append(Remove(env.note, step=step, reason=self.describe()))
        return Plan(edits) if edits else Plan(reason="nothing to remove")


@dataclass
class Procedure(Clause):
    """A procedure (a wash, a rinse) consists of these operations: the actions the parse has for it
    are replaced by them (kept where they already match); `total` > 1 adds the repeat."""

    wants: list[Want] = field(default_factory=list)
    members: list[Want] = field(default_factory=list)  # what belongs to the procedure as parsed today
    total: int | None = None
    excluded: list[Want] = field(default_factory=list)  # what the note says is not part of it

    def _region(self, draft: Draft, view: View, env: Env) -> tuple[Spot, int, int]:
        """The procedure as parsed: the first and last action (indexes) of the tightest run of
        actions that belong to it (it starts where its first operation is, and ends at the first
        action that is no part of it); a repeat line right after the run belongs to it."""
        spots = self.spots(draft, view, env, segments=_starts(self.wants) + 1)
        spot = spots[0]
        best = self._best_run(view, spot.lo, spot.hi)
        enough = min(2, len(self.wants))
        if not self.scope.empty:
            # the estimated step boundaries may have put the procedure in a neighbouring step: a run
            # there counts when it is clearly the better one
            ids = self.scope.step_ids(draft, view, env) or []
            lo, hi = _region(view, ids)
            wide = self._best_run(view, max(0, lo - 40), min(len(view.acts), hi + 40))
            if wide is not None and wide[0] >= enough and wide[3] - 0.5 > _rank(best):
                best = wide
        if best is None or best[0] < enough:
            return spot, spot.index, spot.index - 1
        return spot, best[1], best[2]

    def _best_run(self, view: View, lo: int, hi: int) -> tuple[int, int, int, float] | None:
        window = view.acts[lo:hi]
        starters = [a for a in window if self.wants[0].matches(a)] or [a for a in window if any(w.matches(a) for w in self.members)]
        best: tuple[int, int, int, float] | None = None  # (matches, first, last, rank)
        for start in starters:
            last = start.index
            k = start.index + 1
            while k < hi and (any(w.matches(view.acts[k]) for w in self.members) or view.acts[k].name in _CYCLE_PARTS):
                last = k
                k += 1
            if k < len(view.acts) and view.acts[k].name == "repeat":
                last = k
            run = [a for a in view.acts[start.index:last + 1] if a.name != "repeat"]
            matched = align(self.wants, run)
            score = sum(1 for a in matched if a)
            # between runs that match as much, a whole cycle (its last operation there, a repeat
            # after it) is the procedure rather than a part of one
            rank = score + 0.25 * (matched[-1] is not None) + 0.5 * (view.acts[last].name == "repeat")
            if rank > _rank(best):
                best = (score, start.index, last, rank)
        return best

    def _cycle(self, view: View, first: int, last: int) -> list[Act]:
        acts = view.acts[first:last + 1] if last >= first else []
        return [a for a in acts if a.name != "repeat"]

    def check(self, draft: Draft, view: View, env: Env) -> Verdict:
        try:
            _, first, last = self._region(draft, view, env)
        except Unresolvable as exc:
            return Verdict(False, detail=str(exc))
        cycle = self._cycle(view, first, last)
        if not cycle:
            return Verdict(False, detail="the procedure is not in the parse")
        matched = align(self.wants, cycle)
        missing = [w.describe() for w, a in zip(self.wants, matched, strict=True) if a is None]
        if missing:
            return Verdict(False, detail=f"the procedure lacks: {', '.join(missing)}")
        extra = [a for a in cycle if a not in matched and any(x.matches(a) for x in self.excluded)]
        if extra:
            return Verdict(False, detail="the procedure still includes what the note excludes")
        evidence = view.steps_of(cycle)
        if self.total and self.total > 1:
            rep = view.acts[last] if last < len(view.acts) and view.acts[last].name == "repeat" else None
            if rep is None or str(rep.get("count")) != str(self.total - 1) or rep.get("back") != cycle[0].name:
                return Verdict(False, detail=f"the cycle is not repeated to {self.total} in total")
            evidence.append(rep.step)
        return Verdict(True, evidence, f"the procedure is {', '.join(w.describe() for w in self.wants)}"
                       + (f", {self.total} times in total" if self.total and self.total > 1 else ""))

    def plan(self, draft: Draft, view: View, env: Env) -> Plan:
        try:
            spot, first, last = self._region(draft, view, env)
        except Unresolvable as exc:
            return Plan(reason=str(exc))
        cycle = self._cycle(view, first, last)
        repeat_act = view.acts[last] if cycle and last < len(view.acts) and view.acts[last].name == "repeat" else None
        matched = align(self.wants, cycle) if cycle else [None] * len(self.wants)
        edits: list[Edit] = []
        region_steps = view.steps_of(cycle)
        needs_rewrite = any(a is None for a in matched) or any(
            a not in matched and any(x.matches(a) for x in self.excluded) for a in cycle)
        start_index = cycle[0].index if cycle else spot.index
        if needs_rewrite:
            try:
                actions = build_all(self.wants, Context.before(view, start_index, env.protocol))
            except BuildError as exc:
                return Plan(reason=str(exc))
            if region_steps:
                edits.append(Replace(env.note, steps=region_steps, actions=actions))
            else:
                place = _place(view, spot)
                edits.append(Insert(env.note, actions=actions, after=place.get("after"), before=place.get("before"),
                                    block=place.get("block"), label=self.describe()))
        if self.total and self.total > 1:
            edits.append(_RepeatAfter(env.note, total=self.total, existing_act=repeat_act.step if repeat_act else None,
                                      first_action=self.wants[0].action, cycle=[] if needs_rewrite else region_steps))
        return Plan(edits) if edits else Plan(reason="nothing to change")


@dataclass
class _RepeatAfter(Repeat):
    """A repeat of the steps the previous edit of the same plan wrote (or of the cycle in place)."""

    existing_act: int | None = None
    first_action: str = ""
    cycle: list[int] = field(default_factory=list)
    kind = "repeat"


@dataclass
class RepeatCount(Clause):
    """The operations `wants` (a cycle the parse already has) are done `total` times in all."""

    wants: list[Want] = field(default_factory=list)
    total: int = 2

    def _find(self, draft: Draft, view: View, env: Env) -> tuple[list[Act], Act | None]:
        spots = self.spots(draft, view, env, segments=_starts(self.wants) + 1)
        spot = spots[0]
        window = view.acts[spot.lo:spot.hi]
        matched = align(self.wants, window)
        cycle = [a for a in matched if a is not None]
        if len(cycle) != len(self.wants):
            return [], None
        end = cycle[-1].index
        step_end = _after_step_index(view, cycle[-1].step)
        rep = view.acts[step_end] if step_end < len(view.acts) and view.acts[step_end].name == "repeat" else None
        del end
        return cycle, rep

    def check(self, draft: Draft, view: View, env: Env) -> Verdict:
        try:
            cycle, rep = self._find(draft, view, env)
        except Unresolvable as exc:
            return Verdict(False, detail=str(exc))
        if not cycle:
            return Verdict(False, detail="the repeated operations are not in the parse")
        if rep is None or str(rep.get("count")) != str(self.total - 1):
            return Verdict(False, detail=f"not repeated to {self.total} in total")
        return Verdict(True, [*view.steps_of(cycle), rep.step], f"repeated to {self.total} in total")

    def plan(self, draft: Draft, view: View, env: Env) -> Plan:
        try:
            cycle, rep = self._find(draft, view, env)
        except Unresolvable as exc:
            return Plan(reason=str(exc))
        if not cycle:
            return Plan(reason=f"the parse has no {', '.join(w.describe() for w in self.wants)} to repeat")
        steps = view.steps_of(cycle)
        return Plan([Repeat(env.note, first=steps[0], last=steps[-1], total=self.total,
                            existing=rep.step if rep else None, back=cycle[0].name)])


@dataclass
class Value(Clause):
    """The operation `want` (at the anchor) has `key` = `value` (for a name, `want` names the old
    one). `every`: all such operations in the scope, else the first."""

    want: Want | None = None
    key: str = ""
    value: str = ""
    every: bool = False

    def _targets(self, draft: Draft, view: View, env: Env) -> list[Act]:
        assert self.want is not None
        new = Want(self.want.action, {**self.want.slots, self.key: self.value}, self.want.alts)
        hits: list[Act] = []
        for spot in self.spots(draft, view, env):
            hits += [a for a in view.acts[spot.lo:spot.hi] if self.want.matches(a) or new.matches(a)]
        if not hits and self.scope.empty and self.anchor is None:
            hits = [a for a in view.acts if self.want.matches(a) or new.matches(a)]
        return hits if self.every else hits[:1]

    def check(self, draft: Draft, view: View, env: Env) -> Verdict:
        if not self.value:
            return Verdict(False, detail=f"no {self.key} given")
        try:
            hits = self._targets(draft, view, env)
        except Unresolvable as exc:
            return Verdict(False, detail=str(exc))
        if not hits:
            return Verdict(False, detail=f"no {self.want.describe() if self.want else ''} in the parse")
        bad = [a for a in hits if not same_value(self.key, a.get(_key_for(a.name, self.key)), self.value)]
        if bad:
            return Verdict(False, detail=f"{self.key} is {bad[0].get(_key_for(bad[0].name, self.key)) or 'not given'}")
        return Verdict(True, view.steps_of(hits), f"{self.key} is {self.value}")

    def plan(self, draft: Draft, view: View, env: Env) -> Plan:
        if not self.value:
            what = self.want.slots.get("device", "") if self.want else ""
            return Plan(reason=f"neither the note nor the protocol gives the {_KEY_WORDS.get(self.key, self.key)}"
                               + (f" of the {what}" if what else ""))
        try:
            hits = self._targets(draft, view, env)
        except Unresolvable as exc:
            return Plan(reason=str(exc))
        if not hits:
            return Plan(reason=f"the parse has no {self.want.describe() if self.want else 'such operation'} to change")
        edits: list[Edit] = []
        for a in hits:
            key = _key_for(a.name, self.key)
            old = a.body.get(key)
            if old is not None and same_value(self.key, str(old), self.value):
                continue
            conflict = _contradiction(env.protocol, self.key, None if old is None else str(old), self.value, a)
            if conflict:
                return Plan(reason=conflict)
            edits.append(SetValue(env.note, step=a.step, action=a.name, key=key, old=None if old is None else str(old),
                                  new=self.value, actions=[dict(x.body) for x in view.of_step(a.step)]))
        return Plan(edits) if edits else Plan(reason="the value is already set")


_KEY_WORDS = {"temp": "temperature", "speed": "speed", "time": "time", "force": "force", "amount": "volume",
              "CO2": "CO2 concentration"}


def _contradiction(protocol: str, key: str, old: str | None, new: str, act: Act) -> str | None:
    """A note that sets a quantity the protocol states otherwise, for the same thing, contradicts it."""
    if key not in ("amount", "volume", "time", "temp", "force", "speed", "CO2", "wavelength") or not old or not protocol:
        return None
    # a value the parse has that the protocol itself states was read from it: a note that changes it
    # to one the protocol never states contradicts the protocol (one it does state corrects a misreading)
    name = act.get("object") or act.get("reagent") or act.get("device") or ""
    words = [w for w in re.findall(r"[a-z0-9-]{3,}", name.lower()) if w not in ("the", "and", "with", "solution", "medium")]
    sentences = re.split(r"(?<=[.;\n])\s+", protocol)
    # where the protocol names the same thing, a value it states there is a correction, not a contradiction
    about = [x for x in sentences if not words or any(w in x.lower() for w in words)] if key in ("amount", "volume") else sentences
    for sentence in sentences:
        stated = _quantities(key, sentence)
        if any(same_value(key, v, old) for v in stated) and not any(same_value(key, v, new) for x in about for v in _quantities(key, x)):
            return (f"the note contradicts the protocol, which states {compose.human_value(key, old)} here "
                    f"(“{sentence.strip()[:80]}”); the value was not changed")
    return None


def _quantities(key: str, text: str) -> list[str]:
    if key in ("amount", "volume"):
        return compose.volumes(text)
    if key == "time":
        return compose.durations(text)
    if key == "wavelength":
        return [f"{n}nm" for n in re.findall(r"(?:\bA|\b)(\d{3})(?:\s*nm\b|\b)", text)]
    fn = {"temp": compose.temperature, "force": compose.force, "speed": compose.speed, "CO2": compose.co2}[key]
    v = fn(text)
    return [v] if v else []


def _key_for(action: str, key: str) -> str:
    if action == "add_reagent_to_plate":
        return {"object": "reagent", "amount": "volume"}.get(key, key)
    return key


@dataclass
class Rewrite(Clause):
    """What the scope's subtasks do is replaced by `wants` ("should be parsed as a transfer"), or
    split into them ("should be parsed into two operations")."""

    wants: list[Want] = field(default_factory=list)
    split: bool = False

    def _steps(self, draft: Draft, view: View, env: Env) -> list[int]:
        ids = self.scope.step_ids(draft, view, env)
        if ids is None:
            raise Unresolvable("the note does not say which subtasks to rewrite")
        return ids

    def check(self, draft: Draft, view: View, env: Env) -> Verdict:
        try:
            ids = self._steps(draft, view, env)
        except Unresolvable as exc:
            return Verdict(False, detail=str(exc))
        acts = [a for a in view.acts if a.step in ids]
        matched = align(self.wants, acts)
        if any(a is None for a in matched):
            return Verdict(False, detail="not parsed as asked")
        if self.split and len({a.step for a in matched if a is not None}) < len(self.wants):
            return Verdict(False, detail="not separate subtasks")
        return Verdict(True, view.steps_of([a for a in matched if a is not None]), "parsed as asked")

    def plan(self, draft: Draft, view: View, env: Env) -> Plan:
        try:
            ids = self._steps(draft, view, env)
        except Unresolvable as exc:
            return Plan(reason=str(exc))
        acts = [a for a in view.acts if a.step in ids]
        start = acts[0].index if acts else _step_first_index(view, ids[0])
        try:
            ctx = Context.before(view, start, env.protocol)
            parts = []
            for w in self.wants:
                built = build_all([w], ctx)
                parts.append(built)
        except BuildError as exc:
            return Plan(reason=str(exc))
        # keep what the rewritten subtasks did beyond what the note names
        if self.split and len(ids) == 1:
            return Plan([Split(env.note, step=ids[0], parts=parts)])
        return Plan([Replace(env.note, steps=ids, actions=[a for p in parts for a in p])])


@dataclass
class Order(Clause):
    """Operation `want` comes before/after the anchor (a move of the subtask that has it)."""

    want: Want | None = None

    def _find(self, draft: Draft, view: View, env: Env) -> tuple[Act | None, Spot]:
        assert self.want is not None and self.anchor is not None
        spot = resolve(self.anchor, view, 0, len(view.acts))[0]
        hits = [a for a in view.acts if self.want.matches(a) and a.step not in spot.ref]
        return (hits[0] if hits else None), spot

    def check(self, draft: Draft, view: View, env: Env) -> Verdict:
        try:
            act, spot = self._find(draft, view, env)
        except Unresolvable as exc:
            return Verdict(False, detail=str(exc))
        if act is None:
            return Verdict(False, detail=f"no {self.want.describe() if self.want else ''} in the parse")
        ok = act.index >= spot.index if self.anchor and self.anchor.side == "after" else act.index < spot.index
        return Verdict(ok, [act.step, *spot.ref] if ok else [], "in the asked order" if ok else "in the wrong order")

    def plan(self, draft: Draft, view: View, env: Env) -> Plan:
        try:
            act, spot = self._find(draft, view, env)
        except Unresolvable as exc:
            return Plan(reason=str(exc))
        if act is None:
            return Plan(reason=f"the parse has no {self.want.describe() if self.want else 'such operation'} to move")
        if self.anchor and self.anchor.side == "after":
            return Plan([MoveEdit(env.note, step=act.step, after=spot.ref[-1] if spot.ref else None,
                                  before=None if spot.ref else view.acts[spot.index].step)])
        return Plan([MoveEdit(env.note, step=act.step, before=spot.ref[0] if spot.ref else view.acts[spot.index].step)])


@dataclass
class Monitor(Clause):
    """A condition holds before the anchor's place (a wait, something seen)."""

    sentence: str = ""
    monitor: dict[str, Any] = field(default_factory=dict)

    def _spot(self, draft: Draft, view: View, env: Env) -> Spot:
        return self.spots(draft, view, env)[0]

    def check(self, draft: Draft, view: View, env: Env) -> Verdict:
        try:
            spot = self._spot(draft, view, env)
        except Unresolvable as exc:
            return Verdict(False, detail=str(exc))
        if spot.index >= len(view.acts):
            return Verdict(False, detail="nothing follows the place of the condition")
        act = view.acts[spot.index]
        first_of_block = view.first_index_of_block(act.block) == act.index
        mons = view.monitors[act.block] if first_of_block else []
        kind = self.monitor.get("type")
        for m in mons:
            if m.get("type") == kind and all(same_value(k, str(m.get(k, "")), str(v)) for k, v in self.monitor.items()
                                             if k != "type" and k != "observe"):
                return Verdict(True, [act.step], "the condition is the block's monitor")
        return Verdict(False, detail="no such monitor condition there")

    def plan(self, draft: Draft, view: View, env: Env) -> Plan:
        try:
            spot = self._spot(draft, view, env)
        except Unresolvable as exc:
            return Plan(reason=str(exc))
        if spot.index >= len(view.acts):
            return Plan(reason="nothing follows the place of the condition")
        return Plan([AddMonitor(env.note, step=view.acts[spot.index].step, sentence=self.sentence)])


def bind_repeat(edit: Edit, index: int, draft: Draft, added: dict[int, list[int]]) -> None:
    """Point a `_RepeatAfter` edit at the steps the edit before it wrote (or at the cycle it repeats
    already)."""
    if not isinstance(edit, _RepeatAfter):
        return
    steps = added.get(index - 1) or list(edit.cycle)
    if not steps and edit.existing_act is not None:
        rng = draft.step(edit.existing_act).repeat
        steps = [rng[0], rng[1]] if rng else []
    if not steps:
        raise Unresolvable("there is no cycle to repeat")
    edit.first, edit.last = steps[0], _last_non_repeat(draft, steps)
    edit.existing = edit.existing_act
    edit.back = edit.first_action


def _last_non_repeat(draft: Draft, steps: list[int]) -> int:
    for s in reversed(steps):
        if draft.step(s).repeat is None:
            return s
    return steps[-1]


