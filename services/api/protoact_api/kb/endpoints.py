"""The knowledge base over REST: upload annotated examples, list, search, delete
(protoact.kb.KnowledgeBase: the Chroma server the workers use too, when PROTOACT_KB_URL is set).
Every call sees only the caller's tenant's entries."""

from __future__ import annotations

import re
import shutil
import tempfile
from pathlib import Path
from typing import Annotated, Any

from fastapi import APIRouter, Query, Request, status
from starlette.concurrency import run_in_threadpool

from protoact_api.deps import Admin, Reader, Settings
from protoact_api.kb.schemas import ExampleUpload, SearchHit

router = APIRouter(prefix="/v1/kb", tags=["knowledge base"])


def _kb(request: Request) -> Any:
    return request.app.state.kb()


def _write_upload(body: ExampleUpload, root: Path) -> Path:
    from protoact.biop2e import IR_FILE, PROTOCOL_FILE

    slug = re.sub(r"[^A-Za-z0-9._-]+", "-", body.title).strip("-.") or "example"
    root.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".upload-", dir=root))
    if body.text is not None:
        path = staging / f"{slug}.txt"
        path.write_text(body.text, encoding="utf-8")
    else:
        path = staging / slug
        path.mkdir()
        (path / PROTOCOL_FILE).write_text(body.protocol_text or "", encoding="utf-8")
        (path / IR_FILE).write_text(body.annotation or "", encoding="utf-8")
    return path


@router.post("/examples", status_code=status.HTTP_201_CREATED)
async def add_example(body: ExampleUpload, request: Request, settings: Settings, principal: Admin) -> dict[str, Any]:
    def add() -> dict[str, Any]:
        path = _write_upload(body, settings.kb_uploads_dir)
        try:  # the store keeps the text; the staged files are only its input
            return _kb(request).add([path], tenant=str(principal.tenant_id), source=f"upload:{body.title}").to_dict()
        finally:
            shutil.rmtree(path.parent, ignore_errors=True)

    return await run_in_threadpool(add)


@router.get("/examples")
async def list_examples(request: Request, principal: Reader) -> list[dict[str, Any]]:
    return await run_in_threadpool(lambda: _kb(request).list(tenant=str(principal.tenant_id)))


@router.get("/examples/{entry_id}")
async def get_example(entry_id: str, request: Request, principal: Reader) -> dict[str, Any]:
    return await run_in_threadpool(lambda: _kb(request).get(entry_id, tenant=str(principal.tenant_id)))


@router.get("/search", response_model=list[SearchHit])
async def search(request: Request, principal: Reader, q: Annotated[str, Query(min_length=1, max_length=100_000)],
                 k: Annotated[int, Query(ge=1, le=50)] = 5) -> list[SearchHit]:
    refs = await run_in_threadpool(lambda: _kb(request).search(q, k, tenant=str(principal.tenant_id)))
    return [SearchHit(**r.to_dict()) for r in refs]


@router.delete("/examples/{entry_id}")
async def delete_example(entry_id: str, request: Request, principal: Admin) -> dict[str, Any]:
    return await run_in_threadpool(lambda: _kb(request).remove(entry_id, tenant=str(principal.tenant_id)))
