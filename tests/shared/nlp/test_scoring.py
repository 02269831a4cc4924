import pytest
from protoact.nlp.brat import Entity, Relation
from protoact.nlp.scoring import EntityScores, format_table, score_entities, score_relations


def e(entity_type: str, start: int, end: int) -> Entity:
    return Entity(entity_type, start, end, "")


GOLD = [e("Action", 0, 4), e("Amount", 5, 10), e("Reagent", 14, 20), e("Time", 25, 30)]
PRED = [e("Action", 0, 4), e("Amount", 5, 8), e("Device", 14, 20), e("Time", 25, 30), e("Time", 40, 45)]


def test_exact_match_needs_type_start_and_end():
    scores = score_entities(GOLD, PRED)
    m = scores.micro
    assert (m.gold, m.predicted, m.matched) == (4, 5, 2)
    assert m.precision == pytest.approx(2 / 5)
    assert m.recall == pytest.approx(2 / 4)
    assert m.f1 == pytest.approx(2 * 0.4 * 0.5 / 0.9)
    assert scores.per_type["Amount"].matched == 0
    assert scores.per_type["Device"].predicted == 1 and scores.per_type["Device"].gold == 0
    assert scores.per_type["Time"].precision == pytest.approx(0.5)


def test_partial_match_counts_overlaps_of_the_same_type_once():
    scores = score_entities(GOLD, PRED, partial=True)
    assert scores.per_type["Amount"].matched == 1
    assert scores.micro.matched == 3
    # two predictions overlapping one gold entity: only one of them is matched
    twice = score_entities([e("Reagent", 0, 10)], [e("Reagent", 0, 4), e("Reagent", 5, 10)], partial=True)
    assert (twice.micro.matched, twice.micro.predicted, twice.micro.recall) == (1, 2, 1.0)


def test_types_restrict_the_scored_entities():
    scores = score_entities(GOLD, PRED, types={"Action", "Time"})
    assert set(scores.per_type) == {"Action", "Time"}
    assert (scores.micro.gold, scores.micro.predicted, scores.micro.matched) == (2, 3, 2)


def test_documents_add_up_and_nothing_predicted_scores_zero():
    total = EntityScores()
    total.add(score_entities(GOLD, PRED))
    total.add(score_entities(GOLD, []))
    assert (total.micro.gold, total.micro.matched) == (8, 2)
    assert score_entities(GOLD, []).micro.f1 == 0.0
    assert "micro" in format_table(total, "exact").splitlines()[-1]


def test_relations_match_on_type_and_both_entities():
    mix, buffer, amount = e("Action", 0, 3), e("Reagent", 9, 15), e("Amount", 4, 8)
    gold = [Relation("Acts-on", mix, buffer), Relation("Measure", buffer, amount)]
    predicted = [Relation("Acts-on", mix, buffer), Relation("Site", mix, buffer),
                 Relation("Measure", e("Reagent", 9, 14), amount)]
    scores = score_relations(gold, predicted)
    assert (scores.micro.gold, scores.micro.predicted, scores.micro.matched) == (2, 3, 1)
    assert scores.per_type["Site"].precision == 0.0
    assert scores.per_type["Acts-on"].f1 == 1.0
