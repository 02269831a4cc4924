import dataclasses

from protoact.pipeline.rules import operations as ops_mod
from protoact.pipeline.rules.clauses import make_clause
from protoact.pipeline.rules.operations import (
    OPERATION_CLASSES,
    Add,
    Centrifuge,
    Culture,
    Cut,
    DeviceRun,
    Measure,
    Op,
    Repeat,
    Resuspend,
    Stand,
    Wash,
    merge_device_settings,
    recognise,
)


def classes(text: str) -> list[type[Op]]:
    ops, _ = recognise(make_clause("1", text))
    return [type(o) for o in ops]


def test_recognisers_name_the_operation():
    assert classes("Centrifuge at 500 × g for 3 min") == [Centrifuge]
    assert classes("Discard the supernatant") == [ops_mod.DiscardSupernatant]
    assert classes("Rinse the flask twice with HBSS") == [Wash]
    assert classes("Add 3 mL of Accutase to the flask") == [Add]
    assert classes("Resuspend the pellet in 5 mL of RPMI medium") == [Add, Resuspend]
    assert classes("Filter the digest through a 70 μm strainer") == [ops_mod.Filter]
    assert classes("Seed the cells into a 24-well plate") == [ops_mod.Seed]
    assert classes("Incubate at 37 °C with 5% CO2 for 2 h") == [Culture]
    assert classes("Let it stand at room temperature for 10 min") == [Stand]
    assert classes("Read the absorbance at 570 nm") == [Measure]
    assert classes("Mince the kidney into 1 mm³ fragments") == [Cut]


def test_labels_are_the_operation_names_of_the_sentence_records():
    assert [c.label for c in (Add, Resuspend, Culture, Stand, ops_mod.TransferLiquid)] == [
        "add", "resuspend", "culture", "stand", "transfer_liquid"]
    labels = [c.label for c in OPERATION_CLASSES]
    assert all(labels) and len(labels) == len(set(labels))


def test_operation_classes_are_the_closed_set_of_concrete_operations():
    def concrete(cls: type) -> set[type]:
        found = set()
        for sub in cls.__subclasses__():
            found |= concrete(sub)
            if sub.label and sub.__module__ == ops_mod.__name__:  # (tests define operations of their own)
                found.add(sub)
        return found

    assert concrete(Op) == set(OPERATION_CLASSES)
    assert ops_mod.Incubation not in OPERATION_CLASSES  # the settings shared by Culture and Stand


def test_each_operation_has_typed_fields_not_an_extra_dict():
    for cls in OPERATION_CLASSES:
        names = {f.name for f in dataclasses.fields(cls)}
        assert "extra" not in names and "kind" not in names, cls.__name__
        assert {"clause", "liquid", "volume", "vessel", "target", "obj", "device"} <= names
    assert {f.name for f in dataclasses.fields(Centrifuge)} - {f.name for f in dataclasses.fields(Op)} == {"force", "speed", "time"}


def test_wash_extracts_liquid_times_and_volume():
    ops, _ = recognise(make_clause("1", "Wash the cells three times with 4 mL of HBSS each"))
    wash = ops[0]
    assert isinstance(wash, Wash)
    assert (wash.liquid, wash.times, wash.volume, wash.centrifuge) == ("HBSS", 3, "4mL", False)


def test_repeat_without_a_count_is_twice_in_total():
    ops, _ = recognise(make_clause("1", "Repeat the rinse"))
    assert ops == [Repeat(ops[0].clause, times=2)]
    ops, _ = recognise(make_clause("1", "Wash twice in total."))
    assert isinstance(ops[0], Repeat) and (ops[0].times, ops[0].cycle) == (2, True)


def test_unstated_settings_come_from_the_conventions():
    measure = recognise(make_clause("1", "Read the absorbance in the plate reader"))[0][0]
    assert isinstance(measure, Measure) and measure.wavelength == "450nm"
    cut = recognise(make_clause("1", "Mince the liver with scissors"))[0][0]
    assert isinstance(cut, Cut) and cut.size == "1mm³"


def test_device_run_takes_settings_of_following_incubation():
    a, _ = recognise(make_clause("2", "Place the bottle on an orbital shaker"))
    b, _ = recognise(make_clause("2", "digest at 37 °C and 180 rpm for 40 min"))
    merged = merge_device_settings(a + b)
    assert len(merged) == 1 and isinstance(merged[0], DeviceRun) and merged[0].device == "orbital shaker"
    assert (merged[0].time, merged[0].speed) == ("40min", "180r/min")
