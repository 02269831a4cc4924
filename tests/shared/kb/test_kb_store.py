"""KnowledgeBase against a real Chroma PersistentClient in tmp_path with the offline MiniLM model."""

from __future__ import annotations

import shutil
from itertools import pairwise
from pathlib import Path

import pytest
from protoact.errors import BackendError, InputError, InputFileError, NotFound
from protoact.kb import KnowledgeBase
from protoact.kb.embedding import EMBEDDING_DIM, MiniLMEmbedding
from protoact.pipeline.types import Reference

SLUGS = {"hek293-passage-trypsin", "hela-seeding-96-well", "pbmc-isolation-ficoll"}


def test_add_list_search_remove(kb: KnowledgeBase, examples_dir: Path) -> None:
    report = kb.add([examples_dir])
    assert {e.title for e in report.added} == SLUGS
    assert report.duplicates == []
    entries = kb.list()
    assert {e["title"] for e in entries} == SLUGS
    for e in entries:
        assert len(e["id"]) == 16 and e["kind"] == "biop2e" and e["chunks"] >= 1
        assert e["chunk_size"] == 1200 and e["chunk_overlap"] == 150

    refs = kb.search("Detach HEK293 cells with trypsin-EDTA and split them 1:5 into a new flask", 5)
    assert 1 <= len(refs) <= 5
    assert all(isinstance(r, Reference) for r in refs)
    distances = [r.distance for r in refs]
    assert distances == sorted(distances)
    assert refs[0].source == "hek293-passage-trypsin"
    assert refs[0].id.startswith(refs[0].metadata["entry_id"])
    assert refs[0].to_dict()["text"] == refs[0].text  # JSON-able

    hela = next(e for e in entries if e["title"] == "hela-seeding-96-well")
    removed = kb.remove(hela["id"][:6])  # a unique prefix works
    assert removed["id"] == hela["id"]
    assert {e["title"] for e in kb.list()} == SLUGS - {"hela-seeding-96-well"}
    assert all(r.metadata["entry_id"] != hela["id"] for r in kb.search("seed 100 μL per well in a 96-well plate", 10))
    with pytest.raises(NotFound):
        kb.remove(hela["id"])


def test_persists_across_instances(tmp_path: Path, examples_dir: Path) -> None:
    KnowledgeBase(tmp_path / "kb").add([examples_dir / "pbmc-isolation-ficoll"])
    again = KnowledgeBase(tmp_path / "kb")
    assert [e["title"] for e in again.list()] == ["pbmc-isolation-ficoll"]


def test_dedupe_by_content_hash(kb: KnowledgeBase, examples_dir: Path, tmp_path: Path) -> None:
    first = kb.add([examples_dir / "hek293-passage-trypsin"])
    assert len(first.added) == 1
    copy = tmp_path / "copy" / "renamed-folder"
    shutil.copytree(examples_dir / "hek293-passage-trypsin", copy)
    second = kb.add([copy, examples_dir / "hek293-passage-trypsin"])
    assert second.added == []
    assert [d["id"] for d in second.duplicates] == [first.added[0].id] * 2
    assert kb.count() == 1
    # the same content twice in one call is stored once
    fresh = KnowledgeBase(tmp_path / "kb2")
    report = fresh.add([examples_dir / "pbmc-isolation-ficoll", examples_dir / "pbmc-isolation-ficoll"])
    assert len(report.added) == 1 and len(report.duplicates) == 1 and fresh.count() == 1
    # changed content is a new entry
    (copy / "original_protocol.txt").write_text("Initial state: something else entirely.\n", encoding="utf-8")
    assert len(kb.add([copy]).added) == 1 and kb.count() == 2


def test_centrifugation_query_ranks_a_centrifugation_example_first(kb: KnowledgeBase, examples_dir: Path,
                                                                     plain_files: Path) -> None:
    kb.add([examples_dir, plain_files])
    refs = kb.search("Centrifuge the cell suspension at 300 × g for 10 min and discard the supernatant", 5)
    assert refs[0].source in {"hek293-passage-trypsin", "pbmc-isolation-ficoll"}
    assert "centrifug" in refs[0].text.lower()
    refs = kb.search("Read the absorbance of the 96-well plate at 450 nm after adding CCK-8", 3)
    assert refs[0].source == "plate_reading"
    refs = kb.search("Cut the tissue into 1 mm³ fragments with scissors", 3)
    assert refs[0].source == "tissue_mincing"


def test_plain_text_files(kb: KnowledgeBase, plain_files: Path) -> None:
    report = kb.add([plain_files / "plate_reading.txt"])
    assert report.added[0].kind == "text" and report.added[0].title == "plate_reading"
    assert kb.search("microplate reader", 1)[0].text.startswith("Original Procedure:")


