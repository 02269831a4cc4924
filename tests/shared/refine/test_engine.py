"""Honest accounting: each outcome is reported only when the revised parse shows it."""

from __future__ import annotations

from dataclasses import dataclass

from protoact.ir import write_ir
from protoact.pipeline.types import Note, NoteAccount, NoteOutcome, parse_notes
from protoact.provenance import Origin
from protoact.refine import refine_notes
from protoact.refine.checks import Clause, Plan, Verdict
from protoact.refine.draft import Draft
from protoact.refine.edits import Insert
from protoact.refine.engine import run_note
from protoact.refine.reader import NotePlan

# A protocol written for these tests.
PROTOCOL = """1. Take the T25 flask out of the incubator and remove the spent medium.
2. Add 2 mL of DPBS, swirl the flask and take the DPBS off.
3. Collect the cell suspension into a 15 mL centrifuge tube and centrifuge at 250 × g for 4 min.
4. Discard the supernatant, then resuspend the cells in 3 mL of MEM with 10% FBS.
5. Seed 1 mL of the suspension into a new T25 flask and culture it at 37 °C with 5% CO2."""


def _refine(backend, notes: str):
    y0, _, history = backend.parse(PROTOCOL, [])
    y1, accounts, _info, _ = backend.refine(y0, parse_notes(notes), history, PROTOCOL)
    return y0, y1, {a.number: a for a in accounts}


def _actions(backend, ir):
    program, _ = backend.to_program(ir)
    return [a for st in program["stages"] for a in st["subtasks"]]


def test_applied_only_with_the_edit_made_and_the_condition_holding(backend):
    y0, y1, acc = _refine(backend, "1. After the supernatant is discarded, gently shake the 15 mL centrifuge tube.")
    a = acc[1]
    assert a.outcome == NoteOutcome.APPLIED
    assert a.edits and a.edits[0]["edit"] == "insert"
    actions = [x["action"] for x in _actions(backend, y1)]
    k = actions.index("discard_supernatant")
    assert actions[k + 1] == "shake"
    assert "shake" not in [x["action"] for x in _actions(backend, y0)][k:k + 2]
    # the new subtask says where it came from: the note
    new = [s for _, s in y1.iter_subtasks() if s.number in a.subtasks and s.items]
    assert new and all(i.added_by is not None and i.added_by.origin is Origin.NOTE and i.added_by.note == 1
                       for s in new for i in s.items)
    assert all(v.note == 1 for s in new for i in s.items for v in i.values.values())


def test_already_satisfied_only_with_evidence_and_nothing_changed(backend):
    y0, y1, acc = _refine(backend, "1. The supernatant has to be discarded after the centrifugation.")
    a = acc[1]
    assert a.outcome == NoteOutcome.ALREADY_SATISFIED
    assert write_ir(y1) == write_ir(y0)
    assert a.evidence and a.evidence[0]["subtasks"] == a.subtasks
    texts = {s.number: s.text for _, s in y1.iter_subtasks()}
    assert any("supernatant" in texts[n] for n in a.subtasks)


def test_partially_applied_says_what_was_done_and_what_is_left(backend):
    _, y1, acc = _refine(backend, "1. After the supernatant is discarded, shake the 15 mL centrifuge tube "
                                  "and count the cells with a flow cytometer.")
    a = acc[1]
    assert a.outcome == NoteOutcome.PARTIALLY_APPLIED
    assert a.edits and any("flow cytometer" in left for left in a.left)
    assert "shake" in [x["action"] for x in _actions(backend, y1)]


@dataclass
class _EditThatMissesItsCheck(Clause):
    """A clause whose edit does not bring about what it checks."""

    def check(self, draft, view, env):
        return Verdict(any(a.name == "measure_cell_viability" for a in view.acts), detail="no measurement")

    def plan(self, draft, view, env):
        return Plan([Insert(env.note, actions=[{"action": "shake", "object": "T25 flask"}], block=0)])


def test_a_note_whose_edit_does_not_meet_it_is_never_reported_applied(backend):
    y0, _, _ = backend.parse(PROTOCOL, [])
    draft = Draft.from_ir(y0)
    run, kept = run_note(Note(1, "measure it"), draft, PROTOCOL,
                         reader=lambda note, protocol: NotePlan(clauses=[_EditThatMissesItsCheck(text="measure it")]))
    assert run.outcome == NoteOutcome.NOT_APPLIED
    assert "still does not meet" in run.reason
    assert write_ir(kept.to_ir()) == write_ir(y0)


