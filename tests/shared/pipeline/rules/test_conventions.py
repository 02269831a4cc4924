"""Convention rules added in the second round, each on synthetic protocol text."""

from protoact.action_space import validate_program
from protoact.ir import parse_ir, write_ir
from protoact.pipeline.rules import RulesBackend
from protoact.pipeline.rules.clauses import is_state_condition, split_clauses
from protoact.pipeline.rules.mapper import ir_to_program


def y0_text(protocol: str) -> str:
    y0, _, _ = RulesBackend().parse(protocol, [])
    return write_ir(y0)


def actions(protocol: str) -> list[str]:
    program, _, _ = ir_to_program(parse_ir(y0_text(protocol)))
    assert validate_program(program) == []
    return [a["action"] for s in program["stages"] for a in s["subtasks"]]


def test_observable_state_condition_only():
    assert is_state_condition("the fibroblasts become rounded")
    assert not is_state_condition("rinsing")
    assert not is_state_condition("the final rinse")
    assert split_clauses("1", "After rinsing, add 5 mL of HBSS.")[0].condition is None
    assert split_clauses("1", "When the fibroblasts detach, add 5 mL of HBSS.")[0].condition == "the fibroblasts detach"
    acts = actions("1. Wash the T25 flask with HBSS. After rinsing, add 5 mL of collagenase solution to the T25 flask.")
    assert "microscopic_observe" not in acts


def test_liquid_named_digestion_is_not_an_incubation():
    acts = actions("1. Add 3 mL of enzyme digestion buffer to the T25 flask and digest at room temperature for 20 min.")
    assert acts == ["aspirate", "dispense"]
    text = y0_text("1. Add 3 mL of enzyme digestion buffer to the T25 flask and digest at room temperature for 20 min.")
    assert "incubator" not in text


def test_bare_volume_clause_continues_an_addition():
    acts = actions("1. Add 1 mL of MEM to the T25 flask, followed by 3 mL of HBSS.")
    assert acts == ["aspirate", "dispense", "aspirate", "dispense"]


def test_return_and_continue_culturing_is_one_incubation():
    acts = actions("1. Add 2 mL of MEM to the T75 flask. Return the T75 flask to the incubator and continue culturing.")
    assert acts.count("put_into_incubator") == 1


def test_seed_at_density_after_explicit_count_still_dilutes():
    acts = actions("1. Centrifuge at 300 × g for 5 min. 2. Count the cells by trypan blue exclusion. "
                   "Seed the cells into a T25 flask at a density of 2×10^5 cells/mL.")
    assert acts.count("count_cells_trypan_blue") == 1
    assert acts.index("cell_dilution") < acts.index("cell_seed")


def test_dilution_without_stated_density_is_kept():
    acts = actions("1. Centrifuge at 300 × g for 5 min, discard the supernatant. 2. Resuspend and dilute the cells in MEM. "
                   "Seed 100 μL into each well of the 96-well plate.")
    assert "cell_dilution" in acts


def test_substance_diluted_in_medium_is_an_addition_to_wells():
    acts = actions("1. Add 50 μL of the drug diluted in MEM to each well of the 96-well plate.")
    assert acts == ["add_reagent_to_plate"]


def test_measured_suspension_is_aspirate_dispense_and_container_size_is_no_volume():
    acts = actions("1. Centrifuge at 300 × g for 5 min, discard the supernatant, resuspend the cells in 3 mL of MEM. "
                   "Transfer 1 mL of the cell suspension into a T25 flask.")
    assert acts[-2:] == ["aspirate", "dispense"]
    acts = actions("1. Transfer the cell suspension into a 15 mL centrifuge tube.")
    assert acts[-1] == "transfer_liquid"


def test_prefilled_target_gets_its_medium_first():
    acts = actions("1. Centrifuge at 300 × g for 5 min, discard the supernatant, resuspend the cells in 3 mL of MEM. "
                   "Transfer 1 mL of the cell suspension into a T25 flask containing 4 mL of MEM.")
    assert acts[-4:] == ["aspirate", "dispense", "aspirate", "dispense"]
    text = y0_text("1. Transfer 1 mL of the cell suspension into a T25 flask containing 4 mL of MEM.")
    assert text.index("4 mL of MEM") < text.index("1 mL of the cell suspension")


