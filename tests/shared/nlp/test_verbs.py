"""The clause-opening verbs learned from annotated protocols (protoact.nlp.verbs)."""

import json

from protoact.nlp import verbs
from protoact.nlp.brat import Entity
from protoact.nlp.corpus import Document, read_folder


def _doc(name, text, action_words):
    entities = []
    for word in action_words:
        start = 0
        while (at := text.find(word, start)) >= 0:
            entities.append(Entity("Action", at, at + len(word), word))
            start = at + len(word)
    return Document(name, text, entities)


def test_a_word_counts_only_when_it_is_an_action_nearly_every_time_it_follows_and():
    docs = [
        _doc("a", "Add the buffer and spin briefly. Add water and spin again. Mix and spin.", ["spin"]),
        # "and plate" is an action once and a noun twice: not precise enough to split on
        _doc("b", "Wash and plate cells. Use tubes and plate lids. Take pipettes and plate covers.", []),
        _doc("c", "Shake and plate the cells.", ["plate"]),
    ]
    learned = verbs.learn(docs, min_count=2, min_precision=0.9)
    assert learned["coordinated"] == {"spin": [3, 3]}
    assert learned["documents"] == 3


def test_gerunds_never_open_a_clause():
    docs = [_doc("a", "Mix, stirring gently. Mix, stirring well. Mix, stirring.", ["stirring"])]
    assert verbs.learn(docs, min_count=2)["coordinated"] == {}


def test_a_capitalised_verb_after_a_lower_case_word_is_a_run_on_instruction():
    docs = [_doc("a", "Add 1 mL water Centrifuge it. Stir the buffer Centrifuge again. Then water Centrifuge.", ["Centrifuge"])]
    assert verbs.learn(docs, min_count=3)["run_on"] == {"centrifuge": [3, 3]}


def test_the_shipped_lists_are_what_the_training_split_gives(data_root):
    shipped = json.loads(verbs.SHIPPED_VERBS.read_text(encoding="utf-8"))
    relearned = verbs.learn(read_folder(data_root / "wlp" / "train"))
    assert shipped == relearned
    assert {"spin", "vortex", "centrifuge", "incubate"} <= set(shipped["coordinated"])
    assert "or" not in shipped["coordinated"]
