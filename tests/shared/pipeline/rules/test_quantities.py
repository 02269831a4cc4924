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
