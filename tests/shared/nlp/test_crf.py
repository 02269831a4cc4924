"""Training on a few hand-written protocols, and the numpy decoder against crfsuite's own tagger."""

import json

import pycrfsuite
import pytest
from protoact.nlp.brat import Entity, write_ann
from protoact.nlp.corpus import read_folder, relation_examples, sentences
from protoact.nlp.crf import META_FILE, CRFTagger, export_weights, train_crf
from protoact.nlp.features import FeatureExtractor, Gazetteer
from protoact.nlp.relations import RELATIONS_FILE, train_linker

LINES = [
    ("Spin the sample for 4 min .", [("Action", "Spin"), ("Reagent", "sample"), ("Time", "4 min")]),
    ("Add 30 ml water to the flask .", [("Action", "Add"), ("Amount", "30 ml"), ("Reagent", "water"),
                                        ("Location", "flask")]),
    ("Cool the flask to 8 °C .", [("Action", "Cool"), ("Location", "flask"), ("Temperature", "8 °C")]),
    ("Stir the water for 12 min .", [("Action", "Stir"), ("Reagent", "water"), ("Time", "12 min")]),
    ("Add 2 ml sample to the tube , then Stir the water .", [
        ("Action", "Add"), ("Amount", "2 ml"), ("Reagent", "sample"), ("Location", "tube"), ("Action", "Stir"),
        ("Reagent", "water")]),
]


def write_corpus(folder, copies=5):
    folder.mkdir()
    for n in range(copies):
        lines = LINES[n % len(LINES):] + LINES[:n % len(LINES)]
        text = "\n".join(line for line, _ in lines) + "\n"
        entities, pos = [], 0
        for line, spans in lines:
            found = []
            for entity_type, surface in spans:
                start = text.index(surface, pos)
                found.append(Entity(entity_type, start, start + len(surface), surface))
            entities += found
            pos += len(line) + 1
        (folder / f"p{n}.txt").write_text(text, encoding="utf-8")
        write_ann(folder / f"p{n}.ann", entities)
        ids = {e: f"T{i}" for i, e in enumerate(sorted(entities, key=lambda e: e.start), 1)}
        with (folder / f"p{n}.ann").open("a", encoding="utf-8") as f:
            k = 0
            for e in entities:
                if e.type != "Action":
                    action = max((a for a in entities if a.type == "Action" and a.start < e.start), key=lambda a: a.start)
                    k += 1
                    f.write(f"R{k}\t{'Setting' if e.type in ('Time', 'Temperature') else 'Acts-on'} "
                            f"Arg1:{ids[action]} Arg2:{ids[e]}\n")
    return read_folder(folder)


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    return write_corpus(tmp_path_factory.mktemp("nlp") / "train")


def test_labels_follow_the_gold_spans(corpus):
    first = sentences(corpus[0])[0]
    assert [t.text for t in first.tokens][:5] == ["Spin", "the", "sample", "for", "4"]
    assert first.labels == ["B-Action", "O", "B-Reagent", "O", "B-Time", "I-Time", "O"]


def test_a_trained_model_tags_new_text_and_decodes_as_crfsuite_does(corpus, tmp_path):
    train_crf(corpus, tmp_path / "model", gazetteer_folds=2, max_iterations=40)
    tagger = CRFTagger(tmp_path / "model")
    analysis = tagger.analyse("Add 5 ml water to the tube.\nSpin the tube for 9 min.")
    got = {(e.type, e.text) for e in analysis.entities}
    assert {("Action", "Add"), ("Action", "Spin"), ("Amount", "5 ml"), ("Time", "9 min")} <= got
    assert json.loads((tmp_path / "model" / META_FILE).read_text())["training_documents"] == len(corpus)

    # the same weights through crfsuite's own tagger give the same labels
    extractor = FeatureExtractor(None, Gazetteer.build([([t.text.lower() for t in s.tokens], s.labels)
                                                        for d in corpus for s in sentences(d)]))
    trainer = pycrfsuite.Trainer(verbose=False)
    for d in corpus:
        for s in sentences(d):
            trainer.append(extractor.sequence(d.text, s.tokens), s.labels)
    trainer.set_params({"c1": 0.01, "c2": 0.01, "max_iterations": 40, "feature.possible_transitions": True})
    trainer.train(str(tmp_path / "ref.crfsuite"))
    export_weights(tmp_path / "ref.crfsuite", tmp_path / "model" / "weights.npz")
    mine = CRFTagger(tmp_path / "model")
    mine.features = extractor
    reference = pycrfsuite.Tagger()
    reference.open(str(tmp_path / "ref.crfsuite"))
    text = "Cool the water to 3 °C and spin it.\nAdd 30 ml sample for 4 min to the flask ."
    pieces = [s.tokens for s in sentences(type(corpus[0])("x", text, []))]
    assert mine.tag_segments(text, pieces) == [reference.tag(extractor.sequence(text, p)) for p in pieces]


def test_the_linker_learns_which_action_an_argument_belongs_to(corpus, tmp_path):
    train_linker([x for d in corpus for x in relation_examples(d)], tmp_path / RELATIONS_FILE)
    from protoact.nlp.relations import RelationLinker

    linker = RelationLinker(tmp_path / RELATIONS_FILE)
    entities, tokens, gold = next(x for x in relation_examples(corpus[0]) if "then" in {t.text for t in x[1]})
    assert set(linker.link(entities, tokens)) == set(gold)
