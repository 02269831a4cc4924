"""The NumPy MiniLM encoder against sentence-transformers (the reference implementation of the same
model), and the in-memory folder index against a real Chroma knowledge base of the same folders."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from protoact.kb import KnowledgeBase
from protoact.kb.folder_index import FolderIndex
from protoact.kb.minilm import EMBEDDING_DIM, get_encoder

REPO = Path(__file__).resolve().parents[3]

# Own sentences of different lengths, one longer than the model's 256-token window (truncated).
TEXTS = [
    "centrifuge tube",
    "  Spin the tubes at 1,500 rpm for five minutes, then pour off the liquid above the pellet.  ",
    "Warm the medium to 37 °C in a water bath before use; keep the serum on ice.",
    " ".join(f"Step {i}: rinse the plate with buffer and tap it dry on a paper towel." for i in range(40)),
]


def test_numpy_encoder_matches_sentence_transformers() -> None:
    st = pytest.importorskip("sentence_transformers", reason="the reference implementation is not installed")
    from protoact.kb.minilm import model_dir

    reference = st.SentenceTransformer(str(model_dir()), device="cpu").encode(
        TEXTS, normalize_embeddings=True, convert_to_numpy=True, show_progress_bar=False)
    ours = get_encoder().encode(TEXTS)
    assert ours.shape == (len(TEXTS), EMBEDDING_DIM) and ours.dtype == np.float32
    assert np.abs(ours - reference).max() < 1e-5
    assert np.allclose(np.linalg.norm(ours, axis=1), 1.0, atol=1e-6)


def test_encoder_is_per_text_and_deterministic() -> None:
    encoder = get_encoder()
    together = encoder.encode(TEXTS)
    alone = np.stack([encoder.encode([t])[0] for t in TEXTS])
    assert np.array_equal(together, alone)
    assert float(together[0] @ together[1]) < 0.9


def test_folder_index_returns_what_chroma_returns(tmp_path: Path, examples_dir: Path) -> None:
    kb = KnowledgeBase(tmp_path / "kb")
    kb.add([examples_dir])
    index = FolderIndex.open([examples_dir], cache_dir=tmp_path / "cache", chunk_size=1200, chunk_overlap=150)
    assert index.count() == len(kb._open().get(include=[])["ids"])
    queries = [TEXTS[1], TEXTS[2]] + [(REPO / "examples" / slug / "original_protocol.txt").read_text(encoding="utf-8")
                                      for slug in ("hek293-passage-trypsin", "thawing-frozen-cells")]
    for q in queries:
        ours, chroma = index.search(q, 5), kb.search(q, 5)
        assert [r.id for r in ours] == [r.id for r in chroma]
        assert [r.text for r in ours] == [r.text for r in chroma]
        assert [r.source for r in ours] == [r.source for r in chroma]
        assert [r.distance for r in ours] == pytest.approx([r.distance for r in chroma], abs=1e-5)
        for a, b in zip(ours, chroma, strict=True):
            assert {k: v for k, v in a.metadata.items() if k != "added_at"} == \
                   {k: v for k, v in b.metadata.items() if k != "added_at"}


def test_folder_index_cache_follows_the_content(tmp_path: Path) -> None:
    folder = tmp_path / "examples"
    folder.mkdir()
    note = folder / "washing.txt"
    note.write_text("Original Procedure:\nWash the pellet twice with cold buffer.\n", encoding="utf-8")
    cache = tmp_path / "cache"
    first = FolderIndex.open([folder], cache_dir=cache, chunk_size=1200, chunk_overlap=150)
    assert len(list(cache.glob("index-*.npz"))) == 1
    again = FolderIndex.open([folder], cache_dir=cache, chunk_size=1200, chunk_overlap=150)
    assert again.ids == first.ids and np.array_equal(again.vectors, first.vectors)

    note.write_text("Original Procedure:\nCount the cells in a haemocytometer.\n", encoding="utf-8")
    edited = FolderIndex.open([folder], cache_dir=cache, chunk_size=1200, chunk_overlap=150)
    assert edited.ids != first.ids  # new content id: a fresh index, not the stale one
    assert "haemocytometer" in edited.search("counting chamber", 1)[0].text
    assert len(list(cache.glob("index-*.npz"))) == 2

    for path in cache.glob("index-*.npz"):
        path.write_bytes(b"not a zip file")  # e.g. a truncated write
    rebuilt = FolderIndex.open([folder], cache_dir=cache, chunk_size=1200, chunk_overlap=150)
    assert rebuilt.ids == edited.ids
    assert json.loads(json.dumps([r.to_dict() for r in rebuilt.search("cells", 1)]))  # plain data
