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


def test_medium_replacement_on_day_n_already_written_is_satisfied_not_duplicated():
    from protoact.ir import write_ir
    from protoact.pipeline.rules import RulesBackend
    from protoact.pipeline.types import Note

    b = RulesBackend()
    y0, _, hist = b.parse("1. Seed the cells into a T25 flask and culture them at 37°C with 5% CO₂ for 6 days. "
                          "Replace the culture medium on Day 2.", [])
    note = Note(1, "The culture medium must be replaced on Day 2, and the flask returned to the incubator.")
    y1, accounts, _, _ = b.refine(y0, [note], hist, "")
    assert accounts[0].outcome == "already_satisfied" and accounts[0].subtasks
    assert write_ir(y1) == write_ir(y0)


def _refine(protocol: str, note_text: str):
    from protoact.ir import write_ir
    from protoact.pipeline.rules import RulesBackend
    from protoact.pipeline.types import Note

    b = RulesBackend()
    y0, _, hist = b.parse(protocol, [])
    y1, accounts, _, _ = b.refine(y0, [Note(1, note_text)], hist, protocol)
    return write_ir(y0), write_ir(y1), accounts[0]


def test_filtrate_collection_note_moves_the_strainer_and_drops_the_extra_transfer():
    y0, y1, acc = _refine("1. Filter the cell suspension through a 30 μm strainer. Transfer the filtrate into a 15 mL centrifuge tube. "
                          "Centrifuge at 300 × g for 5 min.",
                          "The filtrate obtained through the 30 μm strainer must be collected in a 15 mL centrifuge tube.")
    assert acc.outcome == "applied" and acc.subtasks
    assert "on the 15 mL centrifuge tube." in y1
    assert "into the 15 mL centrifuge tube" not in y1.split("Install")[1].split("Place")[0] or y1.count("transfer all") < y0.count("transfer all")


def test_transfer_route_note_evidence_or_source_fix():
    protocol = "1. Cut the tissue into 1 mm³ pieces. Transfer the tissue pieces into a 15 mL tube. Add 2 mL of trypsin."
    y0, y1, acc = _refine(protocol, "The tissue pieces must be transferred from the glass dish into the 15 mL tube.")
    assert acc.outcome == "applied" and "from the glass dish into the 15 mL tube" in y1
    y0, y1, acc = _refine(protocol.replace("Transfer the tissue pieces into", "Transfer the tissue pieces from the glass dish into"),
                          "The tissue pieces must be transferred from the glass dish into the 15 mL tube.")
    assert acc.outcome == "already_satisfied" and acc.subtasks and y0 == y1
