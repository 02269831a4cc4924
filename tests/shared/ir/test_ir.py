import pytest
from protoact.errors import IRSyntaxError
from protoact.ir import IntermediateParse, parse_ir, write_ir

SAMPLE = """Monitor Condition: PBS and a centrifuge tube are available.
Subtask 1: Aspirate 5 mL of PBS and add it to the centrifuge tube.
Subtask 2: Gently shake the centrifuge tube.

Monitor Condition: The centrifuge has completed the 5-min run.
Subtask 3: Remove the centrifuge tube from the centrifuge."""


def test_round_trip_exact_on_sample():
    parse = parse_ir(SAMPLE)
    assert [b.monitor for b in parse.blocks] == ["PBS and a centrifuge tube are available.",
                                                 "The centrifuge has completed the 5-min run."]
    assert [s.number for _, s in parse.iter_subtasks()] == [1, 2, 3]
    assert write_ir(parse) == SAMPLE
    assert write_ir(parse_ir(SAMPLE + "\n")) == SAMPLE + "\n"


def test_round_trip_every_biop2e_annotation(biop2e_dirs):
    for folder in biop2e_dirs:
        text = (folder / "monitor_subtask_annotation.txt").read_text(encoding="utf-8")
        assert write_ir(parse_ir(text)) == text, folder.name


@pytest.mark.parametrize(("text", "line", "fragment"), [
    ("Subtask 1: do it", 1, "before any monitor"),
    ("Monitor Condition: ready\nSubtask 2: do it", 2, "expected 1"),
    ("Monitor Condition: ready\nSubtask 1: a\n\n\nMonitor Condition: b\nSubtask 2: c", 4, "blank line"),
    ("Monitor Condition: ready\nSubtask 1: a\nsome prose", 3, "expected 'Monitor Condition:'"),
    ("Monitor Condition: ready\n\nMonitor Condition: b\nSubtask 1: c", 1, "no subtasks"),
    ("Monitor Condition: a\nSubtask 1: x\nMonitor Condition: b\nSubtask 2: y", 3, "blank line"),
    ("", 1, "no 'Monitor Condition:'"),
])
def test_malformed_text_is_rejected_with_line_numbers(text, line, fragment):
    with pytest.raises(IRSyntaxError) as info:
        parse_ir(text)
    assert info.value.line == line
    assert fragment in str(info.value)


def test_lenient_mode_reads_llm_output_and_renumbers():
    messy = ("Here is the parse:\r\n\r\n**Monitor Condition:** PBS is ready.\r\nSubtask 4: Add PBS.\r\n  continued line\r\n"
             "\r\n\r\nMonitor condition: done\r\nSubtask 9: Shake.\r\n")
    parse = parse_ir(messy, strict=False)
    assert write_ir(parse) == ("Monitor Condition: PBS is ready.\nSubtask 1: Add PBS. continued line\n\n"
                               "Monitor Condition: done\nSubtask 2: Shake.\n")


def test_from_lists_numbers_globally():
    parse = IntermediateParse.from_lists([("a", ["x", "y"]), ("b", ["z"])])
    assert write_ir(parse) == "Monitor Condition: a\nSubtask 1: x\nSubtask 2: y\n\nMonitor Condition: b\nSubtask 3: z"


def test_only_the_last_block_may_end_with_no_subtasks():
    text = "Monitor Condition: PBS is ready.\nSubtask 1: Add PBS.\n\nMonitor Condition: The cells have stood for 5 min."
    parsed = parse_ir(text)
    assert [len(b.subtasks) for b in parsed.blocks] == [1, 0]
    assert write_ir(parsed) == text
    with pytest.raises(IRSyntaxError, match="no subtasks"):
        parse_ir("Monitor Condition: The cells have stood for 5 min.")
