"""Which knowledge base ProtoRAG retrieves from.

`--kb DIR...` names folders of annotated examples: they are ingested into a Chroma store cached per
set of folders (re-ingesting is a no-op thanks to content-hash de-duplication). Without `--kb`, the
persistent knowledge base (`PROTOACT_KB_DIR`, managed with `protoact kb ...`) is used when it holds
anything, and otherwise the project's bundled examples.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path

from protoact.config import ProtoActSettings, get_settings
from protoact.errors import InputFileError
from protoact.pipeline.types import Retriever


def _cache_path(settings: ProtoActSettings, folders: Sequence[Path]) -> Path:
    key = hashlib.sha256("\n".join(sorted(str(Path(f).resolve()) for f in folders)).encode()).hexdigest()[:16]
    return settings.kb_dir.parent / "kb-cache" / key


def open_retriever(kb_dirs: Sequence[Path] | None = None, settings: ProtoActSettings | None = None) -> Retriever | None:
    from protoact.kb import KnowledgeBase

    settings = settings or get_settings()
    if kb_dirs:
        for folder in kb_dirs:
            if not Path(folder).exists():
                raise InputFileError("knowledge-base folder not found", source=str(folder))
        kb = KnowledgeBase.from_settings(settings, path=_cache_path(settings, kb_dirs))
        kb.add(list(kb_dirs))
        return kb
    persistent = KnowledgeBase.from_settings(settings)
    if persistent.path.exists() and persistent.count() > 0:
        return persistent
    if settings.examples_dir.is_dir() and any(settings.examples_dir.iterdir()):
        kb = KnowledgeBase.from_settings(settings, path=_cache_path(settings, [settings.examples_dir]))
        kb.add([settings.examples_dir])
        return kb
    return None
