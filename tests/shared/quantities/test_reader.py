"""The quantity reader on phrasings written for these tests (styles seen across real protocols:
thousands separators, decimal commas, scientific forms, unicode units, ranges, shorthand)."""

import pytest
from protoact.quantities import Kind, find_quantities, first


def read(text: str) -> list[tuple[str, str | None]]:
    return [(q.kind.value, q.canonical()) for q in find_quantities(text)]


@pytest.mark.parametrize(("text", "expected"), [
    ("pellet the lysate at 14,000xg", [("force", "14000g")]),
    ("spin the column at 6,000 × g", [("force", "6000g")]),
    ("centrifuge 2 min at 12 000 g", [("duration", "2min"), ("force", "12000g")]),
    ("spin at 500 rcf", [("force", "500g")]),
    ("add 5,0 mL of buffer", [("volume", "5mL")]),
    ("add 0,5 ml of buffer", [("volume", "0.5mL")]),
    ("add .5 mL of buffer", [("volume", "0.5mL")]),
    ("add 250 µl, then 250 ul, then 250 μL", [("volume", "250μL")] * 3),
    ("add 2 millilitres of buffer", [("volume", "2mL")]),
    ("rotate at 1,200 rpm", [("speed", "1200r/min")]),
    ("rotate at 300 r/min", [("speed", "300r/min")]),
    ("keep at 37°C, 37 °C, 37 ℃, 37C, 37 degrees C or 37ºC", [("temperature", "37℃")] * 6),
    ("store at -20 °C and then at −80 ℃", [("temperature", "-20℃"), ("temperature", "-80℃")]),
    ("wait 30 s, 45 sec, 10 mins, 2 hrs, 3 days", [("duration", "30s"), ("duration", "45s"), ("duration", "10min"),
                                                   ("duration", "2h"), ("duration", "3d")]),
    ("leave for 2-3 h", [("duration", "2-3h")]),
    ("leave for 5 to 10 minutes", [("duration", "5-10min")]),
    ("leave for 5 min - 10 min", [("duration", "5-10min")]),
    ("plate 2 × 10^5 cells/mL", [("density", "2×10^5 cell/mL")]),
    ("plate 2x10e5 cells per ml", [("density", "2×10^5 cell/mL")]),
    ("plate 1.2e5 cells/well", [("density", "1.2×10^5 cell/well")]),
    ("plate 5 × 10⁴ cells/cm²", [("density", "5×10^4 cell/cm²")]),
    ("plate 3 x 105 cells/mL", [("density", "3×10^5 cell/mL")]),  # superscript lost in copying
    ("plate 250,000 cells/mL", [("density", "2.5×10^5 cell/mL")]),
    ("read the plate at 570 nm", [("wavelength", "570nm")]),
    ("mince into 2 mm³ pieces", [("size", "2mm³")]),
    ("in 10% FBS and 5 % CO2", [("percentage", "10%"), ("percentage", "5%")]),
    ("with 10 mg/mL enzyme, 50 U/ml nuclease and 2 mM EDTA", [("concentration", "10mg/mL"),
                                                             ("concentration", "50U/mL"), ("concentration", "2mM")]),
    ("dilute 1:100", [("ratio", "1:100")]),
    ("buffer at pH 8.0", [("ph", "pH 8")]),
    ("keep 1 week", [("duration", "7d")]),
    ("warm to 98.6 °F", [("temperature", "37℃")]),
    # a web page's no-break and thin spaces inside a unit's spelling
    ("spin at 2500\u00a0×\u00a0g, then at 4\u2009° C", [("force", "2500g"), ("temperature", "4℃")]),
])
def test_reads_values_as_the_action_space_spells_them(text, expected):
    assert read(text) == expected


def test_spans_slice_back_to_the_text():
    text = "Pellet at ~13,800 g for 4 min at 4 °C, then add 1,5 mL."
    for q in find_quantities(text):
        assert text[q.span[0]:q.span[1]] == q.text
    assert [q.text for q in find_quantities(text)] == ["13,800 g", "4 min", "4 °C", "1,5 mL"]
    assert find_quantities(text)[0].approx


def test_ranges_stay_ranges_and_never_become_names():
    q = find_quantities("top up with 1-2 mL of medium")[0]
    assert (q.kind, q.value, q.high, q.unit) == (Kind.VOLUME, 1.0, 2.0, "mL")
    assert q.canonical() == "1-2mL"  # the action space spells ranges of volumes, temperatures, forces, speeds
    heat, spin, rotor = find_quantities("warm to 55-60 °C, spin at 300-400 x g, then at 1200-1500 rpm")
    assert (heat.canonical(), spin.canonical(), rotor.canonical()) == ("55-60℃", "300-400g", "1200-1500r/min")
    dens = find_quantities("seed 1-2 x 10^5 cells/mL")[0]
    assert dens.canonical() is None  # no spelling for a range of densities: one end is not the value


