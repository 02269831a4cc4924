from protoact.pipeline.rules.clauses import make_clause
from protoact.pipeline.rules.operations import merge_device_settings, recognise


def kinds(text: str) -> list[str]:
    ops, _ = recognise(make_clause("1", text))
    return [o.kind for o in ops]


def test_recognisers_name_the_operation():
    assert kinds("Centrifuge at 500 × g for 3 min") == ["centrifuge"]
    assert kinds("Discard the supernatant") == ["discard_supernatant"]
    assert kinds("Rinse the flask twice with HBSS") == ["wash"]
    assert kinds("Add 3 mL of Accutase to the flask") == ["add"]
    assert kinds("Resuspend the pellet in 5 mL of RPMI medium") == ["add", "resuspend"]
    assert kinds("Filter the digest through a 70 μm strainer") == ["filter"]
    assert kinds("Seed the cells into a 24-well plate") == ["seed"]
    assert kinds("Incubate at 37 °C with 5% CO2 for 2 h") == ["culture"]
    assert kinds("Let it stand at room temperature for 10 min") == ["stand"]
    assert kinds("Read the absorbance at 570 nm") == ["measure"]
    assert kinds("Mince the kidney into 1 mm³ fragments") == ["cut"]


def test_wash_extracts_liquid_times_and_volume():
    ops, _ = recognise(make_clause("1", "Wash the cells three times with 4 mL of HBSS each"))
    assert ops[0].liquid == "HBSS" and ops[0].extra["times"] == 3 and ops[0].volume == "4mL"


def test_device_run_takes_settings_of_following_incubation():
    a, _ = recognise(make_clause("2", "Place the bottle on an orbital shaker"))
    b, _ = recognise(make_clause("2", "digest at 37 °C and 180 rpm for 40 min"))
    merged = merge_device_settings(a + b)
    assert len(merged) == 1 and merged[0].device == "orbital shaker"
    assert merged[0].extra["time"] == "40min" and merged[0].extra["speed"] == "180r/min"
