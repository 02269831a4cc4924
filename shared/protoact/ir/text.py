"""Reading and writing the "Monitor Condition: ... / Subtask N: ..." text format.

Format: each block is one `Monitor Condition: <text>` line followed by one or more
`Subtask <N>: <text>` lines; blocks are separated by one blank line; subtask numbers are global
and increase by one. `parse_ir(text)` followed by `write_ir(...)` reproduces a well-formed file
exactly. With `strict=False` the reader also accepts CRLF line ends, extra blank lines, stray white
space and numbering gaps (LLM output), and `write_ir` then produces the canonical form.
"""

from __future__ import annotations

import re

from protoact.errors import IRSyntaxError
from protoact.ir.model import IntermediateParse, IRBlock, IRSubtask

MONITOR_PREFIX = "Monitor Condition:"
_MONITOR = re.compile(r"^Monitor Condition:\s?(?P<text>.*)$")
_SUBTASK = re.compile(r"^Subtask (?P<num>[0-9]+):\s?(?P<text>.*)$")
_LENIENT_MONITOR = re.compile(r"^\**\s*Monitor(?:ing)? Condition\s*\**\s*[:：]\s*\**\s*(?P<text>.*?)\s*$", re.I)
_LENIENT_SUBTASK = re.compile(r"^\**\s*Subtask\s*(?P<num>[0-9]+)\s*\**\s*[:：.]\s*\**\s*(?P<text>.*?)\s*$", re.I)


def parse_ir(text: str, *, strict: bool = True, source: str | None = None) -> IntermediateParse:
    if strict and "\r" in text:
        raise IRSyntaxError("carriage return found; use LF line ends (or strict=False)", line=text[: text.index("\r")].count("\n") + 1, source=source)
    text = text.replace("\r\n", "\n").replace("\r", "\n")
    if not text.strip():
        raise IRSyntaxError("empty text: no 'Monitor Condition:' block found", line=1, source=source)
    trailing_newline = text.endswith("\n")
    lines = text[:-1].split("\n") if trailing_newline else text.split("\n")
    monitor_re, subtask_re = (_MONITOR, _SUBTASK) if strict else (_LENIENT_MONITOR, _LENIENT_SUBTASK)

    blocks: list[IRBlock] = []
    current_monitor: str | None = None
    current_subs: list[IRSubtask] = []
    expected_number = 1
    blank_run = 0

    def close_block(line_no: int, last: bool = False) -> None:
        nonlocal current_monitor, current_subs
        if current_monitor is None:
            return
        # only the last block may have no subtasks: a protocol can end by waiting ("leave for 5 min")
        if not current_subs and not (last and blocks):
            raise IRSyntaxError("monitor condition has no subtasks", line=line_no, source=source)
        blocks.append(IRBlock(monitor=current_monitor, subtasks=tuple(current_subs)))
        current_monitor, current_subs = None, []

    for line_no, raw in enumerate(lines, start=1):
        line = raw if strict else raw.strip()
        if line == "":
            blank_run += 1
            if strict and (blank_run > 1 or current_monitor is None):
                raise IRSyntaxError("unexpected blank line (blocks are separated by exactly one)", line=line_no, source=source)
            if current_monitor is not None:
                close_block(line_no - 1)
            continue
        previous_blank, blank_run = blank_run, 0
        if m := monitor_re.match(line):
            if current_monitor is not None:
                if strict:
                    raise IRSyntaxError("a new monitor condition must follow a blank line", line=line_no, source=source)
                close_block(line_no - 1)
            if strict and blocks and not previous_blank:
                raise IRSyntaxError("a new monitor condition must follow a blank line", line=line_no, source=source)
            body = m.group("text")
            if not body.strip():
                raise IRSyntaxError("empty monitor condition", line=line_no, source=source)
            current_monitor = body
            continue
        if s := subtask_re.match(line):
            if current_monitor is None:
                raise IRSyntaxError("subtask before any monitor condition", line=line_no, source=source)
            number = int(s.group("num"))
            if strict and number != expected_number:
                raise IRSyntaxError(f"subtask number {number}, expected {expected_number} (numbering is global)", line=line_no, source=source)
            if not s.group("text").strip():
                raise IRSyntaxError("empty subtask", line=line_no, source=source)
            current_subs.append(IRSubtask(number=number, text=s.group("text")))
            expected_number = number + 1
            continue
        if strict:
            raise IRSyntaxError(f"expected 'Monitor Condition:' or 'Subtask N:', got {raw[:60]!r}", line=line_no, source=source)
        # Lenient mode: a continuation line belongs to the previous item; anything before the first
        # block (an LLM's preamble) is dropped.
        if current_subs:
            last = current_subs[-1]
            current_subs[-1] = IRSubtask(last.number, f"{last.text} {line}")
        elif current_monitor is not None:
            current_monitor = f"{current_monitor} {line}"
    close_block(len(lines), last=True)
    if not blocks:
        raise IRSyntaxError("no 'Monitor Condition:' block found", line=1, source=source)
    parse = IntermediateParse(blocks=tuple(blocks), trailing_newline=trailing_newline)
    return parse if strict else parse.renumbered()


def write_ir(parse: IntermediateParse) -> str:
    chunks = []
    for block in parse.blocks:
        lines = [f"{MONITOR_PREFIX} {block.monitor}"]
        lines.extend(f"Subtask {sub.number}: {sub.text}" for sub in block.subtasks)
        chunks.append("\n".join(lines))
    return "\n\n".join(chunks) + ("\n" if parse.trailing_newline else "")