def test_symbolic_speed_and_rt_in_a_method_name():
    q = find_quantities("spin at max speed in a microfuge")[0]
    assert (q.kind, q.value, q.symbolic) == (Kind.SPEED, None, "maximum speed")
    assert [x.symbolic for x in find_quantities("leave at RT, then run RT-PCR")] == ["room temperature"]


def test_qualifiers():
    at_least, up_to = find_quantities("incubate for at least 20 min and up to 1 h")
    assert (at_least.bound, up_to.bound) == (">=", "<=")
    tol = find_quantities("hold at 42 ± 2 °C")[0]
    assert (tol.value, tol.tolerance) == (42.0, 2.0)
    per_well = find_quantities("pipette 50 µL per well")[0]
    assert (per_well.canonical(), per_well.per) == ("50μL", "well")


def test_container_sizes_are_marked_attributive():
    sizes = find_quantities("move it to a 50 mL conical tube, then to a 6 cm dish; add 3 mL")
    assert [(q.text, q.attributive) for q in sizes] == [("50 mL", True), ("6 cm", True), ("3 mL", False)]
    assert first("move it to a 50 mL conical tube and add 3 mL", Kind.VOLUME).text == "3 mL"


def test_counts_and_folds():
    assert read("wash twice, rinse three times, repeat x3, shake 4x") == [("count", "2"), ("count", "3"),
                                                                         ("count", "3"), ("count", "4")]
    assert read("wash 3 x 10 mL PBS") == [("count", "3"), ("volume", "10mL")]
    assert read("rinse in 1x PBS") == [("concentration", "1X")]


def test_bare_g_is_force_near_a_centrifuge_and_mass_before_of():
    assert read("centrifuge 5 min at 300 g") == [("duration", "5min"), ("force", "300g")]
    assert read("weigh out 0.5 g of powder") == [("mass", "0.5g")]
    small = find_quantities("add 2 g")[0]
    assert small.kind is Kind.MASS and small.ambiguous


def test_symbolic_values_are_stated_but_have_no_number():
    found = find_quantities("leave o/n at RT, or overnight at room temperature, on ice")
    assert [(q.kind.value, q.symbolic) for q in found] == [
        ("duration", "overnight"), ("temperature", "room temperature"), ("duration", "overnight"),
        ("temperature", "room temperature"), ("temperature", "on ice")]
    assert all(q.canonical() is None for q in found)
    # a no-break space between the words of a symbol
    assert [q.symbolic for q in find_quantities("keep at room\u00a0temperature, then on\u202fice")] == ["room temperature", "on ice"]


def test_words_and_primes():
    assert read("wait two minutes, then an hour, then half an hour") == [
        ("duration", "2min"), ("duration", "1h"), ("duration", "0.5h")]
    assert read("spin 10' at 4 °C") == [("duration", "10min"), ("temperature", "4℃")]
    assert read("ligate to the 5' end") == []


def test_names_with_digits_are_not_quantities():
    assert read("grow A549 in a T-75 flask with 5% CO2 and H2O") == [("percentage", "5%")]
    assert read("use a 96-well plate") == []
    assert read("rotate the plate 90 degrees to tilt it") == []


def test_ambiguous_thousands_dot_is_flagged():
    q = find_quantities("spin at 1.500 rpm")[0]
    assert q.canonical() == "1500r/min" and q.ambiguous


def test_space_grouped_thousands_are_read_whole_and_flagged_when_they_could_be_two_numbers():
    plain, doubtful = find_quantities("spin at 12 000 g, later at 12 500 g")
    assert (plain.canonical(), plain.ambiguous) == ("12000g", None)
    assert doubtful.canonical() == "12500g" and "thousands separator" in doubtful.ambiguous
    assert read("spin at 14, 000 g") == []  # a cut number is not read at all, rather than read as "000g"


def test_a_table_flattened_into_one_line_still_gives_its_cells():
    assert read("Step:Temp then Melting95°C2 minutesCooling4°C") == [
        ("temperature", "95℃"), ("duration", "2min"), ("temperature", "4℃")]


def test_a_unit_written_once_after_a_list_applies_to_every_number():
    assert read("freeze at -20 or -80 °C") == [("temperature", "-20℃"), ("temperature", "-80℃")]
    assert read("use 50, 70 and 90% ethanol") == [("percentage", "50%"), ("percentage", "70%"),
                                                  ("percentage", "90%")]
    assert read("spin at 10 k g, later at 12K rpm") == [("force", "10000g"), ("speed", "12000r/min")]


def test_the_number_of_a_product_name_is_not_the_low_end_of_a_range():
    found = find_quantities("Dilute with RPMI 1640 to 2×10^5 cells/mL")
    assert [(q.kind, q.value, q.high) for q in found] == [(Kind.DENSITY, 2e5, None)]


def test_a_range_shares_the_exponent_of_its_high_end():
    (q,) = find_quantities("Seed 1-2 × 10^5 cells/mL")
    assert (q.kind, q.value, q.high) == (Kind.DENSITY, 1e5, 2e5)
    assert q.canonical() is None  # one end is not the value