def test_already_cultured_is_a_wait_and_take_out():
    text = y0_text("1. After the fibroblasts have been cultured for 48 h, observe them under a microscope.")
    assert "Place the culture dish into the incubator" not in text
    assert "cultured for 48 h" in text
    acts = actions("1. After the fibroblasts have been cultured for 48 h, observe them under a microscope.")
    assert acts[0] == "take_out_incubator" and "microscopic_observe" in acts


def test_time_then_state_condition_and_bare_time_ends_open_incubation():
    text = y0_text("1. Add 3 mL of MEM to the T25 flask and culture in an incubator. "
                   "After 4 days, when the fibroblasts reach confluence, replace the culture medium.")
    assert "Monitor Condition: The cells have been cultured for 4 days." in text
    assert "Remove the T25 flask from the incubator and place it in the microscopic observation area." in text
    acts = actions("1. Add 3 mL of MEM to the T25 flask and culture in an incubator. "
                   "After 4 days, when the fibroblasts reach confluence, replace the culture medium.")
    assert acts.index("take_out_incubator") < acts.index("microscopic_observe") < acts.index("discard_medium")


def test_thousands_separator_and_decimal_concentration():
    text = y0_text("1. Add 0.25% dispase solution to the T25 flask. Centrifuge at 1,200 rpm for 4 min.")
    assert "0.25% dispase solution" in text
    assert "1200" in text


def test_medium_change_on_day_n_splits_the_culture():
    acts = actions("1. Seed the cells into a T25 flask and culture them for 6 days at 37°C with 5% CO₂. "
                   "Replace the culture medium on Day 2.")
    assert acts.count("put_into_incubator") == 2 and acts.count("take_out_incubator") == 2
    text = y0_text("1. Seed the cells into a T25 flask and culture them for 6 days at 37°C with 5% CO₂. "
                   "Replace the culture medium on Day 2.")
    assert "cultured for 2 days" in text and "cultured for 4 days" in text


def test_adjust_density_is_a_dilution_with_counting():
    acts = actions("1. Centrifuge at 300 × g for 5 min. Discard the supernatant, then adjust the cell density to 3 × 10^5 cells/mL.")
    assert acts[-2:] == ["count_cells_trypan_blue", "cell_dilution"]


def test_take_out_written_once_after_a_timed_culture():
    acts = actions("1. Culture the T25 flask for 12 h at 37°C with 5% CO₂. After culture, remove the T25 flask "
                   "from the incubator and leave it to stand for 2 h. Discard the culture medium.")
    assert acts.count("take_out_incubator") == 1 and acts.count("put_into_incubator") == 1


def test_medium_change_after_time_cultures_first():
    acts = actions("1. Seed the cells into a T25 flask. Replace the culture medium after 24 h, then continue culturing the cells.")
    assert acts[acts.index("cell_seed") + 1:] == ["put_into_incubator", "set_incubator", "start_device", "take_out_incubator",
                                                 "discard_medium", "aspirate", "dispense",
                                                 "put_into_incubator", "set_incubator", "start_device"]


def test_preset_device_is_started_waited_and_emptied():
    text = y0_text("1. Remove the cryovial from the liquid-nitrogen tank and place it in a cell-thawing device. "
                   "After the thawing cycle is complete, centrifuge at 300 × g for 5 min.")
    assert "Set the cell-thawing device" not in text
    assert "The cell-thawing device cycle has been completed." in text
    acts = actions("1. Remove the cryovial from the liquid-nitrogen tank and place it in a cell-thawing device. "
                   "After the thawing cycle is complete, centrifuge at 300 × g for 5 min.")
    # taken from the tank and put into the device in one move (a transfer naming both), then run
    assert acts[:5] == ["transfer", "start_device", "take_out_device", "transfer_liquid", "put_into_centrifuge"]
    assert "cell_storage" not in acts