def test_a_value_neither_note_nor_parse_gives_is_not_made_up(backend):
    protocol = "1. Add 2 mL of PBS to the culture dish and swirl it.\n2. Remove the PBS."
    y0, _, history = backend.parse(protocol, [])
    _, accounts, _, _ = backend.refine(y0, [Note(1, "After the PBS is removed, centrifuge the dish contents.")], history, protocol)
    assert accounts[0].outcome == NoteOutcome.NOT_APPLIED
    assert "force or speed" in accounts[0].reason


def test_bad_notes_are_not_applied_with_the_reason_and_the_rest_is_processed(backend):
    good = "After the supernatant is discarded, gently shake the 15 mL centrifuge tube."
    notes = [Note(1, ""), Note(2, "In step 9 the cells must be counted."),
             Note(3, "Nach dem Zentrifugieren muss der Überstand verworfen werden."),
             Note(4, "Centrifuge at 400 x g, not 250 x g."), Note(5, good)]
    y0, _, history = backend.parse(PROTOCOL, [])
    y1, accounts, _, _ = backend.refine(y0, notes, history, PROTOCOL)
    by = {a.number: a for a in accounts}
    assert [by[n].outcome for n in (1, 2, 3, 4)] == [NoteOutcome.NOT_APPLIED] * 4
    assert "empty" in by[1].reason and "no step 9" in by[2].reason
    assert "English" in by[3].reason and "contradicts the protocol" in by[4].reason
    assert by[5].outcome == NoteOutcome.APPLIED
    alone, _, _, _ = backend.refine(y0, [Note(5, good)], history, PROTOCOL)
    assert write_ir(y1) == write_ir(alone)


def test_subtask_numbers_refer_to_the_revision_the_reviewer_saw(backend):
    y0, _, history = backend.parse(PROTOCOL, [])
    texts0 = {s.number: s.text for _, s in y0.iter_subtasks()}
    shake = next(n for n, t in texts0.items() if t.startswith("Gently shake"))
    notes = [Note(1, "After the spent medium is removed, observe the cells in the T25 flask under a microscope."),
             Note(2, f"Delete subtask {shake}.")]
    y1, accounts, _, _ = backend.refine(y0, notes, history, PROTOCOL)
    assert [a.outcome for a in accounts] == [NoteOutcome.APPLIED, NoteOutcome.NOT_APPLIED]
    texts1 = [s.text for _, s in y1.iter_subtasks()]
    assert sum(1 for t in texts1 if "microscope" in t) == 1
    # subtask {shake} is still the swirl the reviewer saw (which the protocol asks for), not the
    # subtask that moved into its number
    assert "contradicts the protocol" in accounts[1].reason and "swirl" in accounts[1].reason
    assert texts0[shake] in texts1


def test_repeat_lines_follow_insertions(backend):
    protocol = "1. Rinse the culture dish three times with 2 mL of PBS.\n2. Add 1 mL of trypsin."
    y0, _, history = backend.parse(protocol, [])
    assert any(s.text.startswith("Repeat Subtasks") for _, s in y0.iter_subtasks())
    y1, accounts, _, _ = backend.refine(y0, [Note(1, "Before the first rinse, observe the cells in the culture dish under a microscope.")],
                                        history, protocol)
    assert accounts[0].outcome == NoteOutcome.APPLIED
    subs = [s for _, s in y1.iter_subtasks()]
    rep = next(s for s in subs if s.text.startswith("Repeat Subtasks"))
    first = int(rep.text.split()[2].split("–")[0])
    assert subs[first - 1].text.startswith("Use a pipette to aspirate 2 mL of PBS")


def test_account_dicts_stay_readable_both_ways():
    old = {"number": 1, "text": "x", "outcome": "applied", "subtasks": [3], "reason": "r"}
    a = NoteAccount.from_dict(old)
    assert a.evidence == [] and a.edits == [] and a.left == []
    new = NoteAccount(2, "y", NoteOutcome.PARTIALLY_APPLIED, [4], "done; left", evidence=[{"check": "c", "holds": "h", "subtasks": [4]}],
                      edits=[{"edit": "insert", "after": 3}], left=["the rest"])
    assert NoteAccount.from_dict(new.to_dict()) == new
    assert NoteAccount.from_dict({**new.to_dict(), "added_later": 1}) == new


def test_every_note_gets_one_account(backend):
    y0, _, _ = backend.parse(PROTOCOL, [])
    notes = [Note(n, t) for n, t in enumerate(["Swirl the flask.", "", "Please sing to the cells."], start=1)]
    _, accounts, warnings = refine_notes(y0, notes, PROTOCOL)
    assert [a.number for a in accounts] == [1, 2, 3]
    assert all(a.reason for a in accounts)
    assert any("note 3" in w for w in warnings)
