"""Revision tasks: reviewer notes -> RefineChecker on the latest revision -> ActSchema; an edited Y1
goes straight to ActSchema. A failure marks only this revision failed; earlier ones are untouched."""

from __future__ import annotations

from typing import Any

from protoact.errors import Conflict
from protoact.ir import parse_ir
from protoact.pipeline import act_schema, refine_checker
from protoact.store import tasknames
from protoact.store.parses.models import Stage
from protoact.store.parses.service import ClaimedStage

from protoact_worker import runtime
from protoact_worker.jobs import job_task, run_stage


def _revision_stage(task: Any, revision_id: str, stage: str, work: Any, record: Any) -> str:
    return run_stage(task, job_id=revision_id, stage=stage,
                     claim=lambda svc: svc.claim_revision(revision_id, stage), work=work, record=record,
                     fail=lambda svc, job, problem: svc.fail_revision(job, problem),
                     release=lambda svc, job, reason: svc.release_revision(job, reason),
                     beat=lambda svc, job: svc.heartbeat_revision(job))


@job_task(tasknames.REVISION_REFINE_CHECKER)
def revision_refine_checker_task(self: Any, *, revision_id: str) -> str:
    def work(job: ClaimedStage) -> dict[str, Any]:
        if job.base_y1 is None:
            raise Conflict("no earlier succeeded revision to refine")
        y0 = parse_ir(job.base_y1, strict=False).with_items(job.base_y1_items)
        result = refine_checker(y0, job.notes or "", list(job.base_history or []),
                                backend=runtime.backend(job.backend, (job.options or {}).get("conventions")), protocol=job.protocol_text)
        return result.to_dict()

    return _revision_stage(self, revision_id, Stage.REFINE_CHECKER.value, work,
                           lambda svc, job, res: svc.record_revision_refine(job, res))


@job_task(tasknames.REVISION_ACT_SCHEMA)
def revision_act_schema_task(self: Any, *, revision_id: str) -> str:
    def work(job: ClaimedStage) -> dict[str, Any]:
        y1 = parse_ir(job.y1 or "", strict=False).with_items(job.y1_items)
        require_valid = not bool(job.options.get("allow_invalid", False))
        return act_schema(y1, backend=runtime.backend(job.backend, (job.options or {}).get("conventions")),
                          require_valid=require_valid, sentences=job.base_sentences or None,
                          protocol=job.protocol_text).to_dict()

    return _revision_stage(self, revision_id, Stage.ACT_SCHEMA.value, work,
                           lambda svc, job, res: svc.record_revision_schema(job, res))
