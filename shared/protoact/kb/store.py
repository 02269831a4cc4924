"""The persistent knowledge base of annotated examples (ProtoRAG's retrieval side).

One *entry* is one annotated example (a BioP2E folder or a text file); it is identified by the
first 16 hex digits of the SHA-256 of its normalised text, so adding the same content twice (from
any path) is a no-op. An entry is stored as chunks (langchain-text-splitters, size and overlap
configurable) in a Chroma collection, embedded with the offline MiniLM model. One process alone
(the CLI) opens the folder itself (`PersistentClient`); when several processes share the knowledge
base (the API and its workers, on one host or many) they all talk to one Chroma server (`chroma
run`, `url=`/PROTOACT_KB_URL, through `HttpClient`), so a write by one is seen by the others at
once. Entries may belong to a tenant (metadata `tenant`): the service reads and writes only its
caller's.
`search(text, k)` returns the k chunks closest to the text (cosine distance) as `Reference`s, which
makes a `KnowledgeBase` a `protoact.pipeline.Retriever`.

Every public method returns plain JSON-able data (dicts, lists, `Reference.to_dict()`), so that the
REST service can expose it as is.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from protoact.config import ProtoActSettings, get_settings
from protoact.errors import BackendError, InputError, NotFound, ProtoActError, TransientBackendError
from protoact.kb.documents import KBDocument, documents_from_path
from protoact.pipeline.types import Reference

MIN_ID_PREFIX = 4
_client_lock = threading.Lock()
_OPEN_ATTEMPTS = 4


def _forget_chroma_system(path: Path) -> None:
    try:
        from chromadb.api.shared_system_client import SharedSystemClient
    except ImportError:
        return
    systems = SharedSystemClient._identifier_to_system
    for key in [k for k in systems if k in (str(path), str(Path(path).resolve()))]:
        systems.pop(key, None)


@dataclass
class KBEntry:
    id: str
    title: str
    source: str
    kind: str
    chunks: int
    chars: int
    content_hash: str
    added_at: str
    chunk_size: int
    chunk_overlap: int

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass
class AddReport:
    added: list[KBEntry] = field(default_factory=list)
    duplicates: list[dict[str, str]] = field(default_factory=list)  # {"id", "source", "existing_source"}
    duration_ms: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"added": [e.to_dict() for e in self.added], "duplicates": self.duplicates,
                "duration_ms": self.duration_ms}


def make_splitter(chunk_size: int, chunk_overlap: int) -> Any:
    if chunk_size < 50:
        raise InputError(f"chunk size {chunk_size} is too small (at least 50 characters)")
    if chunk_overlap < 0 or chunk_overlap >= chunk_size:
        raise InputError(f"chunk overlap {chunk_overlap} must be at least 0 and smaller than the chunk size {chunk_size}")
    from langchain_text_splitters import RecursiveCharacterTextSplitter

    # Blank lines separate Monitor Condition blocks and protocol steps; split there first.
    return RecursiveCharacterTextSplitter(chunk_size=chunk_size, chunk_overlap=chunk_overlap,
                                          separators=["\n\n", "\n", ". ", " ", ""], keep_separator=False)


class KnowledgeBase:
    """A Chroma-backed store of annotated examples. Cheap to construct; opens the store lazily."""

    def __init__(self, path: Path | str, *, collection: str = "protoact_examples", chunk_size: int = 1200,
                 chunk_overlap: int = 150, embedding: Any = None, batch_size: int | None = None,
                 url: str | None = None) -> None:
        self.path = Path(path).expanduser()
        self.url = url
        self.collection_name = collection
        self.chunk_size = chunk_size
        self.chunk_overlap = chunk_overlap
        self._embedding = embedding
        self.batch_size = batch_size  # None: the largest batch the Chroma client accepts
        self._collection: Any = None

    @classmethod
    def from_settings(cls, settings: ProtoActSettings | None = None, **overrides: Any) -> KnowledgeBase:
        s = settings or get_settings()
        kwargs: dict[str, Any] = {"collection": s.kb_collection, "chunk_size": s.kb_chunk_size,
                                  "chunk_overlap": s.kb_chunk_overlap, "url": s.kb_url}
        kwargs.update({k: v for k, v in overrides.items() if v is not None})
        return cls(kwargs.pop("path", s.kb_dir), **kwargs)

    # -- store -------------------------------------------------------------------------------

    @property
    def embedding(self) -> Any:
        if self._embedding is None:
            from protoact.kb.embedding import MiniLMEmbedding

            self._embedding = MiniLMEmbedding()
        return self._embedding

    def _open(self) -> Any:
        if self._collection is not None:
            return self._collection
        last: Exception | None = None
        for attempt in range(_OPEN_ATTEMPTS):
            try:
                with _client_lock:
                    self._collection = self._connect()
                return self._collection
            except ProtoActError:
                raise
            except OSError as exc:
                raise BackendError(f"cannot open the knowledge base: {exc}", source=self.location) from exc
            except Exception as exc:  # chromadb raises many types (ValueError, its own errors, sqlite3)
                last = exc
                # Chroma caches a process-wide "system" per path *before* starting it, so one failed
                # start (e.g. SQLite locked by another process opening the same store) would poison
                # every later client in this process. Drop it and try again shortly.
                _forget_chroma_system(self.path)
                time.sleep(0.2 * (attempt + 1))
        # Still failing after retries: most likely contention, so let callers (Celery) retry later.
        raise TransientBackendError(f"cannot open the knowledge base: {type(last).__name__}: {last}",
                                    source=self.location) from last

    def _connect(self) -> Any:
        import chromadb
        from chromadb.config import Settings

        settings = Settings(anonymized_telemetry=False, allow_reset=False)
        if self.url:
            from urllib.parse import urlsplit

            u = urlsplit(self.url)
            client = chromadb.HttpClient(host=u.hostname or "127.0.0.1", port=u.port or 8000,
                                         ssl=u.scheme == "https", settings=settings)
        else:
            self.path.mkdir(parents=True, exist_ok=True)
            client = chromadb.PersistentClient(path=str(self.path), settings=settings)
        return client.get_or_create_collection(
            self.collection_name, embedding_function=self.embedding,
            configuration={"hnsw": {"space": "cosine"}},
            metadata={"description": "ProtoAct annotated examples"})

    @property
    def location(self) -> str:
        return self.url or str(self.path)

    @staticmethod
    def _where(tenant: str | None, **fields: Any) -> dict[str, Any] | None:
        clauses = [{k: v} for k, v in fields.items()] + ([{"tenant": tenant}] if tenant else [])
        if not clauses:
            return None
        return clauses[0] if len(clauses) == 1 else {"$and": clauses}

    def _metadatas(self, where: dict[str, Any] | None = None) -> tuple[list[str], list[dict[str, Any]]]:
        try:
            got = self._open().get(where=where, include=["metadatas"])
        except ProtoActError:
            raise
        except Exception as exc:
            raise BackendError(f"knowledge base read failed: {type(exc).__name__}: {exc}", source=self.location) from exc
        return list(got["ids"]), [dict(m or {}) for m in got["metadatas"]]

    # -- queries -----------------------------------------------------------------------------

    def list(self, tenant: str | None = None) -> list[dict[str, Any]]:
        """Every entry (one per annotated example), sorted by title."""
        return [e.to_dict() for e in self._entries(tenant).values()]

    def _entries(self, tenant: str | None = None) -> dict[str, KBEntry]:
        _, metas = self._metadatas(self._where(tenant))
        entries: dict[str, KBEntry] = {}
        for m in metas:
            eid = m.get("entry_id")
            if not eid or eid in entries:
                continue
            entries[eid] = KBEntry(id=eid, title=m.get("title", ""), source=m.get("source", ""),
                                   kind=m.get("kind", ""), chunks=int(m.get("n_chunks", 0)),
                                   chars=int(m.get("chars", 0)), content_hash=m.get("content_hash", ""),
                                   added_at=m.get("added_at", ""), chunk_size=int(m.get("chunk_size", 0)),
                                   chunk_overlap=int(m.get("chunk_overlap", 0)))
        return dict(sorted(entries.items(), key=lambda kv: (kv[1].title, kv[0])))

    def count(self, tenant: str | None = None) -> int:
        """Number of entries."""
        return len(self._entries(tenant))

    def is_empty(self, tenant: str | None = None) -> bool:
        """No chunk at all (of this tenant): one cheap call, for callers that poll it per job."""
        collection = self._open()
        try:
            if tenant is None:
                return collection.count() == 0
            return not collection.get(where=self._where(tenant), limit=1, include=[])["ids"]
        except Exception as exc:
            raise BackendError(f"knowledge base read failed: {type(exc).__name__}: {exc}", source=self.location) from exc

    def get(self, entry_id: str, tenant: str | None = None) -> dict[str, Any]:
        return self._resolve(entry_id, tenant).to_dict()

    def for_tenant(self, tenant: str | None) -> Any:
        """A `protoact.pipeline.Retriever` over this tenant's entries only."""
        kb = self

        class TenantRetriever:
            def search(self, text: str, k: int = 5) -> list[Reference]:
                return kb.search(text, k, tenant=tenant)

        return TenantRetriever()

    def search(self, text: str, k: int = 5, tenant: str | None = None) -> list[Reference]:
        """The k chunks closest to `text` (cosine distance, nearest first)."""
        if not isinstance(text, str) or not text.strip():
            raise InputError("search text is empty")
        if not isinstance(k, int) or isinstance(k, bool) or k < 1:
            raise InputError(f"k must be a positive whole number, got {k!r}")
        collection = self._open()
        try:
            n = collection.count()
            if n == 0:
                return []
            query = self.embedding.embed_query([text])
            got = collection.query(query_embeddings=query, n_results=min(k, n), where=self._where(tenant),
                                   include=["documents", "metadatas", "distances"])
        except ProtoActError:
            raise
        except Exception as exc:
            raise BackendError(f"knowledge base search failed: {type(exc).__name__}: {exc}",
                               source=self.location) from exc
        refs = []
        for cid, doc, meta, dist in zip(got["ids"][0], got["documents"][0], got["metadatas"][0],
                                        got["distances"][0], strict=True):
            meta = dict(meta or {})
            refs.append(Reference(id=cid, source=meta.get("title") or meta.get("source", ""), text=doc,
                                  distance=float(dist), metadata=meta))
        return refs

    # -- changes -----------------------------------------------------------------------------

    def add(self, paths: Iterable[Path | str] | Path | str, *, tenant: str | None = None,
            source: str | None = None) -> AddReport:
        """Add every example under `paths`. All inputs are read, chunked and embedded before anything
        is written; a failure at any point leaves the knowledge base as it was."""
        started = time.perf_counter()
        paths = [Path(paths)] if isinstance(paths, str | Path) else [Path(p) for p in paths]
        if not paths:
            raise InputError("no paths given")
        splitter = make_splitter(self.chunk_size, self.chunk_overlap)
        documents: list[KBDocument] = []
        for p in paths:
            documents.extend(documents_from_path(p))

        if source is not None:  # what to record instead of a server-side path (API uploads)
            documents = [KBDocument(title=d.title, source=source, kind=d.kind, text=d.text) for d in documents]
        existing = {e.id: e for e in self._entries(tenant).values()}
        report = AddReport()
        fresh: dict[str, KBDocument] = {}
        for doc in documents:
            known = existing.get(doc.entry_id) or fresh.get(doc.entry_id)
            if known is not None:
                report.duplicates.append({"id": doc.entry_id, "source": doc.source, "existing_source": known.source})
            else:
                fresh[doc.entry_id] = doc

        ids: list[str] = []
        texts: list[str] = []
        metas: list[dict[str, Any]] = []
        now = datetime.now(UTC).isoformat(timespec="seconds")
        for doc in fresh.values():
            chunks = [c for c in splitter.split_text(doc.text) if c.strip()]
            entry = KBEntry(id=doc.entry_id, title=doc.title, source=doc.source, kind=doc.kind, chunks=len(chunks),
                            chars=len(doc.text), content_hash=doc.content_hash, added_at=now,
                            chunk_size=self.chunk_size, chunk_overlap=self.chunk_overlap)
            report.added.append(entry)
            for i, chunk in enumerate(chunks):
                # Chunk ids are unique per tenant: two tenants may hold the same example.
                ids.append(f"{tenant}:{doc.entry_id}-{i:03d}" if tenant else f"{doc.entry_id}-{i:03d}")
                texts.append(chunk)
                metas.append({"entry_id": doc.entry_id, "title": doc.title, "source": doc.source, "kind": doc.kind,
                              "chunk": i, "n_chunks": len(chunks), "chars": len(doc.text),
                              "content_hash": doc.content_hash, "added_at": now,
                              "chunk_size": self.chunk_size, "chunk_overlap": self.chunk_overlap,
                              **({"tenant": tenant} if tenant else {})})
        if ids:
            try:
                vectors = self.embedding(texts)
            except ProtoActError:
                raise
            except Exception as exc:
                raise BackendError(f"embedding failed: {type(exc).__name__}: {exc}") from exc
            self._write(ids, texts, metas, vectors)
        report.duration_ms = (time.perf_counter() - started) * 1000
        return report

    def _write(self, ids: Sequence[str], texts: Sequence[str], metas: Sequence[dict[str, Any]],
               vectors: Sequence[Any]) -> None:
        collection = self._open()
        written: list[str] = []
        try:
            batch = max(1, int(self.batch_size or collection._client.get_max_batch_size()))
            for start in range(0, len(ids), batch):
                end = start + batch
                collection.add(ids=list(ids[start:end]), documents=list(texts[start:end]),
                               metadatas=list(metas[start:end]), embeddings=list(vectors[start:end]))
                written.extend(ids[start:end])
        except Exception as exc:
            if written:
                try:
                    collection.delete(ids=written)
                except Exception as undo_exc:
                    raise BackendError(f"knowledge base write failed ({exc}) and could not be undone: {undo_exc}",
                                       source=self.location) from exc
            raise BackendError(f"knowledge base write failed, nothing was added: {type(exc).__name__}: {exc}",
                               source=self.location) from exc

    def _resolve(self, entry_id: str, tenant: str | None = None) -> KBEntry:
        entry_id = (entry_id or "").strip()
        entries = self._entries(tenant)
        if entry_id in entries:
            return entries[entry_id]
        if len(entry_id) >= MIN_ID_PREFIX:
            matches = [e for eid, e in entries.items() if eid.startswith(entry_id)]
            if len(matches) == 1:
                return matches[0]
            if len(matches) > 1:
                raise InputError(f"id prefix {entry_id!r} matches {len(matches)} entries; give more characters")
        raise NotFound(f"no knowledge-base entry {entry_id!r} (see `protoact kb list`)")

    def remove(self, entry_id: str, tenant: str | None = None) -> dict[str, Any]:
        """Remove one entry (its id, or a unique prefix of at least 4 characters); returns it."""
        entry = self._resolve(entry_id, tenant)
        ids, _ = self._metadatas(where=self._where(tenant, entry_id=entry.id))
        try:
            self._open().delete(ids=ids)
        except Exception as exc:
            raise BackendError(f"knowledge base delete failed: {type(exc).__name__}: {exc}",
                               source=self.location) from exc
        return entry.to_dict()
