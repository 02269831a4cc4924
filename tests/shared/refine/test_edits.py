"""The edit language on a working copy of a parse, and the sentences new subtasks are written in."""

from __future__ import annotations

import pytest
from protoact.ir import IntermediateParse, write_ir
from protoact.provenance import Item, Origin, ValueOrigin
from protoact.refine import compose
from protoact.refine.draft import Draft
from protoact.refine.edits import AddMonitor, Insert, Move, Remove, Repeat, Replace, SetValue, Split

Y0 = IntermediateParse.from_lists([
    ("PBS and a culture dish are available.", [
        "Use a pipette to aspirate 2 mL of PBS and dispense it into the culture dish.",
        "Gently shake the culture dish.",
        "Use a pipette to aspirate the PBS from the culture dish and dispense it into the waste container.",
        "Repeat Subtasks 1–3 for a total of two times.",
        "Use a pipette to transfer all the cell suspension from the culture dish into the centrifuge tube.",
        "Place the centrifuge tube into the centrifuge.",
        "Set the centrifuge to 300 × g for 5 min using the control panel.",
        "Start the centrifuge."]),
    ("The centrifuge has completed the 5 min centrifugation.", [
        "Remove the centrifuge tube from the centrifuge and place it in the workspace.",
        "Use a pipette to aspirate the supernatant from the centrifuge tube and dispense it into the waste container."]),
])


def _draft() -> Draft:
    return Draft.from_ir(Y0)


def _names(draft: Draft) -> list[str]:
    return [a.name for a in compose.view(draft).acts]


def _id(draft: Draft, number: int) -> int:
    step = draft.by_origin(number)
    assert step is not None
    return step.id


def test_insert_after_a_device_run_goes_after_its_wait():
    d = _draft()
    Insert(1, actions=[{"action": "shake", "object": "centrifuge tube"}], after=_id(d, 8)).apply(d)
    ir = d.to_ir()
    assert ir.blocks[1].subtasks[0].text == "Gently shake the centrifuge tube."
    assert _names(d)[:9] == ["aspirate", "dispense", "shake", "discard_medium", "repeat", "transfer_liquid",
                             "put_into_centrifuge", "set_centrifuge", "start_device"]


def test_inserted_device_run_opens_a_block_that_waits_for_it():
    d = _draft()
    run = [{"action": "put_into_centrifuge", "object": "centrifuge tube"},
           {"action": "set_centrifuge", "force": "200g", "time": "3min"},
           {"action": "start_device", "device": "centrifuge"},
           {"action": "take_out_centrifuge", "object": "centrifuge tube"}]
    Insert(2, actions=run, after=_id(d, 10)).apply(d)
    ir = d.to_ir()
    assert ir.blocks[-1].monitor == "The centrifuge has completed the 3 min centrifugation."
    view = compose.view(d)
    assert view.monitors[-1][0] == {"type": "wait_time", "time": "3min", "device": "centrifuge"}
    new = [s for s in d.steps() if s.note == 2]
    assert len(new) == 4 and all(i.added_by == ValueOrigin.by_note(2) for s in new for i in s.items or ())


def test_repeat_is_added_or_corrected_and_follows_the_numbers():
    d = _draft()
    Insert(1, actions=[{"action": "microscopic_observe", "object": "culture dish"}], before=_id(d, 1)).apply(d)
    text = write_ir(d.to_ir())
    assert "Repeat Subtasks 2–4 for a total of two times." in text
    Repeat(2, first=_id(d, 1), last=_id(d, 3), total=3, existing=_id(d, 4), back="aspirate").apply(d)
    assert "Repeat Subtasks 2–4 for a total of three times." in write_ir(d.to_ir())
    assert [a.body for a in compose.view(d).acts if a.name == "repeat"] == [{"action": "repeat", "back": "aspirate", "count": "2"}]


def test_remove_whole_step_or_one_action_of_it():
    d = _draft()
    Remove(1, step=_id(d, 2)).apply(d)
    assert "shake" not in _names(d)
    assert "Repeat Subtasks 1–2 for a total of two times." in write_ir(d.to_ir())
    d = _draft()
    step = d.step(_id(d, 1))
    step.items = (Item({"action": "aspirate", "object": "PBS", "amount": "2mL"}), Item({"action": "dispense", "place": "culture dish", "amount": "2mL"}))
    Remove(1, step=step.id, actions=["dispense"]).apply(d)
    assert d.steps()[0].text == "Use a pipette to aspirate 2 mL of PBS."


def test_replace_expands_one_step_into_a_listed_sequence():
    d = _draft()
    Replace(3, steps=[_id(d, 2)], actions=[{"action": "shake", "object": "culture dish"},
                                             {"action": "resuspension", "object": "culture dish"}]).apply(d)
    assert _names(d)[2:5] == ["shake", "resuspension", "discard_medium"]


def test_split_makes_one_subtask_per_part():
    d = _draft()
    Split(1, step=_id(d, 1), parts=[[{"action": "aspirate", "object": "PBS", "amount": "2mL"},
                                      {"action": "dispense", "place": "culture dish", "amount": "2mL"}],
                                     [{"action": "shake", "object": "culture dish"}]]).apply(d)
    texts = [s.text for s in d.steps()]
    assert texts[:3] == ["Use a pipette to aspirate 2 mL of PBS and dispense it into the culture dish.",
                         "Gently shake the culture dish.", "Gently shake the culture dish."]


