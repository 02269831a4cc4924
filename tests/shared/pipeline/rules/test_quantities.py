from protoact.pipeline.rules import quantities as q


def test_volume_units_are_normalised():
    assert q.find_volume("add 2 mL of buffer") == "2mL"
    assert q.find_volume("add 100 μl per well") == "100μL"
    assert q.find_volume("take V mL of medium") == "V mL"
    assert q.find_volume("no volume here") is None


def test_force_speed_duration_temperature_co2():
    assert q.find_force("spin at 1,000 rpm? no: 650 × g for 3 min") == "650g"
    assert q.find_speed("shake at 150 rpm") == "150r/min"
    assert q.find_duration("leave for 15 minutes") == "15min"
    assert q.find_duration("culture for 2-3 days") == "2-3d"
    assert q.find_temperature("warm to 37 °C") == "37℃"
    assert q.find_temperature("at room temperature") is None
    assert q.find_co2("in 5% CO₂") == "5%"


def test_density_wavelength_mesh_size():
    assert q.find_density("adjust to 2 × 10^5 cells/mL") == "2×10^5 cell/mL"
    assert q.find_wavelength("read at 570 nm") == "570nm"
    assert q.find_mesh("through a 100-mesh sieve") == "100-mesh"
    assert q.find_mesh("through a 70 μm strainer") == "70μm"
    assert q.find_size("pieces of about 2 mm³") == "2mm³"


def test_repeat_total():
    assert q.repeat_total("rinse twice") == 2
    assert q.repeat_total("wash three times") == 3
    assert q.repeat_total("rinse once") == 1
    assert q.repeat_total("rinse well") is None


# The rules parser reads every number through protoact.quantities; these sentences were written for
# these tests, in the styles of real protocols (lab books, translated protocols, notebook shorthand).

import pytest  # noqa: E402


@pytest.mark.parametrize(("text", "expected"), [
    ("Resuspend the pellet in 0,5 ml of fresh medium", "0.5mL"),
    ("Top up with 5,0 mL of wash buffer", "5mL"),
    ("Pour 1,000 mL of saline into the bottle", "1000mL"),
    ("Take up 2,25 mL of the suspension", "2.25mL"),
    ("Add 50 µl of lysis solution", "50μL"),
    ("Add 50 ul of lysis solution", "50μL"),
    ("Add 50 uL of lysis solution", "50μL"),
    ("Add .5 mL of stain", "0.5mL"),
])
def test_volumes_with_decimal_commas_separators_and_micro_spellings(text, expected):
    assert q.find_volume(text) == expected


def test_a_volume_range_stays_a_range_and_never_loses_an_end():
    assert q.find_volume("Wash the wells with 1-2 mL of saline") == "1-2mL"
    assert q.find_volume("Add between 5 and 10 µl of dye") == "5-10μL"
    assert q.find_volume("Add 5 to 10 µl of dye") == "5-10μL"
    assert q.find_volumes("Use 1-2 mL, then 3 mL") == ["1-2mL", "3mL"]


def test_a_container_size_is_no_volume_to_move():
    assert q.find_volume("Move the suspension to a 15 mL conical tube") is None
    assert q.find_volume("Put 4 mL of medium in a 50 mL tube") == "4mL"
    assert q.find_volumes("Put 4 mL of medium in a 50 mL tube") == ["4mL", "50mL"]


@pytest.mark.parametrize(("text", "expected"), [
    ("Pellet the nuclei at 6,000g for 4 min", "6000g"),
    ("Spin the tubes at 14,000 x g", "14000g"),
    ("Spin the tubes at 14 000 xg", "14000g"),
    ("Spin at 800 × g", "800g"),
    ("Spin at 800×g", "800g"),
    ("Spin at 1200 rcf for 3 min", "1200g"),
    ("Centrifuge at 10k rcf", "10000g"),
])
def test_force_spellings_and_thousands_separators(text, expected):
    assert q.find_force(text) == expected


def test_grams_of_a_solid_are_no_force():
    assert q.find_force("Weigh 0.5 g of the powder") is None
    assert q.find_speed("Shake at 1,200 rpm") == "1200r/min"
    assert q.find_speed("Mix on the rotator at 30 RPM") == "30r/min"


