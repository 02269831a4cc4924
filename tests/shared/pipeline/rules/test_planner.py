from protoact.ir import write_ir
from protoact.pipeline.rules.clauses import read_protocol
from protoact.pipeline.rules.operations import merge_device_settings, recognise
from protoact.pipeline.rules.planner import plan


def y0_text(protocol: str) -> str:
    initial, clauses = read_protocol(protocol)
    ops = []
    for c in clauses:
        ops.extend(recognise(c)[0])
    y0, _ = plan(initial, merge_device_settings(ops), protocol)
    return write_ir(y0)


def test_centrifuge_convention_transfer_put_set_start_wait_takeout_discard():
    text = y0_text("1. Collect the cells from the T25 flask. Centrifuge at 200 × g for 5 min.")
    assert "transfer all the cell suspension from the T25 flask into the centrifuge tube" in text
    assert "Set the centrifuge to 200 × g for 5 min" in text
    assert "Monitor Condition: The centrifuge has completed the 5 min centrifugation." in text
    assert "Aspirate the supernatant from the centrifuge tube with a pipette and dispense it into the waste container" in text


def test_wash_convention_add_shake_remove_repeat_total_minus_one_in_mapper():
    text = y0_text("1. Wash the T25 flask three times with HBSS.")
    assert "aspirate 2 mL of HBSS and dispense it into the T25 flask" in text  # 2 mL default
    assert "Gently shake the T25 flask." in text
    assert "Repeat Subtasks 1–3 for a total of three times." in text


def test_culture_convention_three_subtasks_then_wait():
    text = y0_text("1. Add 5 mL of MEM to the T75 flask. Culture at 37 °C with 5% CO2 for 20 h.")
    assert "Place the T75 flask into the incubator." in text
    assert "Set the incubator to 37°C and 5% CO₂" in text
    assert "Start the incubator." in text
    assert "Monitor Condition: The cells have been cultured for 20 h." in text


def test_dilution_to_density_needs_counting_first():
    text = y0_text("1. Centrifuge at 300 × g for 5 min. 2. Dilute the cells with MEM to 1 × 10^5 cells/mL.")
    assert text.index("trypan blue") < text.index("to dilute the cell suspension to 1×10^5 cells/mL")


def test_resources_listed_in_monitor():
    text = y0_text("1. Add 4 mL of Accutase to the T25 flask.")
    assert "Accutase and T25 flask are available." in text
