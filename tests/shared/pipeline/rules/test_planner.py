from dataclasses import dataclass

import pytest
from protoact import conventions as conv
from protoact.ir import write_ir
from protoact.pipeline.rules.clauses import make_clause, read_protocol
from protoact.pipeline.rules.operations import OPERATION_CLASSES, Add, Op, merge_device_settings, recognise
from protoact.pipeline.rules.planner import HANDLERS, handler_for, handles, plan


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


def test_every_operation_class_has_a_registered_handler():
    assert set(HANDLERS) == set(OPERATION_CLASSES)
    assert all(callable(HANDLERS[cls]) for cls in OPERATION_CLASSES)
    assert handler_for(Add(make_clause("1", "Add 1 mL of PBS"))) is HANDLERS[Add]


@dataclass
class Unplanned(Op, label="unplanned"):
    """An operation class no handler was registered for (defined only in this test)."""


def test_an_operation_class_without_a_handler_is_refused_by_name():
    op = Unplanned(make_clause("1", "Homogenise the tissue with a pestle"))
    with pytest.raises(TypeError, match="no handler for the operation class Unplanned"):
        plan(None, [Add(make_clause("1", "Add 1 mL of PBS"), liquid="PBS", volume="1mL"), op])


def test_a_second_handler_for_a_class_is_refused():
    with pytest.raises(ValueError, match="two planner handlers for Add"):
        handles(Add)(lambda p, op, s: None)


def test_handlers_dispatch_on_the_exact_class():
    @dataclass
    class MyAdd(Add, label="my_add"):
        """A subclass is not its parent's operation: it needs its own handler."""

    with pytest.raises(TypeError, match="MyAdd"):
        handler_for(MyAdd(make_clause("1", "Add 1 mL of PBS")))


def test_unnamed_vessel_and_wash_liquid_are_the_conventions_names():
    text = y0_text("1. Aspirate the medium.\n2. Wash the cells gently, three times.")
    vessel, liquid = conv.value("default_vessel"), conv.value("default_wash_liquid")
    assert (vessel, liquid) == ("culture dish", "PBS")
    assert f"aspirate 2 mL of {liquid} and dispense it into the {vessel}" in text
    assert f"Aspirate the medium from the {vessel} with a pipette" in text
    assert "Repeat Subtasks 2–4 for a total of three times." in text


def test_a_spin_with_no_setting_warns_with_the_conventions_force():
    initial, clauses = read_protocol("1. Collect the cells. 2. Centrifuge the cells.")
    ops = [o for c in clauses for o in recognise(c)[0]]
    y0, warnings = plan(initial, ops, "")
    assert warnings == ["step 1: centrifugation without a force or speed; the BioP2E convention assumes 300 × g "
                        "(--conventions biop2e only; none writes no default)"]
    assert "Set the centrifuge to 300 × g for 5 min" in write_ir(y0)