@pytest.mark.parametrize(("text", "expected"), [
    ("Warm the bath to 37 °C", "37℃"),
    ("Warm the bath to 37°C", "37℃"),
    ("Warm the bath to 37 C", "37℃"),
    ("Warm the bath to 37 degrees", "37℃"),
    ("Warm the bath to 37 degrees Celsius", "37℃"),
    ("Keep the aliquots at -20 ºC", "-20℃"),
    ("Keep the plate at 4,5 °C", "4.5℃"),
])
def test_temperature_spellings(text, expected):
    assert q.find_temperature(text) == expected


def test_an_angle_in_degrees_is_no_temperature():
    assert q.find_temperature("Tilt the flask at a 45 degree angle") is None


@pytest.mark.parametrize(("text", "expected"), [
    ("Leave the lid closed for 5 min", "5min"),
    ("Spin 10' at full speed", "10min"),
    ("Stain for 2 hrs in the dark", "2h"),
    ("Stain for 1,5 h in the dark", "1.5h"),
    ("Let it settle for 30 sec", "30s"),
    ("Grow the starter culture o/n", "overnight"),
    ("Grow the starter culture overnight", "overnight"),
    ("Soak for 5 to 10 minutes", "5-10min"),
    ("Keep the cells in culture for 2 weeks", "14d"),
])
def test_duration_spellings(text, expected):
    assert q.find_duration(text) == expected


def test_a_stated_number_is_preferred_to_overnight():
    assert q.find_duration("Leave the plate o/n (about 16 h) to attach") == "16h"


def test_all_durations_in_order():
    assert q.find_durations("Spin 2 min, rest 30 s, spin again 1 min") == ["2min", "30s", "1min"]


def test_co2_in_either_order_and_with_a_decimal_comma():
    assert q.find_co2("Keep at 37 °C with 5% CO2") == "5%"
    assert q.find_co2("Keep at 37 °C, CO2 at 7,5%") == "7.5%"
    assert q.find_co2("Add 10% serum") is None


@pytest.mark.parametrize(("text", "expected"), [
    ("Seed at 5 × 10^4 cells/mL", "5×10^4 cell/mL"),
    ("Seed at 5e4 cells/ml", "5×10^4 cell/mL"),
    ("Seed at 50,000 cells/mL", "5×10^4 cell/mL"),
    ("Seed at 5 x 10⁴ cells per mL", "5×10^4 cell/mL"),
])
def test_density_in_scientific_and_plain_forms(text, expected):
    assert q.find_density(text) == expected


def test_a_product_number_is_not_the_low_end_of_a_density_range():
    assert q.find_density("Dilute with DMEM 4500 to 3×10^5 cells/mL") == "3×10^5 cell/mL"


def test_repeat_counts():
    assert q.repeat_total("Wash the beads 3x with buffer") == 3
    assert q.repeat_total("Wash the beads x2 with buffer") == 2
    assert q.repeat_total("Wash the beads four times") == 4
    assert q.repeat_total("Wash the beads with 3 mL of buffer") is None


def test_a_number_cut_at_a_separator_never_becomes_a_value():
    # "14, 000 g": the tail "000" is never read as a force of its own
    assert q.find_force("Spin at 14, 000 g") is None
    assert q.find_force("Spin at 6.000 x g") == "6000g"


def test_a_volume_fraction_is_no_volume_to_move():
    assert q.find_volume("Feed with medium containing 50 mL/L serum") is None
    assert q.find_volume("Feed with 3 mL of medium containing 50 mL/L serum") == "3mL"


def test_a_phrase_that_is_only_a_quantity_names_nothing():
    assert q.is_quantity("100 ul")
    assert q.is_quantity("1-2 mL")
    assert q.is_quantity("0,5 ml.")
    assert not q.is_quantity("100 ul of wash buffer")
    assert not q.is_quantity("wash buffer")


def test_the_liquid_after_a_volume_of():
    text = "Draw up 0,5 ul of the dye solution"
    assert text[q.after_volume_of(text):] == "the dye solution"
    assert q.after_volume_of("Draw up the dye solution") is None
    assert q.after_volume_of("Move into a 15 mL tube of glass") is None
