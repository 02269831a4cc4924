"""The intermediate representation Y: blocks of one monitor condition followed by subtasks."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from typing import Any

from protoact.provenance import Item


@dataclass(frozen=True)
class IRSubtask:
    number: int
    text: str
    # The program actions this subtask stands for, with their provenance. None means "not known":
    # the text was written by hand or by an LLM, and ActSchema must read it. Not part of equality:
    # two parses with the same text are the same parse.
    items: tuple[Item, ...] | None = field(default=None, compare=False)


@dataclass(frozen=True)
class IRBlock:
    monitor: str
    subtasks: tuple[IRSubtask, ...] = ()
    # The monitor entries this block's "Monitor Condition" line stands for (None: read the text).
    monitor_items: tuple[Item, ...] | None = field(default=None, compare=False)


@dataclass(frozen=True)
class IntermediateParse:
    blocks: tuple[IRBlock, ...] = ()
    # Kept only so that parse -> write reproduces a file byte for byte.
    trailing_newline: bool = field(default=False, compare=False)

    def iter_subtasks(self) -> Iterator[tuple[int, IRSubtask]]:
        """(block index, subtask) in order."""
        for b, block in enumerate(self.blocks):
            for sub in block.subtasks:
                yield b, sub

    @property
    def subtask_count(self) -> int:
        return sum(len(b.subtasks) for b in self.blocks)

    def renumbered(self) -> IntermediateParse:
        """Number subtasks 1..N globally, in order (after edits insert or remove some)."""
        n = 0
        blocks = []
        for block in self.blocks:
            subs = []
            for sub in block.subtasks:
                n += 1
                subs.append(sub if sub.number == n else replace(sub, number=n))  # frozen: an unchanged one is kept
            blocks.append(block if all(a is b for a, b in zip(subs, block.subtasks)) else replace(block, subtasks=tuple(subs)))
        return replace(self, blocks=tuple(blocks))

    @property
    def fully_itemised(self) -> bool:
        """True when every monitor line and subtask carries its items (ActSchema need read no text)."""
        return all(b.monitor_items is not None and all(s.items is not None for s in b.subtasks) for b in self.blocks)

    def items_to_dict(self) -> list[dict[str, Any]]:
        """The items of every block and subtask, JSON-ready (the text itself is `write_ir`'s job)."""
        return [{"monitor_items": None if b.monitor_items is None else [i.to_dict() for i in b.monitor_items],
                 "subtasks": [None if s.items is None else [i.to_dict() for i in s.items] for s in b.subtasks]}
                for b in self.blocks]

    def with_items(self, data: list[dict[str, Any]] | None) -> IntermediateParse:
        """This parse with the items of `items_to_dict` put back. Items that no longer fit the shape
        (a block or subtask count that differs) are dropped, so the text is read instead."""
        if not data or len(data) != len(self.blocks):
            return self
        blocks = []
        for block, bd in zip(self.blocks, data, strict=True):
            subs_d = bd.get("subtasks") or []
            if len(subs_d) != len(block.subtasks):
                return self
            mon = bd.get("monitor_items")
            subs = tuple(replace(s, items=None if d is None else tuple(Item.from_dict(i) for i in d))
                         for s, d in zip(block.subtasks, subs_d, strict=True))
            blocks.append(replace(block, subtasks=subs,
                                  monitor_items=None if mon is None else tuple(Item.from_dict(i) for i in mon)))
        return replace(self, blocks=tuple(blocks))

    @classmethod
    def from_lists(cls, blocks: list[tuple[str, list[str]]]) -> IntermediateParse:
        """Build from (monitor text, [subtask texts]) pairs, numbering globally."""
        built = tuple(IRBlock(monitor=m, subtasks=tuple(IRSubtask(0, t) for t in subs)) for m, subs in blocks)
        return cls(blocks=built).renumbered()