def test_aliquoting_into_cryovials_is_storage():
    acts = actions("1. Centrifuge at 300 × g for 5 min, discard the supernatant, resuspend the cells in 2 mL of freezing medium, "
                   "then aliquot 1 mL into each cryovial.")
    assert acts[-1] == "cell_storage"


def test_transfer_them_into_prefilled_dish():
    acts = actions("1. Centrifuge at 300 × g for 5 min, discard the supernatant. Resuspend the cells in 1 mL of MEM and "
                   "transfer them into a culture dish containing 4 mL of MEM.")
    assert acts[-3:] == ["aspirate", "dispense", "transfer_liquid"]
    text = y0_text("1. Centrifuge at 300 × g for 5 min, discard the supernatant. Resuspend the cells in 1 mL of MEM and "
                   "transfer them into a culture dish containing 4 mL of MEM.")
    assert "from the centrifuge tube into the culture dish" in text


# ---------------------------------------------------------------- round 3 (generalisation)


def monitors(protocol: str) -> list[dict]:
    program, _, _ = ir_to_program(parse_ir(y0_text(protocol)))
    assert validate_program(program) == []
    return [m for s in program["stages"] for m in s["monitor"]]


def test_storage_is_not_started_and_waits_for_storage_time():
    text = ("1. Dispense 1 mL of the cell suspension into each cryovial. Place the cryovials in a -20°C freezer. "
            "After 6 h of freezing, move them to a liquid-nitrogen storage tank.")
    acts = actions(text)
    assert "start_device" not in acts
    assert acts[-1] == "transfer"
    waits = [m for m in monitors(text) if m["type"] == "wait_time"]
    assert waits and waits[-1]["time"] == "6h"
    program, _, _ = ir_to_program(parse_ir(y0_text(text)))
    last = program["stages"][-1]["subtasks"][-1]
    assert last["source"] == "freezer" and "tank" in last["target"]


def test_preheated_device_is_a_device_state():
    text = ("1. Take the cryovial out of the liquid-nitrogen storage tank and put it into a preheated cell-thawing device. "
            "2. After the thawing cycle is complete, centrifuge at 300 × g for 5 min.")
    mons = monitors(text)
    states = [m for m in mons if m["type"] == "device_state"]
    assert states and states[0]["state"] == "preheated" and states[0]["device"] == "cell-thawing device"
    assert any(m.get("state") == "finished" for m in states)


def test_container_moved_between_places_is_one_transfer():
    text = "1. Remove the cryovial from the liquid-nitrogen tank and immediately place it in a cell-thawing device."
    program, _, _ = ir_to_program(parse_ir(y0_text(text)))
    first = program["stages"][0]["subtasks"][0]
    assert first["action"] == "transfer" and "tank" in first["source"] and first["target"] == "cell-thawing device"


def test_observation_then_condition_opens_a_state_block():
    text = ("1. After the cells have been cultured for 2 days, observe them under a microscope. If extensive cell clumping is "
            "present, centrifuge the cells at 300 × g for 5 min, then discard the supernatant.")
    out = y0_text(text)
    assert "Extensive cell clumping is present." in out
    assert any(m["type"] == "visual_state" and "clumping" in m["observe"] for m in monitors(text))


def test_proceed_if_state_and_number_word_duration():
    text = ("After the cells have been cultured for two days, proceed with the steps below if the cells are observed to be "
            "evenly suspended:\na. Centrifuge the cells at 300 × g for 5 min.")
    mons = monitors(text)
    assert mons[0]["type"] == "wait_time" and mons[0]["time"] == "2d"
    assert any(m["type"] == "visual_state" and "suspended" in m["observe"] for m in mons)


def test_bare_volume_to_wells_and_dilution_as_noun():
    text = ("1. Dilute the cells to 1 × 10^5 cells/mL with RPMI medium, then add 100 μL to each well of the 96-well plate. "
            "2. Add 100 μL of each dilution to wells of the 96-well plate.")
    out = y0_text(text)
    assert "100 μL of 100 μL" not in out
    assert "add 100 μL of cell suspension to each well" in out
    assert out.count("V mL") <= 2  # only the cell dilution computes V
