"""The parse record's sentences: what a mapped sentence states that no program value carries."""

from protoact.pipeline import run_pipeline
from protoact.pipeline.record import build_record, values_left_out
from protoact.pipeline.rules import RulesBackend

TABLE = ("| Step | Action | Volume | Time | Notes |\n"
         "|---|---|---|---|---|\n"
         "| 1 | Add trypsin to the flask | 1 mL | 3 min | at 37 °C |\n"
         "| 2 | Centrifuge the suspension | | 5 min | 200 x g |\n")


def _record(text):
    return build_record(run_pipeline(text, None, backend=RulesBackend("none"), retriever=None, use_rag=False))


def _row(rec, text, start):
    return next(s for s in rec["sentences"] if text[s["span"][0]:s["span"][1]].startswith(start))


def test_a_mapped_sentence_lists_the_values_it_states_that_no_item_carries():
    rec = _record(TABLE)
    added = _row(rec, TABLE, "| 1 |")
    assert added["status"] == "mapped"
    # the addition carries its 1 mL; the time and temperature of the row reach no item
    assert [v["text"] for v in added["values_left_out"]] == ["3 min", "37 °C"]
    for v in added["values_left_out"]:
        assert TABLE[v["span"][0]:v["span"][1]] == v["text"]
    # every value of the spin is carried by its items: nothing listed
    assert "values_left_out" not in _row(rec, TABLE, "| 2 |")


def test_a_container_size_and_a_carried_value_are_not_listed():
    text = "1. Add 500 µl of buffer to a 1.5 ml tube and vortex for 10 s.\n"
    rec = _record(text)
    assert rec["sentences"][0]["status"] == "mapped"
    assert "values_left_out" not in rec["sentences"][0]


def test_values_left_out_reads_only_the_sentence_and_ignores_a_span_over_the_whole_sentence():
    text = "Spin at 300 g for 5 min. Then wait 2 min."
    first = (0, 24)
    # a value placed on the whole sentence (an unnamed role) carries none of its quantities
    assert [v["text"] for v in values_left_out(text, first, [first])] == ["300 g", "5 min"]
    assert [v["text"] for v in values_left_out(text, first, [(8, 13)])] == ["5 min"]
    assert values_left_out(text, first, [(8, 13), (18, 23)]) == []
