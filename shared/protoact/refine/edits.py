"""The edit language over the intermediate representation.

Typed edits (insert, expand, split, repeat, remove, replace, set_value, move, add_monitor) that
work on a `Draft` by step id. New subtasks are written from complete actions (`compose.render`)
and carry those actions as items, every value and the item itself marked as coming from the note
(`ValueOrigin.by_note`); steps an edit keeps keep their items. Edits raise `EditError` when they
cannot be made; the engine then discards the whole group of edits (a clause is atomic).

Every edit also says what it did (`to_dict`), which goes into the note's account and the diff.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

from protoact.provenance import Item, ValueOrigin
from protoact.refine import compose
from protoact.refine.draft import Block, Draft, Step

Action = dict[str, Any]


class EditError(Exception):
    """An edit that cannot be made on this parse (the message says why)."""


def _public(a: Action) -> Action:
    return {k: v for k, v in a.items() if not k.startswith("_")}


def items_for(actions: list[Action], note: int | None) -> tuple[Item, ...]:
    origin = ValueOrigin.by_note(note)
    return tuple(Item(body=_public(a), values={k: origin for k in _public(a) if k != "action"}, added_by=origin)
                 for a in actions)


def new_steps(draft: Draft, actions: list[Action], note: int | None) -> list[Step]:
    steps = []
    for text, acts in compose.render(actions):
        steps.append(Step(id=draft.new_id(), text=text, items=items_for(acts, note), note=note))
    return steps


def _insert_at(draft: Draft, b: int, i: int, steps: list[Step]) -> None:
    draft.blocks[b].steps[i:i] = steps


def _runs_device(step: Step) -> str | None:
    """The device a step starts, when the step is read from its items or its text."""
    if step.items:
        for item in step.items:
            if item.body.get("action") == "start_device":
                return str(item.body.get("device"))
        return None
    m = re.match(r"^Start (?:the )?(.+?)\.?$", step.text.strip())
    return m.group(1) if m else None


def _time_for(steps: list[Step], device: str) -> str | None:
    for s in reversed(steps):
        for item in s.items or ():
            body = item.body
            if body.get("action") == "set_centrifuge" and device == "centrifuge":
                return body.get("time")
            if body.get("action") == "set_device" and body.get("device") == device:
                return body.get("time")
    return None


def settle_blocks(draft: Draft, added: list[int]) -> None:
    """A block ends where a device starts running (the next block waits for it): split the blocks
    that new steps started a device in the middle of."""
    for step_id in added:
        try:
            b, i = draft.locate(step_id)
        except KeyError:
            continue
        block = draft.blocks[b]
        step = block.steps[i]
        device = _runs_device(step)
        if device is None or i == len(block.steps) - 1:
            continue
        rest = block.steps[i + 1:]
        del block.steps[i + 1:]
        time = _time_for(block.steps, device)
        if time:
            subject = "cells"
            monitor = compose.wait_sentence(device, time, subject)
        else:
            monitor = f"The {device} has finished its run."
        draft.blocks.insert(b + 1, Block(monitor, rest))


# ---------------------------------------------------------------------------- the edits

@dataclass
class Edit:
    note: int | None

    kind = "edit"

    def apply(self, draft: Draft) -> list[int]:
        """Make the edit; return the ids of the steps it added or changed."""
        raise NotImplementedError

    def to_dict(self, numbers: dict[int, int]) -> dict[str, Any]:
        return {"edit": self.kind}


@dataclass
class Insert(Edit):
    """New actions after a step, before a step, or at the start of a block."""

    actions: list[Action] = field(default_factory=list)
    after: int | None = None
    before: int | None = None
    block: int | None = None
    label: str = ""
    kind = "insert"

    def apply(self, draft: Draft) -> list[int]:
        if not self.actions:
            raise EditError("nothing to insert")
        steps = new_steps(draft, self.actions, self.note)
        if self.after is not None:
            b, i = draft.locate(self.after)
            block = draft.blocks[b]
            after_step = block.steps[i]
            if i == len(block.steps) - 1 and _runs_device(after_step) and b + 1 < len(draft.blocks):
                _insert_at(draft, b + 1, 0, steps)  # what follows a device run follows its wait
            else:
                _insert_at(draft, b, i + 1, steps)
        elif self.before is not None:
            b, i = draft.locate(self.before)
            _insert_at(draft, b, i, steps)
        elif self.block is not None and 0 <= self.block < len(draft.blocks):
            _insert_at(draft, self.block, 0, steps)
        elif self.block is not None and self.block == len(draft.blocks) and draft.blocks:
            draft.blocks[-1].steps.extend(steps)
        else:
            raise EditError("no place given for the insertion")
        ids = [s.id for s in steps]
        settle_blocks(draft, ids)
        return ids

    def to_dict(self, numbers: dict[int, int]) -> dict[str, Any]:
        where = ({"after": numbers.get(self.after)} if self.after is not None else
                 {"before": numbers.get(self.before)} if self.before is not None else {"at_block": self.block})
        return {"edit": "insert", **where, "actions": [_public(a) for a in self.actions], **({"what": self.label} if self.label else {})}


@dataclass
class Remove(Edit):
    """Remove a step, or only some of its actions (the step is rewritten from the rest)."""

    step: int = 0
    actions: list[str] | None = None  # names of the actions to drop from the step; None: the whole step
    reason: str = ""
    kind = "remove"
    _removed_text: str = ""

    def apply(self, draft: Draft) -> list[int]:
        step = draft.step(self.step)
        self._removed_text = step.text
        if self.actions is None or not step.items:
            draft.remove_step(self.step)
            draft.drop_empty_blocks()
            return []
        keep = [dict(i.body) for i in step.items if i.body.get("action") not in self.actions]
        if not keep:
            draft.remove_step(self.step)
            draft.drop_empty_blocks()
            return []
        b, i = draft.locate(self.step)
        draft.remove_step(self.step)
        steps = new_steps(draft, keep, self.note)
        _insert_at(draft, b, i, steps)
        return [s.id for s in steps]

    def to_dict(self, numbers: dict[int, int]) -> dict[str, Any]:
        return {"edit": "remove", "subtask": numbers.get(self.step), "text": self._removed_text,
                **({"why": self.reason} if self.reason else {})}


@dataclass
class Replace(Edit):
    """Replace steps by new actions (an expansion when one step becomes several)."""

    steps: list[int] = field(default_factory=list)
    actions: list[Action] = field(default_factory=list)
    kind = "replace"
    _old: list[str] = field(default_factory=list)

    def apply(self, draft: Draft) -> list[int]:
        if not self.steps:
            raise EditError("nothing to replace")
        b, i = draft.locate(self.steps[0])
        self._old = [draft.step(s).text for s in self.steps]
        for s in self.steps:
            draft.remove_step(s)
        steps = new_steps(draft, self.actions, self.note)
        if b >= len(draft.blocks):
            raise EditError("the replaced steps' block is gone")
        _insert_at(draft, b, min(i, len(draft.blocks[b].steps)), steps)
        ids = [s.id for s in steps]
        settle_blocks(draft, ids)
        draft.drop_empty_blocks()
        return ids

    def to_dict(self, numbers: dict[int, int]) -> dict[str, Any]:
        kind = "expand" if len(self.actions) > len(self.steps) else self.kind
        return {"edit": kind, "subtasks": [numbers.get(s) for s in self.steps], "old": self._old,
                "actions": [_public(a) for a in self.actions]}


@dataclass
class Split(Edit):
    """One step becomes two (or more) steps, one per group of actions."""

    step: int = 0
    parts: list[list[Action]] = field(default_factory=list)
    kind = "split"
    _old: str = ""

    def apply(self, draft: Draft) -> list[int]:
        if len(self.parts) < 2:
            raise EditError("a split needs at least two parts")
        b, i = draft.locate(self.step)
        self._old = draft.step(self.step).text
        draft.remove_step(self.step)
        steps: list[Step] = []
        for part in self.parts:
            steps.extend(new_steps(draft, part, self.note))
        _insert_at(draft, b, i, steps)
        return [s.id for s in steps]

    def to_dict(self, numbers: dict[int, int]) -> dict[str, Any]:
        return {"edit": "split", "subtask": self._old, "into": [[_public(a) for a in p] for p in self.parts]}


@dataclass
class Repeat(Edit):
    """Steps first..last are done `total` times: a repeat line after them (or its count corrected)."""

    first: int = 0
    last: int = 0
    total: int = 2
    existing: int | None = None  # a repeat step to correct instead of adding one
    back: str = ""  # the first action of the cycle (the repeat's target)
    kind = "repeat"

    def apply(self, draft: Draft) -> list[int]:
        if self.total < 2:
            raise EditError("a repeat needs a total of at least two")
        numbers = draft.numbers()
        if self.first not in numbers or self.last not in numbers or numbers[self.first] > numbers[self.last]:
            raise EditError("the repeated steps are not in order")
        text = compose.repeat_sentence(numbers[self.first], numbers[self.last], self.total)
        action = {"action": "repeat", "back": self.back, "count": str(self.total - 1)}
        items = items_for([action], self.note) if self.back else None
        if self.existing is not None:
            step = draft.step(self.existing)
            step.text, step.repeat, step.note, step.items = text, (self.first, self.last), self.note, items
            return [step.id]
        b, i = draft.locate(self.last)
        step = Step(id=draft.new_id(), text=text, items=items, repeat=(self.first, self.last), note=self.note)
        _insert_at(draft, b, i + 1, [step])
        return [step.id]

    def to_dict(self, numbers: dict[int, int]) -> dict[str, Any]:
        return {"edit": "repeat", "subtasks": [numbers.get(self.first), numbers.get(self.last)], "total": self.total,
                **({"corrected": numbers.get(self.existing)} if self.existing is not None else {})}


@dataclass
class SetValue(Edit):
    """Change one parameter of one action in a step (its sentence is rewritten to say the same)."""

    step: int = 0
    action: str = ""  # the primitive whose parameter changes
    key: str = ""
    old: str | None = None
    new: str = ""
    actions: list[Action] = field(default_factory=list)  # the step's actions, as read
    kind = "set_value"

    def apply(self, draft: Draft) -> list[int]:
        step = draft.step(self.step)
        changed = [dict(a) for a in self.actions]
        hit = False
        for a in changed:
            if a.get("action") == self.action and (self.key in a or self.key in _PAIRED.get(self.action, ())):
                a[self.key] = self.new
                hit = True
        if self.action == "aspirate" and self.key == "amount":
            for a in changed:
                if a.get("action") == "dispense":
                    a["amount"] = self.new
        if not hit:
            raise EditError(f"the subtask has no {self.action} whose {self.key} could be set")
        text = _substitute(step.text, self.key, self.old, self.new)
        if text is None or len(changed) != len(self.actions):
            rendered = compose.render(changed)
            if len(rendered) != 1:
                raise EditError("the changed subtask cannot be written as one sentence")
            text = rendered[0][0]
        step.text, step.note = text, self.note
        origin = ValueOrigin.by_note(self.note)
        if step.items:
            step.items = tuple(
                Item(body=_public(a), source=it.source,
                     values={**dict(it.values), **({self.key: origin} if a.get("action") == self.action or
                                                   (self.action == "aspirate" and a.get("action") == "dispense") else {})},
                     added_by=it.added_by)
                for a, it in zip(changed, step.items, strict=False))
        if self.key == "time" and self.action in ("set_centrifuge", "set_device"):
            device = "centrifuge" if self.action == "set_centrifuge" else next(
                (str(a.get("device")) for a in changed if a.get("action") == "set_device"), "")
            _retime_wait(draft, step.id, device, self.new, self.note)
        return [step.id]

    def to_dict(self, numbers: dict[int, int]) -> dict[str, Any]:
        return {"edit": "set_value", "subtask": numbers.get(self.step), "action": self.action, "key": self.key,
                "from": self.old, "to": self.new}


def _retime_wait(draft: Draft, step_id: int, device: str, time: str, note: int | None) -> None:
    """The run time of a device changed: the wait for that run (the next block's wait_time monitor
    on the device) waits the new time, in its items and its sentence."""
    b, _i = draft.locate(step_id)
    if b + 1 >= len(draft.blocks) or not device:
        return
    block = draft.blocks[b + 1]
    items = list(block.monitor_items or ())
    for k, item in enumerate(items):
        body = item.body
        if body.get("type") != "wait_time" or str(body.get("device") or device) != device:
            continue
        old = str(body.get("time") or "")
        items[k] = Item(body={**dict(body), "time": time}, source=item.source,
                        values={**dict(item.values), "time": ValueOrigin.by_note(note)}, added_by=item.added_by)
        text = _substitute(block.monitor, "time", old, time)
        if text is None:
            spans = compose.duration_spans(block.monitor)
            text = (block.monitor[:spans[0][0]] + compose.human_value("time", time) + block.monitor[spans[0][1]:]
                    if len(spans) == 1 else compose.wait_sentence(device, time))
        block.monitor = text
        block.monitor_items = tuple(items)
        return


_PAIRED = {"set_centrifuge": ("force", "speed", "time"), "set_device": ("temp", "time", "speed", "force", "CO2"),
           "set_incubator": ("temp", "CO2")}


def _substitute(text: str, key: str, old: str | None, new: str) -> str | None:
    """The sentence with the old value replaced by the new one, when the old one is written in it."""
    if not old:
        return None
    for form in {compose.human_value(key, old), old, old.replace("mL", " mL"), old.replace("℃", "°C")}:
        if form and form in text:
            return text.replace(form, compose.human_value(key, new), 1)
    if key in ("object", "place", "target", "source", "diluent", "reagent", "plate", "device", "filter_tool"):
        m = re.search(re.escape(old), text, re.I)
        if m:
            return text[: m.start()] + new + text[m.end():]
    return None


@dataclass
class Move(Edit):
    """Move a step after (or before) another."""

    step: int = 0
    after: int | None = None
    before: int | None = None
    kind = "move"

    def apply(self, draft: Draft) -> list[int]:
        if self.step in (self.after, self.before):
            raise EditError("a step cannot move next to itself")
        moved = draft.step(self.step)
        draft.remove_step(self.step)
        if self.after is not None:
            b, i = draft.locate(self.after)
            _insert_at(draft, b, i + 1, [moved])
        elif self.before is not None:
            b, i = draft.locate(self.before)
            _insert_at(draft, b, i, [moved])
        else:
            raise EditError("no place given for the move")
        moved.note = self.note
        draft.drop_empty_blocks()
        return [moved.id]

    def to_dict(self, numbers: dict[int, int]) -> dict[str, Any]:
        where = {"after": numbers.get(self.after)} if self.after is not None else {"before": numbers.get(self.before)}
        return {"edit": "move", "subtask": numbers.get(self.step), **where}


@dataclass
class AddMonitor(Edit):
    """A condition that must hold before a step: a new block starts there with that condition (or the
    block that already starts there gets it added)."""

    step: int = 0
    sentence: str = ""
    kind = "add_monitor"

    def apply(self, draft: Draft) -> list[int]:
        b, i = draft.locate(self.step)
        block = draft.blocks[b]
        sentence = self.sentence.strip()
        if not sentence.endswith("."):
            sentence += "."
        if i == 0:
            block.monitor = f"{sentence} {block.monitor}".strip()
        else:
            rest = block.steps[i:]
            del block.steps[i:]
            draft.blocks.insert(b + 1, Block(sentence, rest))
        return [self.step]

    def to_dict(self, numbers: dict[int, int]) -> dict[str, Any]:
        return {"edit": "add_monitor", "before": numbers.get(self.step), "condition": self.sentence}