def test_between_and_is_a_range_not_a_list():
    (q,) = find_quantities("Add between 5 and 10 µl of dye")
    assert (q.kind, q.value, q.high, q.unit) == (Kind.VOLUME, 5.0, 10.0, "μL")
    (t,) = find_quantities("Store between 2 °C and 8 °C")
    assert (t.kind, t.value, t.high) == (Kind.TEMPERATURE, 2.0, 8.0)
    assert [q.value for q in find_quantities("Store at -20 or -80 °C")] == [-20.0, -80.0]


def test_a_volume_per_volume_is_a_concentration_and_a_volume_per_minute_no_amount():
    assert read("medium with 100 mL/L serum") == [("concentration", "100mL/L")]
    assert read("add 5 µl per ml of medium") == [("concentration", "5μL/mL")]
    assert read("add 100 µL/well") == [("volume", "100μL")]
    assert read("pump at 2 mL/min, then 1 ml/hr") == [("flow_rate", "2mL/min"), ("flow_rate", "1mL/h")]


def test_a_second_of_something_is_an_ordinal_not_a_duration():
    assert read("pour it into a second bottle") == []
    assert read("wait a second, then mix") == [("duration", "1s")]


def test_a_number_right_after_a_comma_that_follows_a_unit():
    assert read("spin at 4,000 rpm,15 min") == [("speed", "4000r/min"), ("duration", "15min")]


def test_a_zero_with_a_prime_is_no_duration():
    assert read("note the reading at 'time 0' first") == []


@pytest.mark.parametrize("text, value, high, unit", [
    ("spin for 1 additional minute", 1.0, None, "min"),
    ("add 2 more mL of buffer", 2.0, None, "mL"),
    ("leave for 3-6+ hours", 3.0, 6.0, "h"),
])
def test_a_word_counting_on_between_number_and_unit_is_read(text, value, high, unit):
    (q,) = find_quantities(text)
    assert (q.value, q.high, q.unit) == (value, high, unit)


@pytest.mark.parametrize(("text", "value", "additional"), [
    ("repeat the spin 2 more times", 2, True), ("wash three additional times", 3, True),
    ("rinse once more", 1, True), ("do it twice", 2, False), ("wash 3 times", 3, False),
])
def test_counts_say_whether_they_count_on_from_the_first(text, value, additional):
    (count,) = [q for q in find_quantities(text) if q.kind is Kind.COUNT]
    assert (count.value, count.additional) == (value, additional)


def test_an_additional_unit_counts_as_one():
    (q,) = find_quantities("spin for an additional minute")
    assert (q.kind, q.value, q.unit) == (Kind.DURATION, 1.0, "min")


@pytest.mark.parametrize(("text", "kind", "value", "written"), [
    ("heat to 72º for 2 min", Kind.TEMPERATURE, 72.0, "72º"),        # an ordinal sign typed for the degree sign
    ("rock at 4 degree overnight", Kind.TEMPERATURE, 4.0, "4 degree"),
    ("rotate @4 degrees overnight", Kind.TEMPERATURE, 4.0, "4 degrees"),  # a rotator held at a temperature
    ("spin at 38,000 rpm (=151,430.5 g)", Kind.FORCE, 151430.5, "151,430.5 g"),  # thousands and a decimal point
    ("seal and incubate at 40\xad°C", Kind.TEMPERATURE, 40.0, "40 °C"),   # a soft hyphen is no character
])
def test_degree_spellings_soft_hyphens_and_thousands_with_decimals(text, kind, value, written):
    found = [q for q in find_quantities(text) if q.kind is kind]
    assert [(q.value, q.text) for q in found] == [(value, written)]
    assert text[found[0].span[0]:found[0].span[1]].replace("\xad", " ") == written


@pytest.mark.parametrize("text", ["tilt the dish at 45°", "rotate the plate 90 degrees", "turn it 180 degree"])
def test_an_angle_is_no_temperature(text):
    assert not [q for q in find_quantities(text) if q.kind is Kind.TEMPERATURE]


def test_a_size_before_a_containers_own_name_is_attributive_but_an_amount_before_from_is_not():
    assert [q.attributive for q in find_quantities("placed in a 2 ml collection tube")] == [True]
    assert [q.attributive for q in find_quantities("into a 100-250 ml autoclaved flask")] == [True]
    assert [q.attributive for q in find_quantities("pour the 0.5 ml from each tube")] == [False]
    assert [q.attributive for q in find_quantities("add 2 ml culture medium to the tube")] == [False]


@pytest.mark.parametrize("text, alternatives", [
    ("add 20 or 40 µL of lysate", [True, True]),
    ("add 20 µL or 40 µL of lysate", [True, True]),
    ("hold at 30 °C or 32 °C", [True, True]),
    ("add 20 µL and 40 µL", [False, False]),
    ("spin 5 min, or until clear, at 300 g", [False, False]),  # different kinds
])
def test_two_amounts_joined_by_or_are_alternatives(text, alternatives):
    assert [q.alternative for q in find_quantities(text)] == alternatives
