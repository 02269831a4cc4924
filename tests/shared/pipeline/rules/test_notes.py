from protoact.ir import IntermediateParse
from protoact.pipeline.rules import phrasing as ph
from protoact.pipeline.rules.notes import apply_notes
from protoact.pipeline.types import Note, NoteOutcome


def y0():
    return IntermediateParse.from_lists([
        ("HBSS is available.", [ph.add_liquid("1mL", "HBSS", "dish"), ph.shake("dish"), ph.discard_liquid("HBSS", "dish"),
                                ph.repeat(1, 3, 2), ph.transfer_suspension("cell suspension", "dish", "centrifuge tube"),
                                ph.put_into("centrifuge tube", "centrifuge"), ph.set_centrifuge("300g", None, "5min"),
                                ph.start("centrifuge")]),
        ("The centrifuge has completed the 5 min centrifugation.", [ph.take_out("centrifuge tube", "centrifuge"),
                                                                     ph.discard_supernatant("centrifuge tube")]),
        ("Most of the supernatant has been removed from the centrifuge tube.", [ph.add_liquid("3mL", "MEM medium", "centrifuge tube"),
                                                                                 ph.put_into("dish", "incubator"), ph.set_incubator("37℃", "5%"),
                                                                                 ph.start("incubator")]),
        ("The cells have been cultured for 48 h.", [ph.take_out("dish", "incubator")]),
    ])


def test_every_note_gets_an_account():
    notes = [Note(1, "The dish must be washed twice with HBSS; after one cycle the subtasks are repeated until a total of two washes."),
             Note(2, "After the first centrifugation, the supernatant must not be discarded."),
             Note(3, "After 48 h of culture, the culture medium must be replaced and the dish returned to the incubator."),
             Note(4, "Please sing to the cells.")]
    y1, accounts, warnings = apply_notes(y0(), notes, "")
    by = {a.number: a for a in accounts}
    assert set(by) == {1, 2, 3, 4}
    assert by[1].outcome == NoteOutcome.ALREADY_SATISFIED and by[1].subtasks == [4]
    assert by[2].outcome == NoteOutcome.APPLIED
    assert by[3].outcome == NoteOutcome.APPLIED and by[3].subtasks
    assert by[4].outcome == NoteOutcome.NOT_APPLIED and by[4].reason
    texts = [s.text for _, s in y1.iter_subtasks()]
    assert not any("supernatant from the centrifuge tube and dispense it into the waste" in t for t in texts)
    assert any("into the incubator" in t for t in texts[-5:])
    assert any("note 4" in w for w in warnings)


def test_volume_note_rewrites_volume_and_repeat_numbers_survive_insertions():
    notes = [Note(1, "After 48 h of culture, the culture medium must be replaced."),
             Note(2, "In Step 2, 6 mL of MEM medium must be added.")]
    y1, accounts, _ = apply_notes(y0(), notes, "")
    texts = [s.text for _, s in y1.iter_subtasks()]
    assert any("aspirate 6 mL of MEM medium" in t for t in texts)
    assert "Repeat Subtasks 1–3" in texts[3]
