"""The knowledge base of annotated examples that ProtoRAG retrieves from (Chroma + offline MiniLM)."""

from protoact.kb.documents import KBDocument, documents_from_path
from protoact.kb.store import AddReport, KBEntry, KnowledgeBase

__all__ = ["AddReport", "KBDocument", "KBEntry", "KnowledgeBase", "documents_from_path"]
