"""Which knowledge base ProtoRAG retrieves from.

`--kb DIR...` names folders of annotated examples: they are chunked and embedded once into an
in-memory index cached per content (`protoact.kb.folder_index`; editing an example rebuilds it).
Without `--kb`, the persistent knowledge base (`PROTOACT_KB_DIR`, a Chroma store managed with
`protoact kb ...`) is used when it holds anything, and otherwise the project's bundled examples,
indexed like `--kb` folders. Only the persistent store starts Chroma: a one-off CLI parse does not
pay for it.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from protoact.config import ProtoActSettings, get_settings
from protoact.errors import InputFileError
from protoact.pipeline.types import Retriever


def _cache_dir(settings: ProtoActSettings) -> Path:
    return settings.kb_dir.parent / "kb-cache"


def _folder_index(settings: ProtoActSettings, folders: Sequence[Path]) -> Retriever:
    from protoact.kb.folder_index import FolderIndex

    return FolderIndex.open(folders, cache_dir=_cache_dir(settings), chunk_size=settings.kb_chunk_size,
                            chunk_overlap=settings.kb_chunk_overlap)


def open_retriever(kb_dirs: Sequence[Path] | None = None, settings: ProtoActSettings | None = None) -> Retriever | None:
    settings = settings or get_settings()
    if kb_dirs:
        for folder in kb_dirs:
            if not Path(folder).exists():
                raise InputFileError("knowledge-base folder not found", source=str(folder))
        return _folder_index(settings, list(kb_dirs))
    from protoact.kb import KnowledgeBase

    persistent = KnowledgeBase.from_settings(settings)  # cheap: opens nothing yet
    if persistent.path.exists() and persistent.count() > 0:
        return persistent
    if settings.examples_dir.is_dir() and any(settings.examples_dir.iterdir()):
        return _folder_index(settings, [settings.examples_dir])
    return None
