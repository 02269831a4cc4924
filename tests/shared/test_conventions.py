"""The conventions table (protoact.conventions)."""

import pytest
from protoact import conventions as conv
from protoact.errors import InputError


def test_table_entries_are_named_documented_and_in_the_biop2e_set():
    names = [c.name for c in conv.CONVENTIONS]
    assert len(names) == len(set(names))
    for c in conv.CONVENTIONS:
        assert c.applies and c.adds
    assert set(conv.SETS["biop2e"]) == set(names)
    assert conv.SETS["none"] == ()


def test_explaining_finds_the_entry_only_in_the_chosen_set():
    assert conv.explaining("set_centrifuge", "force", "300g", "biop2e").name == "default_centrifuge_force"
    assert conv.explaining("set_centrifuge", "force", "300g", "none") is None
    assert conv.explaining("set_centrifuge", "force", "400g", "biop2e") is None
    assert conv.explaining("aspirate", "amount", "2mL", "biop2e").name == "default_volume"


def test_unknown_set_is_refused():
    with pytest.raises(InputError, match="unknown conventions"):
        conv.check_set("lab-7")
