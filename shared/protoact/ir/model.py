"""The intermediate representation Y: blocks of one monitor condition followed by subtasks."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field, replace


@dataclass(frozen=True)
class IRSubtask:
    number: int
    text: str


@dataclass(frozen=True)
class IRBlock:
    monitor: str
    subtasks: tuple[IRSubtask, ...] = ()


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
                subs.append(replace(sub, number=n))
            blocks.append(replace(block, subtasks=tuple(subs)))
        return replace(self, blocks=tuple(blocks))

    @classmethod
    def from_lists(cls, blocks: list[tuple[str, list[str]]]) -> IntermediateParse:
        """Build from (monitor text, [subtask texts]) pairs, numbering globally."""
        built = tuple(IRBlock(monitor=m, subtasks=tuple(IRSubtask(0, t) for t in subs)) for m, subs in blocks)
        return cls(blocks=built).renumbered()
