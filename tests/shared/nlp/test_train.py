"""Training on several folders or a subset, what meta.json records of the training data, and
benchmarks/bench_annotate.py refusing to score a model on protocols it was trained on. Tiny corpora
written for these tests (never corpus text); the shipped models' records checked against the data folder."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from protoact.nlp import SHIPPED_MODEL_DIR, TRAIN_ONLY_MODEL_DIR
from protoact.nlp.brat import Entity, write_ann
from protoact.nlp.corpus import folder_label, read_folder, text_digest
from protoact.nlp.train import main as train_main
from protoact.nlp.train import training_overlap

BENCH = Path(__file__).resolve().parents[3] / "benchmarks" / "bench_annotate.py"


def write_protocol(folder: Path, name: str, n: int) -> None:
    """Two steps whose numbers make each protocol's text differ from the others."""
    lines = [(f"Add {n} ml water to the flask .", [("Action", "Add"), ("Amount", f"{n} ml"), ("Reagent", "water"),
                                                   ("Location", "flask")]),
             (f"Spin the sample for {n + 1} min .", [("Action", "Spin"), ("Reagent", "sample"),
                                                      ("Time", f"{n + 1} min")])]
    text = "\n".join(line for line, _ in lines) + "\n"
    entities, pos = [], 0
    for line, spans in lines:
        for entity_type, surface in spans:
            start = text.index(surface, pos)
            entities.append(Entity(entity_type, start, start + len(surface), surface))
        pos += len(line) + 1
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{name}.txt").write_text(text, encoding="utf-8")
    write_ann(folder / f"{name}.ann", entities)


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    root = tmp_path_factory.mktemp("corpus")
    for n in range(1, 5):
        write_protocol(root / "first", f"p{n}", n)
    for n in range(5, 8):
        write_protocol(root / "second", f"p{n}", n)
    return root / "first", root / "second"


def train(*args) -> dict:
    out = Path(args[args.index("--out") + 1])
    train_main([*map(str, args), "--no-relations", "--iterations", "20"])
    return json.loads((out / "meta.json").read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def two_folder_model(folders, tmp_path_factory):
    first, second = folders
    out = tmp_path_factory.mktemp("models") / "both"
    return out, train("--train", first, "--train", second, "--out", out)


def test_training_on_two_folders_records_both_with_counts_and_text_digests(folders, two_folder_model):
    first, second = folders
    _, meta = two_folder_model
    assert meta["trained_on"] == f"{folder_label(first)} (4 protocols) + {folder_label(second)} (3 protocols)"
    assert meta["training_data"]["folders"] == [{"folder": folder_label(first), "protocols": 4},
                                                {"folder": folder_label(second), "protocols": 3}]
    assert meta["training_data"]["protocols"] == meta["training_documents"] == 7
    texts = [d.text for f in folders for d in read_folder(f)]
    assert meta["training_data"]["text_sha256_16"] == sorted(text_digest(t) for t in texts)


def test_subset_every_keeps_every_nth_protocol_by_name(folders, tmp_path):
    first, _ = folders
    meta = train("--train", first, "--subset-every", 2, "--out", tmp_path / "half")
    assert meta["trained_on"] == f"{folder_label(first)} (2 protocols), one protocol in 2 kept"
    kept = [d for d in read_folder(first) if d.name in ("p1", "p3")]
    assert meta["training_data"]["text_sha256_16"] == sorted(text_digest(d.text) for d in kept)


def test_overlap_names_a_training_folder_and_protocols_with_a_trained_text(folders, two_folder_model, tmp_path):
    first, second = folders
    _, meta = two_folder_model
    assert training_overlap(meta, second, read_folder(second)) == (True, ["p5", "p6", "p7"])
    other = tmp_path / "other"
    other.mkdir()
    for suffix in (".txt", ".ann"):
        shutil.copy(first / f"p2{suffix}", other / f"copy{suffix}")
    write_protocol(other, "new", 40)
    assert training_overlap(meta, other, read_folder(other)) == (False, ["copy"])


def bench(*args):
    return subprocess.run([sys.executable, str(BENCH), *map(str, args)], capture_output=True, text=True)


def test_bench_refuses_a_model_on_a_folder_it_was_trained_on(folders, two_folder_model):
    model, _ = two_folder_model
    result = bench("--model", model, "--data", folders[1])
    assert result.returncode != 0
    assert f"error: {model} was trained on {folders[1]} (one of its training folders; 3 of 3 texts)" in result.stderr


def test_bench_refuses_a_folder_of_copies_of_trained_texts(folders, two_folder_model, tmp_path):
    model, _ = two_folder_model
    copies = tmp_path / "renamed"
    copies.mkdir()
    for n in (1, 6):
        for suffix in (".txt", ".ann"):
            shutil.copy(next(f for f in folders if (f / f"p{n}.txt").exists()) / f"p{n}{suffix}", copies / f"c{n}{suffix}")
    result = bench("--model", model, "--data", copies)
    assert result.returncode != 0
    assert "(all its protocols' texts; 2 of 2 texts)" in result.stderr


def test_bench_with_allow_trained_on_labels_every_table(folders, two_folder_model):
    model, _ = two_folder_model
    result = bench("--model", model, "--data", folders[0], "--allow-trained-on", "--repeat", "0")
    assert result.returncode == 0, result.stderr
    assert f"model scored: {model}" in result.stdout
    titles = [line for line in result.stdout.splitlines() if "span match" in line]
    assert len(titles) == 4
    assert all("[NOT HELD OUT: the model was trained on 4 of these 4 protocols]" in t for t in titles)


def test_the_shipped_model_trained_on_train_and_dev_and_the_train_only_one_records_so(data_root):
    shipped = json.loads((SHIPPED_MODEL_DIR / "meta.json").read_text(encoding="utf-8"))
    train_only = json.loads((TRAIN_ONLY_MODEL_DIR / "meta.json").read_text(encoding="utf-8"))
    assert shipped["training_data"]["folders"] == [{"folder": "wlp/train", "protocols": 370},
                                                   {"folder": "wlp/dev", "protocols": 122}]
    assert train_only["training_data"]["folders"] == [{"folder": "wlp/train", "protocols": 370}]
    train_texts = {text_digest(d.text) for d in read_folder(data_root / "wlp" / "train")}
    dev_texts = {text_digest(d.text) for d in read_folder(data_root / "wlp" / "dev")}
    assert set(train_only["training_data"]["text_sha256_16"]) == train_texts
    assert set(shipped["training_data"]["text_sha256_16"]) == train_texts | dev_texts


def test_bench_refuses_the_shipped_model_on_wlp_dev(data_root):
    result = bench("--model", SHIPPED_MODEL_DIR, "--data", data_root / "wlp" / "dev")
    assert result.returncode != 0
    assert "one of its training folders; 122 of 122 texts" in result.stderr
