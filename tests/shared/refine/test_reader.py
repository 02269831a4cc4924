"""The note reader: addressing, operation names in their forms, counts, quantities, languages."""

from __future__ import annotations

import pytest
from protoact.refine.checks import Absent, Drop, Monitor, Procedure, Rewrite, Sequence, Value
from protoact.refine.reader import inferred_volume, read_note, read_scope


@pytest.mark.parametrize(("text", "steps", "subtasks", "quote"), [
    ("In Step (2), discard the supernatant.", ["2"], [], None),
    ("step b: add PBS", ["b"], [], None),
    ("Steps 3-5 must be done on ice.", ["3", "4", "5"], [], None),
    ("In steps 2 and 4 use DMEM.", ["2", "4"], [], None),
    ("Subtasks 8–10 repeat the wash.", [], [8, 9, 10], None),
    ("subtask 12 and 14 are duplicates", [], [12, 14], None),
    ('"spin it down" means centrifugation', [], [], "spin it down"),
    ("Add 5 mL of medium to the dish.", [], [], None),  # a volume is no step
])
def test_addressing(text, steps, subtasks, quote):
    scope, _ = read_scope(text)
    assert scope.steps == steps and scope.subtasks == subtasks and scope.quote == quote


@pytest.mark.parametrize("text", [
    "Discard the supernatant after the centrifugation.",
    "After the centrifugation the supernatant must be discarded.",
    "The supernatant should be poured off once the spin is over.",
    "After spinning, removal of the supernatant is needed.",
])
def test_one_operation_in_its_forms(text):
    plan = read_note(text)
    seq = next(c for c in plan.clauses if isinstance(c, Sequence))
    assert [w.action for w in seq.wants] == ["discard_supernatant"]
    assert seq.anchor is not None and seq.anchor.run == "centrifuge" and seq.anchor.side == "after"


@pytest.mark.parametrize(("text", "total"), [
    ("Wash the cells three times with PBS.", 3),
    ("Rinse the dish twice with DPBS.", 2),
    ("Wash with PBS, a total of 4 times.", 4),
    ("PBS wash x3.", 3),
])
def test_counts(text, total):
    proc = next(c for c in read_note(text).clauses if isinstance(c, Procedure))
    assert proc.total == total
    assert proc.wants[0].action == "aspirate" and "PBS" in proc.wants[0].slots["object"]


def test_listed_procedure_with_a_repeat_in_the_next_sentence():
    plan = read_note("Each wash should include the following operations: add 5 mL of HBSS, resuspend the cells and "
                     "remove the HBSS. After one cycle, repeat until a total of three washes.")
    assert len(plan.clauses) == 1
    proc = plan.clauses[0]
    assert isinstance(proc, Procedure) and proc.total == 3
    assert [w.action for w in proc.wants] == ["aspirate", "resuspension", "discard_medium"]
    assert proc.wants[0].slots == {"object": "HBSS", "amount": "5mL"}


def test_sequence_across_sentences_and_a_wait_anchor():
    plan = read_note("After 48 h of culture, take the flask out of the incubator and replace the medium. "
                     "Then return the flask to the incubator, set it and start it.")
    seq = plan.clauses[0]
    assert isinstance(seq, Sequence) and seq.anchor is not None and seq.anchor.wait == "48h"
    assert [w.action for w in seq.wants] == ["take_out_incubator", "discard_medium", "aspirate", "put_into_incubator",
                                             "set_incubator", "start_device"]


@pytest.mark.parametrize(("text", "volume"), [
    ("Use collagenase at 1 mL per 0.1 g of tissue; there are 3 g of tissue.", "30mL"),
    ("Digest with 5 mL/g of collagenase for 2 g of tissue.", "10mL"),
])
def test_volume_from_a_ratio(text, volume):
    assert inferred_volume(text)[0] == volume
    value = next(c for c in read_note(text).clauses if isinstance(c, Value))
    assert value.key == "amount" and value.value == volume and "collagenase" in value.want.slots["object"]


def test_kinds_of_request():
    assert isinstance(read_note("The supernatant must not be discarded after the second centrifugation.").clauses[0], Absent)
    assert isinstance(read_note("Please delete subtask 7.").clauses[0], Drop)
    rewrite = read_note('In step 2, "collect and resuspend the cells" should be parsed into two operations: '
                        'adding the medium and resuspending the cells.').clauses[0]
    assert isinstance(rewrite, Rewrite) and rewrite.split and [w.action for w in rewrite.wants] == ["aspirate", "resuspension"]
    wait = read_note("After seeding, let the plate stand for 15 min.").clauses
    assert any(isinstance(c, Monitor) and c.monitor == {"type": "wait_time", "time": "15min"} for c in wait)


@pytest.mark.parametrize(("text", "problem"), [
    ("", "empty"),
    ("   \n ", "empty"),
    ("Nach dem Zentrifugieren den Überstand verwerfen und die Zellen in Medium aufnehmen.", "English"),
    ("离心后弃去上清液。", "English"),
    ("Le surnageant doit être jeté après la centrifugation et les cellules remises dans le milieu.", "English"),
])
def test_notes_that_cannot_be_read(text, problem):
    assert problem in (read_note(text).problem or "")


def test_what_is_not_understood_is_reported_not_dropped():
    plan = read_note("After the spin, discard the supernatant and count the cells with a flow cytometer.")
    assert plan.clauses and any("flow cytometer" in u for u in plan.unread)
    plan = read_note("In step 11 only 800 µl of the supernatant is taken off.")
    assert any("800" in u for u in plan.unread)