def test_set_value_rewrites_the_sentence_and_marks_the_value_as_the_notes():
    d = _draft()
    first = d.step(_id(d, 1))
    first.items = (Item({"action": "aspirate", "object": "PBS", "amount": "2mL"}, source=((0, 10),),
                        values={"object": ValueOrigin.text(0, 3), "amount": ValueOrigin.text(4, 8)}),
                   Item({"action": "dispense", "place": "culture dish", "amount": "2mL"}, source=((0, 10),),
                        values={"place": ValueOrigin.text(0, 3), "amount": ValueOrigin.text(4, 8)}))
    actions = [dict(i.body) for i in first.items]
    SetValue(4, step=first.id, action="aspirate", key="amount", old="2mL", new="5mL", actions=actions).apply(d)
    assert first.text == "Use a pipette to aspirate 5 mL of PBS and dispense it into the culture dish."
    assert [i.body["amount"] for i in first.items] == ["5mL", "5mL"]
    assert first.items[0].values["amount"] == ValueOrigin.by_note(4)
    assert first.items[0].values["object"].origin is Origin.TEXT  # what the note left alone keeps its origin


def test_move_and_add_monitor():
    d = _draft()
    Move(1, step=_id(d, 2), after=_id(d, 3)).apply(d)
    assert _names(d)[2:4] == ["discard_medium", "shake"]
    AddMonitor(2, step=_id(d, 5), sentence="The cells have detached").apply(d)
    ir = d.to_ir()
    assert ir.blocks[1].monitor == "The cells have detached."
    assert ir.blocks[1].subtasks[0].text.startswith("Use a pipette to transfer all the cell suspension")


ROUND_TRIP = [
    [{"action": "aspirate", "object": "DMEM", "amount": "3mL"}, {"action": "dispense", "place": "culture dish", "amount": "3mL"}],
    [{"action": "discard_supernatant", "object": "centrifuge tube"}],
    [{"action": "discard_medium", "object": "culture dish"}],
    [{"action": "resuspension", "object": "centrifuge tube"}],
    [{"action": "shake", "object": "culture dish"}],
    [{"action": "put_into_centrifuge", "object": "centrifuge tube"}],
    [{"action": "set_centrifuge", "force": "300g", "time": "5min"}],
    [{"action": "set_centrifuge", "speed": "1000r/min", "time": "5min"}],
    [{"action": "take_out_centrifuge", "object": "centrifuge tube"}],
    [{"action": "put_into_incubator", "object": "culture flask"}],
    [{"action": "set_incubator", "CO2": "5%", "temp": "37℃"}],
    [{"action": "start_device", "device": "incubator"}],
    [{"action": "take_out_incubator", "object": "culture flask"}],
    [{"action": "put_into_device", "device": "water bath", "object": "culture flask"}],
    [{"action": "set_device", "device": "water bath", "temp": "37℃", "time": "30min"}],
    [{"action": "take_out_device", "device": "water bath", "object": "culture flask"}],
    [{"action": "transfer", "object": "culture dish", "source": "workspace", "target": "microscopic observation area"},
     {"action": "microscopic_observe", "object": "culture dish"}],
    [{"action": "transfer_liquid", "source": "culture dish", "target": "centrifuge tube"}],
    [{"action": "cell_dilution", "target": "centrifuge tube", "diluent": "DMEM", "density": "1×10^5 cell/mL"}],
    [{"action": "cell_seed", "source": "centrifuge tube", "plate": "culture flask", "volume": "2mL"}],
    [{"action": "count_cells_trypan_blue", "source": "centrifuge tube"}],
    [{"action": "measure_cell_viability", "object": "96-well plate", "wavelength": "450nm"}],
]


@pytest.mark.parametrize("actions", ROUND_TRIP, ids=[a[-1]["action"] for a in ROUND_TRIP])
def test_new_subtasks_read_back_as_the_actions_they_were_written_for(actions):
    """What compose writes, the parser's reader reads back (until ActSchema reads items only)."""
    d = _draft()
    Insert(1, actions=actions, after=_id(d, 10)).apply(d)
    view = compose.view(d)
    new = [a.body for a in view.acts if d.step(a.step).note == 1]
    assert new == actions


def test_setting_a_run_time_also_sets_the_wait_for_that_run():
    d = _draft()
    spin = d.step(_id(d, 7))
    spin.items = (Item({"action": "set_centrifuge", "force": "300g", "time": "5min"}, source=((0, 10),),
                       values={"force": ValueOrigin.text(0, 4), "time": ValueOrigin.text(5, 9)}),)
    d.blocks[1].monitor_items = (Item({"type": "wait_time", "time": "5min", "device": "centrifuge"}, source=((0, 10),),
                                      values={"time": ValueOrigin.text(5, 9)}),)
    SetValue(2, step=spin.id, action="set_centrifuge", key="time", old="5min", new="12min",
             actions=[dict(i.body) for i in spin.items]).apply(d)
    wait = d.blocks[1].monitor_items[0]
    assert wait.body["time"] == "12min" and wait.values["time"] == ValueOrigin.by_note(2)
    assert "12 min" in d.blocks[1].monitor and "5 min" not in d.blocks[1].monitor
