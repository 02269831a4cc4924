"""One task per stage of a parse: ProtoRAG -> RefineChecker -> ActSchema. Each calls the stage
function of `protoact.pipeline` - never a re-implementation - on inputs stored by the previous task."""

from __future__ import annotations

from typing import Any

from protoact.ir import write_ir
from protoact.pipeline import ProtoRAGResult, act_schema, proto_rag, refine_checker
from protoact.store import tasknames
from protoact.store.parses.models import Stage
from protoact.store.parses.service import ClaimedStage

from protoact_worker import runtime
from protoact_worker.jobs import job_task, run_stage
from protoact_worker.settings import get_settings


def _parse_stage(task: Any, parse_id: str, stage: str, work: Any, record: Any) -> str:
    return run_stage(task, job_id=parse_id, stage=stage,
                     claim=lambda svc: svc.claim(parse_id, stage), work=work, record=record,
                     fail=lambda svc, job, problem: svc.fail(job, problem),
                     release=lambda svc, job, reason: svc.release(job, reason),
                     beat=lambda svc, job: svc.heartbeat(job))


@job_task(tasknames.PARSE_PROTO_RAG)
def proto_rag_task(self: Any, *, parse_id: str) -> str:
    def work(job: ClaimedStage) -> tuple[dict[str, Any], str | None]:
        backend = runtime.backend(job.backend, job.options.get("conventions"))
        use_rag = bool(job.options.get("use_rag", True))
        retriever = runtime.retriever(job.tenant_id) if use_rag else None
        top_k = int(job.options.get("top_k") or get_settings().retrieval_top_k)
        result = proto_rag(job.protocol_text, backend=backend, retriever=retriever, top_k=top_k if retriever else 0)
        return result.to_dict(), backend.model

    return _parse_stage(self, parse_id, Stage.PROTO_RAG.value, work,
                        lambda svc, job, res: svc.record_rag(job, res[0], res[1]))


@job_task(tasknames.PARSE_REFINE_CHECKER)
def refine_checker_task(self: Any, *, parse_id: str) -> str:
    def work(job: ClaimedStage) -> dict[str, Any]:
        rag = ProtoRAGResult.from_dict(job.rag_result)
        result = refine_checker(rag.y0, job.notes or "", rag.history, backend=runtime.backend(job.backend, job.options.get("conventions")),
                                protocol=job.protocol_text)
        return result.to_dict()

    return _parse_stage(self, parse_id, Stage.REFINE_CHECKER.value, work,
                        lambda svc, job, res: svc.record_refine(job, res))


@job_task(tasknames.PARSE_ACT_SCHEMA)
def act_schema_task(self: Any, *, parse_id: str) -> str:
    from protoact.pipeline import RefineResult

    def work(job: ClaimedStage) -> tuple[dict[str, Any], str]:
        final = (RefineResult.from_dict(job.refine_result).y1 if job.refine_result
                 else ProtoRAGResult.from_dict(job.rag_result).y0)
        require_valid = not bool(job.options.get("allow_invalid", False))
        sentences = ProtoRAGResult.from_dict(job.rag_result).sentences if job.rag_result else None
        result = act_schema(final, backend=runtime.backend(job.backend, job.options.get("conventions")),
                            require_valid=require_valid, sentences=sentences, protocol=job.protocol_text)
        return result.to_dict(), write_ir(final)

    return _parse_stage(self, parse_id, Stage.ACT_SCHEMA.value, work,
                        lambda svc, job, res: svc.record_schema(job, res[0], res[1]) is not None)
