"""A mutable working copy of an intermediate parse that edits operate on.

Every subtask becomes a `Step` with a stable id, so that edits made by one note do not invalidate
the references of the next one (reviewers number subtasks as they saw them in the revision they
reviewed: `Step.origin_number`). "Repeat Subtasks a–b" lines are held as references to step ids and
written with the final numbers, so insertions and removals renumber them.
"""

from __future__ import annotations

import copy
import re
from dataclasses import dataclass, field, replace

from protoact.ir import IntermediateParse, IRBlock, IRSubtask
from protoact.provenance import Item

_REPEAT = re.compile(r"\b(Repeat (?:Subtasks|subtasks|Steps|steps) )(\d+)(\s*(?:[–—-]|to|through)\s*)(\d+)")


@dataclass
class Step:
    id: int
    text: str
    items: tuple[Item, ...] | None = None
    origin_number: int | None = None  # its number in the revision the notes were written against
    repeat: tuple[int, int] | None = None  # (first, last) step ids a "Repeat Subtasks a–b" line names
    note: int | None = None  # the note that added or last changed this step


@dataclass
class Block:
    monitor: str
    steps: list[Step] = field(default_factory=list)
    monitor_items: tuple[Item, ...] | None = None


@dataclass
class Draft:
    blocks: list[Block]
    next_id: int = 1

    @classmethod
    def from_ir(cls, ir: IntermediateParse) -> Draft:
        draft = cls(blocks=[])
        by_number: dict[int, int] = {}
        pending: list[tuple[Step, int, int]] = []
        for block in ir.blocks:
            steps = []
            for sub in block.subtasks:
                step = Step(id=draft.new_id(), text=sub.text, items=sub.items, origin_number=sub.number)
                by_number[sub.number] = step.id
                m = _REPEAT.search(sub.text)
                if m:
                    pending.append((step, int(m.group(2)), int(m.group(4))))
                steps.append(step)
            draft.blocks.append(Block(block.monitor, steps, block.monitor_items))
        for step, first, last in pending:
            if first in by_number and last in by_number:
                step.repeat = (by_number[first], by_number[last])
        return draft

    def new_id(self) -> int:
        self.next_id += 1
        return self.next_id - 1

    def copy(self) -> Draft:
        return copy.deepcopy(self)

    # ------------------------------------------------------------------ reading
    def steps(self) -> list[Step]:
        return [s for b in self.blocks for s in b.steps]

    def order(self) -> dict[int, int]:
        """step id -> position (0-based) in reading order."""
        return {s.id: i for i, s in enumerate(self.steps())}

    def numbers(self) -> dict[int, int]:
        """step id -> subtask number (1-based) in the written parse."""
        return {s.id: i + 1 for i, s in enumerate(self.steps())}

    def locate(self, step_id: int) -> tuple[int, int]:
        for b, block in enumerate(self.blocks):
            for i, s in enumerate(block.steps):
                if s.id == step_id:
                    return b, i
        raise KeyError(step_id)

    def step(self, step_id: int) -> Step:
        b, i = self.locate(step_id)
        return self.blocks[b].steps[i]

    def by_origin(self, number: int) -> Step | None:
        return next((s for s in self.steps() if s.origin_number == number), None)

    # ------------------------------------------------------------------ writing
    def remove_step(self, step_id: int) -> Step:
        b, i = self.locate(step_id)
        order = [s.id for s in self.steps()]
        pos = order.index(step_id)
        removed = self.blocks[b].steps.pop(i)
        for s in self.steps():
            if s.repeat is None:
                continue
            first, last = s.repeat
            if first == step_id:
                first = order[pos + 1] if pos + 1 < len(order) else first
            if last == step_id:
                last = order[pos - 1] if pos > 0 else last
            s.repeat = (first, last)
        return removed

    def drop_empty_blocks(self) -> None:
        last = len(self.blocks) - 1
        self.blocks = [b for k, b in enumerate(self.blocks) if b.steps or (k == last and b.monitor_items)]

    def to_ir(self) -> IntermediateParse:
        numbers = self.numbers()
        blocks = []
        for k, block in enumerate(self.blocks):
            if not block.steps and not (k == len(self.blocks) - 1 and block.monitor_items):
                continue  # (a last block that only waits, with its monitor items, stays: see parse_ir)
            subs = tuple(IRSubtask(numbers[s.id], self._text(s, numbers), s.items) for s in block.steps)
            blocks.append(IRBlock(block.monitor, subs, block.monitor_items))
        return IntermediateParse(blocks=tuple(blocks)).renumbered()

    @staticmethod
    def _text(step: Step, numbers: dict[int, int]) -> str:
        if step.repeat is None or step.repeat[0] not in numbers or step.repeat[1] not in numbers:
            return step.text
        first, last = numbers[step.repeat[0]], numbers[step.repeat[1]]
        return _REPEAT.sub(lambda m: f"{m.group(1)}{first}{m.group(3)}{last}", step.text, count=1)


def with_items(step: Step, items: tuple[Item, ...] | None) -> Step:
    return replace(step, items=items)
