import pytest
from protoact.errors import InputFileError
from protoact.nlp.brat import Entity, Relation, format_ann, parse_ann, parse_relations, read_ann, write_ann


def test_written_entities_read_back_the_same(tmp_path):
    text = "Pipette 20 µl of lysis buffer\tinto the tube."
    entities = [Entity("Reagent", 17, 29, text[17:29]), Entity("Action", 0, 7, "Pipette"),
                Entity("Amount", 8, 13, "20 µl")]
    path = tmp_path / "p.ann"
    write_ann(path, entities)
    assert path.read_text(encoding="utf-8").splitlines()[0] == "T1\tAction 0 7\tPipette"
    assert read_ann(path, text) == sorted(entities, key=lambda e: e.start)


def test_tabs_and_line_breaks_in_entity_text_do_not_break_the_line_format():
    line = format_ann([Entity("Modifier", 0, 8, "for\teach")])
    assert line == "T1\tModifier 0 8\tfor each\n"
    assert parse_ann(line)[0] == Entity("Modifier", 0, 8, "for each")


def test_relation_event_and_attribute_lines_are_skipped():
    content = "T1\tAction 0 4\tSpin\nE1\tAction:T1 Using:T2\nR1\tMeasure Arg1:T2 Arg2:T3\nA1\tNegated T1\n#1\tNote T1\tx\n"
    assert parse_ann(content) == [Entity("Action", 0, 4, "Spin")]


def test_discontinuous_spans_become_their_outer_span():
    entity = parse_ann("T1\tReagent 0 3;8 12\tfoo bar")[0]
    assert (entity.start, entity.end) == (0, 12)


def test_bad_lines_and_spans_outside_the_text_are_clear_errors():
    with pytest.raises(InputFileError, match="line 2: not a brat entity line"):
        parse_ann("T1\tAction 0 4\tSpin\nT2\tAction zero four\tSpin", source="x.ann")
    with pytest.raises(InputFileError, match="outside the text"):
        parse_ann("T1\tAction 0 40\tSpin", "Spin it", source="x.ann")


def test_events_and_relations_are_read_as_links_between_entities():
    text = "Mix 5 ml buffer at 20 °C"
    content = ("T1\tAction 0 3\tMix\nT2\tAmount 4 8\t5 ml\nT3\tReagent 9 15\tbuffer\nT4\tTemperature 19 24\t20 °C\n"
               "E1\tAction:T1 Acts-on:T3\nR1\tMeasure Arg1:T3 Arg2:T2\nR2\tSetting Arg1:E1 Arg2:T4\n"
               "R3\tMeasure Arg1:T3 Arg2:T99\n")
    entities = {e.text: e for e in parse_ann(content, text)}
    assert parse_relations(content, text) == [
        Relation("Acts-on", entities["Mix"], entities["buffer"]),
        Relation("Measure", entities["buffer"], entities["5 ml"]),
        Relation("Setting", entities["Mix"], entities["20 °C"]),
    ]


def test_numbered_roles_lose_their_number():
    content = "T1\tAction 0 3\tMix\nT2\tReagent 4 5\ta\nT3\tReagent 10 11\tb\nE1\tAction:T1 Acts-on:T2 Acts-on2:T3\n"
    assert [r.type for r in parse_relations(content)] == ["Acts-on", "Acts-on"]
