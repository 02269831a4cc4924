"""What the parse page computes from stored rows (pure functions, no server)."""

from __future__ import annotations

from protoact_api.ui.views import describe_origin, diff_lines, outline, status_counts, text_blocks

TEXT = "Rinse twice with 3 mL PBS. Label the rack. Shake it until it feels done."


def test_text_blocks_cut_at_sentences_sources_and_values_and_keep_every_character():
    sentences = [{"span": [0, 26], "status": "mapped", "items": ["/stages/0/subtasks/0"]},
                 {"span": [27, 42], "status": "not_procedural", "reason": "labelling"},
                 {"span": [43, 200], "status": "not_understood", "reason": "no end point"}]  # past the end: clipped
    trace = [{"path": "/stages/0/subtasks/0", "source": [[6, 25]],
              "values": {"amount": {"origin": "text", "span": [17, 21]}, "object": {"origin": "convention",
                                                                                     "convention": "x"}}},
             {"path": "/stages/0/subtasks/1", "source": [[-5, 3], [900, 950]], "values": {}}]
    blocks = text_blocks(TEXT, sentences, trace)
    assert "".join(b.text for b in blocks) == TEXT
    assert [(b.status, b.number) for b in blocks] == [("mapped", 1), (None, None), ("not_procedural", 2),
                                                      (None, None), ("not_understood", 3)]
    first = blocks[0]
    assert first.items == ["/stages/0/subtasks/0"]
    by_text = {s.text: s for s in first.segments}
    assert by_text["Rin"].items == ["/stages/0/subtasks/1"]  # a negative start is clipped to 0
    assert by_text["3 mL"].items == ["/stages/0/subtasks/0"] and by_text["3 mL"].values == ["/stages/0/subtasks/0"]
    assert by_text["Rinse twice with 3 mL PBS"[6:17]].values == []
    assert blocks[4].reason == "no end point" and blocks[4].text.endswith("done.")


def test_overlapping_sentence_records_give_each_character_to_the_first():
    blocks = text_blocks("abcdefghij", [{"span": [0, 6], "status": "mapped"}, {"span": [4, 10], "status": "unsupported"}],
                         [])
    assert [(b.status, b.text) for b in blocks] == [("mapped", "abcdef"), ("unsupported", "ghij")]


def test_no_records_leave_the_text_as_one_plain_block():
    blocks = text_blocks(TEXT, [], [])
    assert len(blocks) == 1 and blocks[0].status is None and blocks[0].text == TEXT


def test_outline_gives_origins_and_places_validation_problems_at_their_item():
    program = {"stages": [{"monitor": [{"type": "resource_ready", "prepare": "PBS"}],
                           "subtasks": [{"action": "aspirate", "object": "PBS", "amount": "3mL"},
                                        {"action": "teleport"}]}]}
    trace = [{"path": "/stages/0/subtasks/0", "source": [[0, 26]],
              "values": {"amount": {"origin": "text", "span": [17, 21]}, "object": {"origin": "note", "note": 2}}},
             {"path": "/stages/0/monitor/0", "source": [], "values": {"prepare": {"origin": "reference",
                                                                                   "reference": "kb:7"}},
              "added_by": {"origin": "convention", "convention": "biop2e"}}]
    violations = [{"pointer": "/stages/0/subtasks/1/action", "message": "unknown action 'teleport'"},
                  {"pointer": "/stages/0/monitor", "message": "stage problem"},
                  {"pointer": "", "message": "top-level problem"}]
    stages, loose = outline(program, trace, TEXT, violations)
    (stage,) = stages
    aspirate, teleport = stage.subtasks
    assert {p.key: (p.origin, p.origin_label) for p in aspirate.params} == {
        "object": ("note", "reviewer note 2"), "amount": ("text", "protocol text: “3 mL”")}
    assert aspirate.quotes == ["Rinse twice with 3 mL PBS."] and aspirate.traced
    assert teleport.problems == ["action: unknown action 'teleport'"] and not teleport.traced
    assert teleport.params == [] and aspirate.problems == []
    (monitor,) = stage.monitors
    assert monitor.params[0].origin_label == "knowledge-base reference: kb:7"
    assert monitor.added_by == "convention: biop2e"
    assert stage.problems == ["monitor: stage problem"] and loose == ["/: top-level problem"]


def test_origins_that_are_missing_or_malformed_are_said_so():
    assert describe_origin(None, TEXT) == ("unrecorded", "origin not recorded")
    assert describe_origin({"origin": "note", "note": None}, TEXT)[1] == "a reviewer's direct edit"
    assert describe_origin({"origin": "text", "span": [500, 600]}, TEXT)[1] == "protocol text (span outside the text)"


def test_status_counts_and_diff_lines():
    assert status_counts([{"status": "mapped"}, {"status": "mapped"}, {"status": "unsupported"}]) == {
        "mapped": 2, "not_procedural": 0, "unsupported": 1, "not_understood": 0}
    kinds = [d.kind for d in diff_lines("--- a\n+++ b\n@@ -1 +1 @@\n-old\n+new\n same")]
    assert kinds == ["file", "file", "hunk", "del", "add", "same"]


def test_a_composite_value_names_the_origin_of_each_part_and_highlights_its_text_parts():
    volume = {"origin": "text", "span": [17, 18], "parts": [{"origin": "text", "span": [17, 18]},
                                                            {"origin": "convention", "convention": "unit-default"}]}
    assert describe_origin(volume, TEXT) == ("mixed", "protocol text: “3”; convention: unit-default")
    blocks = text_blocks(TEXT, [], [{"path": "/stages/0/subtasks/0", "source": [], "values": {"amount": volume}}])
    marked = [s.text for b in blocks for s in b.segments if s.values]
    assert marked == ["3"]
