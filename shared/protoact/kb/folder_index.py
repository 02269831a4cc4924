"""A read-only retriever over folders of annotated examples, searched in memory (no Chroma).

What `protoact parse --kb DIR...` and the bundled examples need is a fixed, small set of examples
searched by one query: the same chunks (the knowledge base's splitter and chunk settings), the same
MiniLM vectors and the same cosine distance as a `KnowledgeBase`, so the same references, but
without starting a Chroma client (about a second of imports) in every CLI run. Chroma is still what
the persistent, shared, writable knowledge base uses (`protoact.kb.store`).

The chunks and their vectors are cached in one `.npz` file per content: the cache key hashes the
entries' content ids (SHA-256 of the normalised text), titles, sources, the chunk settings and the
model, so an edited example gets a fresh index and never a stale one. A cache hit reads the
documents (to compute that key) and one small file; only a miss chunks and embeds.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from protoact.errors import InputError
from protoact.kb.documents import KBDocument, documents_from_path
from protoact.kb.minilm import MODEL_NAME, get_encoder
from protoact.pipeline.types import Reference

FORMAT_VERSION = 1


class FolderIndex:
    """Chunks of the examples under some folders with their embeddings; `search` like a KnowledgeBase."""

    def __init__(self, ids: list[str], texts: list[str], metadatas: list[dict[str, Any]], vectors: Any) -> None:
        self.ids, self.texts, self.metadatas, self.vectors = ids, texts, metadatas, vectors

    @classmethod
    def open(cls, folders: Sequence[Path], *, cache_dir: Path, chunk_size: int, chunk_overlap: int) -> FolderIndex:
        import numpy as np

        documents = _unique(doc for folder in folders for doc in documents_from_path(Path(folder)))
        key = _cache_key(documents, chunk_size, chunk_overlap)
        path = Path(cache_dir) / f"index-{key}.npz"
        if path.is_file():
            try:
                with np.load(path, allow_pickle=False) as data:
                    meta = json.loads(str(data["meta"]))
                    return cls(meta["ids"], meta["texts"], meta["metadatas"], np.array(data["vectors"]))
            except (OSError, ValueError, KeyError):
                pass  # unreadable (e.g. truncated): rebuild it below
        index = cls.build(documents, chunk_size=chunk_size, chunk_overlap=chunk_overlap)
        index._save(path)
        return index

    @classmethod
    def build(cls, documents: Sequence[KBDocument], *, chunk_size: int, chunk_overlap: int) -> FolderIndex:
        """Chunk and embed exactly as `KnowledgeBase.add` does (same ids and metadata keys)."""
        import numpy as np

        from protoact.kb.store import make_splitter

        splitter = make_splitter(chunk_size, chunk_overlap)
        now = datetime.now(UTC).isoformat(timespec="seconds")
        ids: list[str] = []
        texts: list[str] = []
        metas: list[dict[str, Any]] = []
        for doc in documents:
            chunks = [c for c in splitter.split_text(doc.text) if c.strip()]
            for i, chunk in enumerate(chunks):
                ids.append(f"{doc.entry_id}-{i:03d}")
                texts.append(chunk)
                metas.append({"entry_id": doc.entry_id, "title": doc.title, "source": doc.source, "kind": doc.kind,
                              "chunk": i, "n_chunks": len(chunks), "chars": len(doc.text),
                              "content_hash": doc.content_hash, "added_at": now,
                              "chunk_size": chunk_size, "chunk_overlap": chunk_overlap})
        vectors = get_encoder().encode(texts) if texts else np.zeros((0, 384), dtype=np.float32)
        return cls(ids, texts, metas, vectors)

    def _save(self, path: Path) -> None:
        import numpy as np

        path.parent.mkdir(parents=True, exist_ok=True)
        meta = json.dumps({"ids": self.ids, "texts": self.texts, "metadatas": self.metadatas}, ensure_ascii=False)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".index-", suffix=".npz")
        try:
            with os.fdopen(fd, "wb") as f:
                np.savez(f, meta=np.array(meta), vectors=self.vectors)
            os.replace(tmp, path)  # atomic: a concurrent run reads the old file or the new one, never half
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise

    def count(self) -> int:
        return len(self.ids)

    def search(self, text: str, k: int = 5) -> list[Reference]:
        """The k chunks closest to `text` by cosine distance (1 - cosine similarity), nearest first."""
        import numpy as np

        if not isinstance(text, str) or not text.strip():
            raise InputError("search text is empty")
        if not isinstance(k, int) or isinstance(k, bool) or k < 1:
            raise InputError(f"k must be a positive whole number, got {k!r}")
        if not self.ids:
            return []
        query = get_encoder().encode([text])[0]
        distances = 1.0 - self.vectors @ query
        order = np.argsort(distances, kind="stable")[:min(k, len(self.ids))]
        return [Reference(id=self.ids[i], source=self.metadatas[i].get("title") or self.metadatas[i].get("source", ""),
                          text=self.texts[i], distance=float(distances[i]), metadata=dict(self.metadatas[i]))
                for i in order]


def _unique(documents: Any) -> list[KBDocument]:
    """One document per content id, the first one seen (as `KnowledgeBase.add` keeps the first)."""
    seen: dict[str, KBDocument] = {}
    for doc in documents:
        seen.setdefault(doc.entry_id, doc)
    return list(seen.values())


def _cache_key(documents: Sequence[KBDocument], chunk_size: int, chunk_overlap: int) -> str:
    h = hashlib.sha256(f"v{FORMAT_VERSION}\n{MODEL_NAME}\n{chunk_size}\n{chunk_overlap}\n".encode())
    for doc in documents:
        h.update(f"{doc.entry_id}\t{doc.content_hash}\t{doc.title}\t{doc.source}\t{doc.kind}\n".encode())
    return h.hexdigest()[:20]
