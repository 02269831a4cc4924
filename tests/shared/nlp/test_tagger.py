"""The shipped tagger on sentences written for these tests (never corpus text)."""

import itertools

import pytest
from protoact.errors import InputError
from protoact.nlp import SHIPPED_MODEL_DIR, get_tagger, load_tagger

STEPS = """Cell harvest
Spin the tubes at 12,000 x g for 10 min at 4 °C.
Add 250 µl of lysis buffer to each pellet and mix by pipetting.
Incubate the plate for 30 minutes at 37°C.
"""


@pytest.fixture(scope="module")
def tagger():
    return get_tagger()


def found(analysis, entity_type: str) -> set[str]:
    return {e.text for e in analysis.entities if e.type == entity_type}


def test_get_tagger_is_cached_and_knows_the_wlp_types(tagger):
    assert get_tagger() is tagger
    assert {"Action", "Reagent", "Amount", "Concentration", "Time", "Temperature", "Speed", "Device",
            "Location", "Method", "Modifier"} <= set(tagger.types)


def test_offsets_slice_back_and_entities_do_not_overlap(tagger):
    text = "  Wash twice with 1x PBS;\n\n- then resuspend in 2 mL medium (approx. 1,5 × 10^6 cells/mL).\n"
    analysis = tagger.analyse(text)
    assert analysis.tokens and analysis.entities
    for item in analysis.tokens + analysis.entities:
        assert text[item.start:item.end] == item.text
    spans = [(e.start, e.end) for e in analysis.entities]
    assert spans == sorted(spans)
    assert all(a[1] <= b[0] for a, b in itertools.pairwise(spans))
    assert all(e.type in tagger.types for e in analysis.entities)


def test_finds_actions_and_quantities_in_steps(tagger):
    analysis = tagger.analyse(STEPS)
    assert {"Spin", "Add", "Incubate"} <= found(analysis, "Action")
    assert "250 µl" in found(analysis, "Amount")
    assert {"10 min", "30 minutes"} <= found(analysis, "Time")
    assert {"4 °C", "37°C"} <= found(analysis, "Temperature")
    assert "12,000 x g" in found(analysis, "Speed")


def test_reads_prose_and_tables_too(tagger):
    prose = ("The pellet was washed in cold saline. It was then centrifuged for 5 min and kept on ice "
             "until use.")
    analysis = tagger.analyse(prose)
    assert {"washed", "centrifuged"} <= found(analysis, "Action")
    assert "5 min" in found(analysis, "Time")
    table = "| Step | Instruction |\n|---|---|\n| 1 | Add 500 µl ethanol to the column |\n"
    analysis = tagger.analyse(table)
    assert "500 µl" in found(analysis, "Amount")
    assert "Add" in found(analysis, "Action")


def test_empty_and_blank_text_give_nothing(tagger):
    assert tagger.analyse("").entities == []
    assert tagger.analyse(" \n\t\n").tokens == []


def test_a_folder_without_a_model_is_a_clear_error(tmp_path):
    with pytest.raises(InputError, match="no trained tagger model"):
        load_tagger(tmp_path)
    assert (SHIPPED_MODEL_DIR / "NOTICE.md").is_file()


def test_links_an_action_to_its_object_and_a_reagent_to_its_amount(tagger):
    analysis = tagger.analyse("Add 250 µl of lysis buffer to each pellet.")
    links = {(r.type, r.head.text, r.argument.text) for r in analysis.relations}
    assert ("Acts-on", "Add", "lysis buffer") in links
    assert ("Measure", "lysis buffer", "250 µl") in links
    entities = set(analysis.entities)
    assert all(r.head in entities and r.argument in entities for r in analysis.relations)