def test_failed_ingest_leaves_kb_unchanged(kb: KnowledgeBase, examples_dir: Path, tmp_path: Path) -> None:
    kb.add([examples_dir / "hela-seeding-96-well"])
    before = kb.list()
    binary = tmp_path / "blob.txt"
    binary.write_bytes(b"\x00\x01binary")
    with pytest.raises(InputFileError, match=r"blob\.txt"):
        kb.add([examples_dir / "hek293-passage-trypsin", binary])
    half = tmp_path / "half-folder"
    half.mkdir()
    (half / "original_protocol.txt").write_text("Centrifuge at 300 g.\n", encoding="utf-8")
    with pytest.raises(InputFileError, match=r"monitor_subtask_annotation\.txt"):
        kb.add([examples_dir / "pbmc-isolation-ficoll", half])
    bad_ir = tmp_path / "bad-ir"
    shutil.copytree(examples_dir / "pbmc-isolation-ficoll", bad_ir)
    (bad_ir / "monitor_subtask_annotation.txt").write_text("just prose, no blocks\n", encoding="utf-8")
    with pytest.raises(InputFileError, match="Monitor Condition"):
        kb.add([bad_ir])
    with pytest.raises(InputFileError, match="not found"):
        kb.add([tmp_path / "missing"])
    assert kb.list() == before


class _FaultyEmbedding(MiniLMEmbedding):
    """Fault injection, not a double of Chroma: real MiniLM vectors for the first `good` texts, then
    vectors of the wrong dimension, which the real Chroma store rejects in a later write batch."""

    def __init__(self, good: int) -> None:
        super().__init__()
        self.good = good

    def __call__(self, input):  # type: ignore[override]
        vectors = super().__call__(input)
        return [v if i < self.good else v[:3] for i, v in enumerate(vectors)]


def test_failure_in_a_later_write_batch_is_undone(tmp_path: Path, examples_dir: Path) -> None:
    path = tmp_path / "kb"
    KnowledgeBase(path).add([examples_dir / "hela-seeding-96-well"])
    faulty = KnowledgeBase(path, chunk_size=300, chunk_overlap=0, embedding=_FaultyEmbedding(good=4), batch_size=4)
    with pytest.raises(BackendError, match="nothing was added"):
        faulty.add([examples_dir / "pbmc-isolation-ficoll"])
    kb = KnowledgeBase(path)
    assert [e["title"] for e in kb.list()] == ["hela-seeding-96-well"]
    ids, _ = kb._metadatas()
    assert all(i.startswith(kb.list()[0]["id"]) for i in ids)  # no stray chunks of the failed entry


def test_chunking_parameters(tmp_path: Path, examples_dir: Path) -> None:
    coarse = KnowledgeBase(tmp_path / "coarse", chunk_size=4000, chunk_overlap=0)
    fine = KnowledgeBase(tmp_path / "fine", chunk_size=300, chunk_overlap=80)
    coarse.add([examples_dir / "hek293-passage-trypsin"])
    fine.add([examples_dir / "hek293-passage-trypsin"])
    (c,), (f,) = coarse.list(), fine.list()
    assert c["id"] == f["id"]  # identity is the content, not the chunking
    assert f["chunks"] > c["chunks"] >= 1
    assert (f["chunk_size"], f["chunk_overlap"]) == (300, 80)
    texts = [r.text for r in sorted(fine.search("HEK293 trypsin", 100), key=lambda r: r.metadata["chunk"])]
    assert len(texts) == f["chunks"]
    assert max(len(t) for t in texts) <= 300
    shared = sum(1 for a, b in pairwise(texts) if any(a.endswith(b[:n]) for n in range(15, 81)))
    assert shared >= 1  # neighbouring chunks overlap
    for size, overlap in ((10, 0), (300, 300), (300, -1)):
        with pytest.raises(InputError):
            KnowledgeBase(tmp_path / "x", chunk_size=size, chunk_overlap=overlap).add([examples_dir])


def test_search_input_checks(kb: KnowledgeBase, examples_dir: Path) -> None:
    assert kb.search("anything", 5) == []  # empty KB
    kb.add([examples_dir / "hela-seeding-96-well"])
    with pytest.raises(InputError):
        kb.search("   ", 5)
    with pytest.raises(InputError):
        kb.search("trypan blue", 0)
    assert len(kb.search("trypan blue", 1000)) == kb.list()[0]["chunks"]


def test_embedding_is_offline_minilm() -> None:
    vectors = MiniLMEmbedding()(["centrifuge tube", "centrifuge tube", "incubator"])
    assert len(vectors) == 3 and len(vectors[0]) == EMBEDDING_DIM
    assert float(vectors[0] @ vectors[1]) == pytest.approx(1.0, abs=1e-5)
    assert float(vectors[0] @ vectors[2]) < 0.9


def test_a_poisoned_chroma_system_in_this_process_is_dropped_and_reopened(tmp_path: Path, examples_dir: Path) -> None:
    """Chroma caches a per-path system before starting it; a start that failed (e.g. SQLite locked
    by another process) leaves a broken one behind. Opening must recover instead of failing forever."""
    from chromadb.api.shared_system_client import SharedSystemClient

    class BrokenSystem:
        settings = None

        def instance(self, *_):
            raise AttributeError("'RustBindingsAPI' object has no attribute 'bindings'")

    path = tmp_path / "kb"
    KnowledgeBase(path).add([examples_dir / "hek293-passage-trypsin"])
    SharedSystemClient._identifier_to_system[str(path)] = BrokenSystem()
    try:
        assert KnowledgeBase(path).count() > 0
    finally:
        SharedSystemClient._identifier_to_system.pop(str(path), None)
