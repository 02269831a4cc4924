import pytest
from protoact.action_space import validate_program
from protoact.ir import IntermediateParse
from protoact.pipeline.rules import phrasing as ph
from protoact.pipeline.rules.mapper import MapperState, Sub, ir_to_program, map_monitor, map_subtask


def one(text: str, state: MapperState | None = None, monitor: str = "") -> list[dict]:
    actions, _ = map_subtask(Sub(1, text, text.lower(), monitor), state or MapperState())
    return actions


def names(text: str, state: MapperState | None = None) -> list[str]:
    return [a["action"] for a in one(text, state)]


@pytest.mark.parametrize("text, expected", [
    (ph.add_liquid("3mL", "HBSS", "T25 flask"), ["aspirate", "dispense"]),
    (ph.shake("T25 flask"), ["shake"]),
    (ph.discard_liquid("HBSS", "T25 flask"), ["discard_medium"]),
    (ph.discard_supernatant("centrifuge tube"), ["discard_supernatant"]),
    (ph.transfer_suspension("cell suspension", "T25 flask", "centrifuge tube"), ["transfer_liquid"]),
    (ph.resuspend("centrifuge tube"), ["resuspension"]),
    (ph.put_into("centrifuge tube", "centrifuge"), ["put_into_centrifuge"]),
    (ph.set_centrifuge("250g", None, "4min"), ["set_centrifuge"]),
    (ph.start("centrifuge"), ["start_device"]),
    (ph.take_out("centrifuge tube", "centrifuge"), ["take_out_centrifuge"]),
    (ph.put_into("T25 flask", "incubator"), ["put_into_incubator"]),
    (ph.set_incubator("37℃", "5%"), ["set_incubator"]),
    (ph.take_out("T25 flask", "incubator"), ["take_out_incubator"]),
    (ph.put_into("bottle", "water bath"), ["put_into_device"]),
    (ph.set_device("water bath", ["37°C", "20 min"]), ["set_device"]),
    (ph.observe("T25 flask"), ["microscopic_observe"]),
    (ph.add_to_wells("20μL", "MTT solution", "24-well plate"), ["add_reagent_to_plate"]),
    (ph.measure("570nm", "24-well plate"), ["measure_cell_viability"]),
    (ph.cut("kidney", "2mm³"), ["cut_in_piece"]),
    (ph.dilute("RPMI medium", "centrifuge tube", "1×10^5 cell/mL"), ["cell_dilution"]),
    (ph.seed("500μL", "centrifuge tube", "24-well plate", True), ["cell_seed"]),
    (ph.transfer_solid("kidney pieces", "petri dish", "conical tube"), ["transfer"]),
])
def test_canonical_phrasing_maps_to_its_primitive(text, expected):
    assert names(text) == expected


def test_parameters_are_extracted_with_units():
    a = one("Set the centrifuge to 1200 rpm for 3 min using the control panel.")[0]
    assert a == {"action": "set_centrifuge", "speed": "1200r/min", "time": "3min"}
    add = one("Use a pipette to aspirate 7 mL of HBSS and dispense it into the T75 flask.")
    assert add[0] == {"action": "aspirate", "object": "HBSS", "amount": "7mL"}
    assert add[1] == {"action": "dispense", "place": "T75 flask", "amount": "7mL"}


def test_default_volume_is_two_millilitres():
    add = one("Use a pipette to aspirate HEPES buffer and dispense it into the culture dish.")
    assert add[0]["amount"] == "2mL"


def test_repeat_points_back_to_first_action_and_counts_extra_passes():
    ir = IntermediateParse.from_lists([("HBSS is available.", [
        ph.add_liquid("1mL", "HBSS", "dish"), ph.shake("dish"), ph.discard_liquid("HBSS", "dish"),
        ph.repeat(1, 3, 3)])])
    program, _, _ = ir_to_program(ir)
    assert program["stages"][0]["subtasks"][-1] == {"action": "repeat", "back": "aspirate", "count": "2"}
    assert validate_program(program) == []


def test_counting_sequence_collapses_to_one_action():
    ir = IntermediateParse.from_lists([("Trypan blue solution is available.", ph.counting("conical tube"))])
    program, _, _ = ir_to_program(ir)
    assert program["stages"][0]["subtasks"] == [{"action": "count_cells_trypan_blue", "source": "conical tube"}]


def test_filtration_collapses_and_rinse_targets_inner_surface():
    ir = IntermediateParse.from_lists([
        ("A 70 μm strainer and a centrifuge tube are available.",
         [ph.install_filter("70 μm strainer", "centrifuge tube"), ph.aspirate_suspension("beaker"),
          ph.filter_dropwise("70 μm strainer")]),
        ("Most of the cell suspension has been filtered.",
         [ph.aspirate_only("2mL", "HBSS"), ph.rinse_filter("70 μm strainer")])])
    program, _, _ = ir_to_program(ir)
    first = program["stages"][0]["subtasks"]
    assert first == [{"action": "filter_cell_suspension", "source": "beaker", "filter_tool": "70μm strainer",
                      "target": "centrifuge tube"}]
    assert program["stages"][1]["subtasks"][-1]["place"] == "the inner surface of 70μm strainer"


def test_monitor_rules():
    m = map_monitor("The centrifuge has completed the 4 min centrifugation.", "centrifuge")
    assert m == [{"type": "wait_time", "time": "4min", "device": "centrifuge"}]
    m = map_monitor("Most of the HBSS has been removed from the dish. Trypsin and a new flask are available.", None)
    assert m[0] == {"type": "visual_state", "observe": "HBSS removed"}
    assert m[1] == {"type": "resource_ready", "prepare": "trypsin, new flask"}
    m = map_monitor("The tissue has been allowed to stand for 10 min.", None)
    assert m == [{"type": "wait_time", "time": "10min"}]


def test_gold_style_phrasing_is_understood():
    # Phrasings in the style of hand-written annotations (written for this test, not copied).
    assert names("With the tip under the surface, gently press and release the plunger, repeating the pipetting 3–5 times to resuspend the pellet.") == ["resuspension"]
    assert names("Replace the pipette tip. Use a pipette to aspirate all the supernatant from the first centrifuge tube and transfer it into a second centrifuge tube.") == ["transfer_liquid"]
    assert names("Seat the 15 mL tube in a rotor position of the centrifuge.") == ["put_into_centrifuge"]


def test_unrecognised_subtask_is_reported_not_crashed():
    ir = IntermediateParse.from_lists([("Ready.", ["Sing a song to the cells."])])
    program, warnings, stats = ir_to_program(ir)
    assert stats["unrecognised_subtasks"] == [1] and warnings
