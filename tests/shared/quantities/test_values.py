import pytest
from protoact.action_space import validate_program
from protoact.quantities import malformed_reason
from protoact.quantities.convert import convert, dimensionality
from protoact.quantities.lexicon import UNITS, Kind

_DIMENSION = {Kind.VOLUME: "[length] ** 3", Kind.MASS: "[mass]", Kind.FORCE: "[length] / [time] ** 2",
              Kind.SPEED: "[angle_turn] / [time]", Kind.DURATION: "[time]", Kind.TEMPERATURE: "[temperature]",
              Kind.PERCENT: "dimensionless", Kind.CONCENTRATION: "[substance] / [length] ** 3",
              Kind.WAVELENGTH: "[length]", Kind.LENGTH: "[length]", Kind.AREA: "[length] ** 2",
              Kind.SIZE: "[length] ** 3", Kind.SUBSTANCE: "[substance]", Kind.ACTIVITY: "[activity]"}


@pytest.mark.parametrize("unit", [u for u in UNITS if u.pint], ids=lambda u: u.canonical)
def test_every_spelling_row_has_its_kinds_dimension_in_pint(unit):
    assert dimensionality(unit.pint) == _DIMENSION[unit.kind]


def test_conversions_are_pints():
    assert convert(1.5, "mL", "μL") == pytest.approx(1500)
    assert convert(90, "min", "h") == pytest.approx(1.5)
    assert convert(212, "°F", "℃") == pytest.approx(100)


@pytest.mark.parametrize(("kind", "value", "problem"), [
    ("force", "000g", "zero run"), ("volume", "05mL", "zero run"), ("volume", ",5mL", "separator"),
    ("text", "1-2 mL", "quantity"), ("text", "37 °C", "quantity"),
])
def test_malformed_values(kind, value, problem):
    assert problem in malformed_reason(kind, value)


@pytest.mark.parametrize(("kind", "value"), [("force", "300g"), ("volume", "0.5mL"), ("temperature", "-20℃"),
                                            ("text", "PBS"), ("text", "15 mL centrifuge tube"),
                                            ("text", "0.25% trypsin")])
def test_well_formed_values(kind, value):
    assert malformed_reason(kind, value) is None


def test_validator_rejects_malformed_values():
    program = {"stages": [{"monitor": [{"type": "visual_state", "observe": "cells ready"}],
                           "subtasks": [{"action": "set_centrifuge", "force": "000g", "time": "5min"},
                                        {"action": "aspirate", "object": "1-2 mL", "amount": "2mL"}]}]}
    problems = {v.pointer: v.message for v in validate_program(program)}
    assert set(problems) == {"/stages/0/subtasks/0/force", "/stages/0/subtasks/1/object"}
