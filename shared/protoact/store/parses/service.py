"""Parses, their stages and their revisions. The SQL row is the job's state: a worker claims a
stage with a conditional UPDATE, works outside any transaction, then records the result only if it
still holds the claim. Recording chains the next stage through the outbox (sent after commit)."""

from __future__ import annotations

import difflib
import json
import secrets
import uuid
from dataclasses import dataclass
from datetime import datetime, timedelta
from typing import Any

from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from protoact.errors import Conflict, InputError, IRSyntaxError, NotFound, ValidationFailed
from protoact.pipeline.backends import BACKENDS
from protoact.store import outbox, tasknames
from protoact.store.callbacks.service import CallbackService
from protoact.store.db import utcnow
from protoact.store.ids import parse_id as to_uuid
from protoact.store.parses.models import ACTIVE, Approval, JobStatus, Parse, Revision, RevisionKind, Stage
from protoact.store.parses.repository import ParseRepository
from protoact.store.protocols.models import Protocol
from protoact.store.values import check_value

DEFAULT_OPTIONS = {"use_rag": True, "top_k": 5, "allow_invalid": False}


class RawJSON:
    """A JSON value exactly as the database stored it (valid JSON text), for encoders that can embed
    it without parsing (orjson.Fragment). A plain class, not a dataclass: encoders must not take it
    apart."""

    __slots__ = ("text",)

    def __init__(self, text: str):
        self.text = text

    @classmethod
    def of(cls, text: str | None) -> RawJSON | None:
        return None if text is None or text == "null" else cls(text)


def _utc(value: datetime | None) -> datetime | None:
    from datetime import UTC

    if value is None:
        return None
    return value.replace(tzinfo=UTC) if value.tzinfo is None else value.astimezone(UTC)


def _ms(a: datetime | None, b: datetime | None) -> float | None:
    return round((b - a).total_seconds() * 1000, 3) if a and b else None


def validation_report(violations: list[dict[str, Any]]) -> dict[str, Any]:
    return {"valid": not violations, "violations": violations}


@dataclass
class ClaimedStage:
    """What a worker needs to run one stage, read while claiming (no session needed afterwards)."""

    id: uuid.UUID
    token: str
    stage: str
    backend: str
    options: dict[str, Any]
    protocol_text: str
    notes: str | None = None
    rag_result: dict[str, Any] | None = None
    refine_result: dict[str, Any] | None = None
    base_y1: str | None = None
    base_y1_items: list[Any] | None = None
    base_history: list[Any] | None = None
    base_sentences: list[Any] | None = None  # the base revision's sentence records, re-linked to the new program
    y1: str | None = None
    y1_items: list[Any] | None = None
    timings: dict[str, Any] | None = None
    created_at: datetime | None = None
    started_at: datetime | None = None
    callback_url: str | None = None
    tenant_id: uuid.UUID | None = None


class ParseService:
    def __init__(self, session: Session, *, stale_after_s: float = 20.0, max_attempts: int = 30,
                 tenant_id: uuid.UUID | None = None):
        self.session = session
        # Reads by id are scoped to this tenant (None: internal callers such as the worker).
        self.tenant_id = tenant_id
        self.repo = ParseRepository(session)
        self.stale_after = timedelta(seconds=stale_after_s)
        # Claims over all stages, retries and sweeps; past this a parse that keeps killing its worker
        # (hard time limit, OOM) is failed instead of being re-run forever.
        self.max_attempts = max_attempts

    # -- reading -------------------------------------------------------------------------------
    def get(self, parse_id: str | uuid.UUID) -> Parse:
        row = self.repo.get(to_uuid(parse_id, "parse"))
        if row is None or (self.tenant_id is not None and row.tenant_id != self.tenant_id):
            raise NotFound(f"no parse {str(parse_id)!r}")
        return row

    def get_with_current(self, parse_id: str | uuid.UUID) -> tuple[Parse, Revision | None, Approval | None]:
        found = self.repo.get_with_current(to_uuid(parse_id, "parse"), self.tenant_id)
        if found is None:
            raise NotFound(f"no parse {str(parse_id)!r}")
        return found

    def current_view(self, parse_id: str | uuid.UUID) -> dict[str, Any]:
        """The parse as GET /v1/parses/{id} shows it; JSON values are `RawJSON` (stored text, undecoded)."""
        row = self.repo.current_view(to_uuid(parse_id, "parse"), self.tenant_id)
        if row is None:
            raise NotFound(f"no parse {str(parse_id)!r}")
        (pid, protocol_id, batch_id, status, stage, error, backend, model, options, notes, y0, refine_y1, timings,
         attempts, created_at, started_at, finished_at, number, rev_y1, program, validation, trace, sentences,
         approved_number, approved_by, approved_by_key_id, approved_at) = row
        approved = None if approved_number is None else {
            "revision": approved_number, "approved_by": approved_by, "approved_by_key_id": approved_by_key_id,
            "approved_at": _utc(approved_at)}
        return {"id": pid, "protocol_id": protocol_id, "batch_id": batch_id, "status": status, "stage": stage,
                "error": RawJSON.of(error), "backend": backend, "model": model, "options": RawJSON.of(options),
                "notes": notes, "y0": y0, "y1": rev_y1 if number is not None else refine_y1,
                "program": RawJSON.of(program), "validation": RawJSON.of(validation), "revision": number,
                "trace": RawJSON.of(trace) or [], "sentences": RawJSON.of(sentences) or [], "approved": approved,
                "timings": RawJSON.of(timings) or {}, "attempts": attempts, "created_at": _utc(created_at),
                "started_at": _utc(started_at), "finished_at": _utc(finished_at)}

    def current_revision(self, parse: Parse) -> Revision | None:
        return self.repo.latest_succeeded(parse.id)

    def current_revisions(self, parse_ids: list[uuid.UUID]) -> dict[uuid.UUID, Revision]:
        return self.repo.latest_succeeded_many(parse_ids)

    def latest_approvals(self, parse_ids: list[uuid.UUID]) -> dict[uuid.UUID, Approval]:
        return self.repo.latest_approvals(parse_ids)

    def revisions(self, parse: Parse) -> list[Revision]:
        return self.repo.revisions(parse.id)

    def get_revision(self, parse: Parse, number: int) -> Revision:
        row = self.repo.revision_by_number(parse.id, number)
        if row is None:
            raise NotFound(f"parse {parse.id} has no revision {number}")
        return row

    def previous_succeeded(self, rev: Revision) -> Revision | None:
        return self.repo.latest_succeeded(rev.parse_id, before_number=rev.number)

    def search(self, **filters: Any) -> tuple[list[Parse], int]:
        return self.repo.search(tenant_id=self.tenant_id, **filters)

    # -- approval ------------------------------------------------------------------------------
    def approve(self, parse: Parse, number: int, *, approved_by: str, key_id: str | None) -> tuple[Approval, bool]:
        """Record that `approved_by` approved revision `number` (returns it and whether it is new).
        Only a finished revision whose program passes validation can be approved."""
        rev = self.get_revision(parse, number)
        if rev.status != JobStatus.SUCCEEDED.value or rev.program is None:
            raise Conflict(f"revision {number} is {rev.status}; only a succeeded revision can be approved")
        problems = (rev.validation or {}).get("violations") or []
        if problems:
            raise Conflict(f"revision {number} has {len(problems)} validation problem(s); fix them before approving",
                           details=problems)
        existing = self.repo.approval_of(rev.id)
        if existing is not None:
            return existing, False
        row = Approval(parse_id=parse.id, revision_id=rev.id, revision_number=rev.number, approved_by=approved_by,
                       approved_by_key_id=uuid.UUID(key_id) if key_id else None, approved_at=utcnow())
        self.repo.add(row)
        self.repo.event(parse.id, "revision_approved", revision_id=rev.id, detail={"approved_by": approved_by})
        return row, True

    def approvals(self, parse: Parse) -> list[Approval]:
        return self.repo.approvals(parse.id)

    def approved_revision(self, parse: Parse) -> tuple[Revision, Approval]:
        """The most recently approved revision; NotFound until a reviewer approves one."""
        approval = self.repo.latest_approval(parse.id)
        if approval is None:
            raise NotFound(f"parse {parse.id} has no approved revision yet")
        return self.repo.get_revision(approval.revision_id), approval

    def events(self, parse: Parse) -> list[Any]:
        return self.repo.events(parse.id)

    def for_protocol(self, protocol: Protocol) -> list[tuple[Parse, Revision | None]]:
        """The protocol's parses, oldest first, each with its current revision."""
        parses = self.repo.list_for_protocol(protocol.id)
        current = self.repo.latest_succeeded_many([p.id for p in parses])
        return [(p, current.get(p.id)) for p in parses]

    # -- creating ------------------------------------------------------------------------------
    def create(self, protocol: Protocol, *, backend: str, options: dict[str, Any] | None = None,
               notes: str | None = None, batch_id: uuid.UUID | None = None, enqueue: bool = True) -> Parse:
        if backend not in BACKENDS:
            raise InputError(f"unknown backend {backend!r}; choose one of: {', '.join(BACKENDS)}",
                             details=[{"pointer": "/backend", "message": f"one of {', '.join(BACKENDS)}"}])
        opts = {**DEFAULT_OPTIONS, **(options or {})}
        notes = notes if notes and notes.strip() else None
        check_value({"notes": notes, "options": opts}, what="the parse")
        row = Parse(tenant_id=protocol.tenant_id, protocol_id=protocol.id, batch_id=batch_id, backend=backend, options=opts, notes=notes,
                    status=JobStatus.QUEUED.value, stage=Stage.PROTO_RAG.value, timings={})
        self.repo.add(row)
        self.repo.event(row.id, "queued", stage=row.stage)
        if enqueue:
            outbox.enqueue(self.session, tasknames.PARSE_PROTO_RAG, parse_id=row.id)
        return row

    # -- the parse's own stages ----------------------------------------------------------------
    def _stale_before(self) -> datetime:
        return utcnow() - self.stale_after

    def claim(self, parse_id: str | uuid.UUID, stage: str) -> ClaimedStage | None:
        pid = uuid.UUID(str(parse_id))
        token = secrets.token_hex(16)
        row = self.repo.claim(pid, stage, token, self._stale_before())
        if row is None:
            return None
        text, callback_url = self.repo.protocol_text(row.protocol_id)
        if row.attempts > self.max_attempts:
            job = ClaimedStage(id=pid, token=token, stage=stage, backend=row.backend, options={}, protocol_text="",
                               callback_url=callback_url)
            self.fail(job, {"type": "https://protoact.dev/problems/too-many-attempts", "title": "Gave up",
                            "status": 500, "code": "too_many_attempts",
                            "detail": f"stage {stage} was claimed {row.attempts} times without finishing "
                                      "(the worker was lost or killed each time)"})
            return None
        return ClaimedStage(id=pid, token=token, stage=stage, backend=row.backend, options=dict(row.options),
                            protocol_text=text, callback_url=callback_url, notes=row.notes,
                            rag_result=row.rag_result, refine_result=row.refine_result, timings=dict(row.timings or {}),
                            created_at=row.created_at, started_at=row.started_at, tenant_id=row.tenant_id)

    def heartbeat(self, job: ClaimedStage) -> bool:
        """The worker holding the claim is alive (false: the claim was lost)."""
        return self.repo.update_claimed(job.id, job.token)

    def heartbeat_revision(self, job: ClaimedStage) -> bool:
        return self.repo.update_claimed_revision(job.id, job.token)

    def release(self, job: ClaimedStage, reason: str) -> bool:
        """Give the stage back (a retry follows); the row stays `running` at that stage."""
        ok = self.repo.update_claimed(job.id, job.token, claim_token=None)
        if ok:
            self.repo.event(job.id, "retry", stage=job.stage, detail={"reason": reason})
        return ok

    def _timings(self, job: ClaimedStage, ms: float) -> dict[str, Any]:
        return {**(job.timings or {}), f"{job.stage}_ms": round(ms, 3)}

    def record_rag(self, job: ClaimedStage, result: dict[str, Any], model: str | None) -> bool:
        next_stage = Stage.REFINE_CHECKER.value if job.notes else Stage.ACT_SCHEMA.value
        ok = self.repo.update_claimed(job.id, job.token, rag_result=result, stage=next_stage, claim_token=None,
                                      model=model,
                                      timings=self._timings(job, result["info"]["duration_ms"]))
        if ok:
            self.repo.event(job.id, "recorded", stage=job.stage)
            outbox.enqueue(self.session, tasknames.PARSE_STAGE_TASKS[next_stage], parse_id=job.id)
        return ok

    def record_refine(self, job: ClaimedStage, result: dict[str, Any]) -> bool:
        ok = self.repo.update_claimed(job.id, job.token, refine_result=result, stage=Stage.ACT_SCHEMA.value,
                                      claim_token=None,
                                      timings=self._timings(job, result["info"]["duration_ms"]))
        if ok:
            self.repo.event(job.id, "recorded", stage=job.stage)
            outbox.enqueue(self.session, tasknames.PARSE_ACT_SCHEMA, parse_id=job.id)
        return ok

    def record_schema(self, job: ClaimedStage, result: dict[str, Any], y1_text: str) -> Revision | None:
        """The last stage: the parse succeeds and its revision 1 is written, exactly once."""
        now = utcnow()
        timings = self._timings(job, result["info"]["duration_ms"])
        timings["queue_wait_ms"] = _ms(job.created_at, job.started_at)
        timings["total_ms"] = _ms(job.created_at, now)
        ok = self.repo.update_claimed(job.id, job.token, schema_result=result, status=JobStatus.SUCCEEDED.value,
                                      stage=None, claim_token=None, finished_at=now, error=None, timings=timings)
        if not ok:
            return None
        refine = job.refine_result
        history = (refine or job.rag_result or {}).get("history") or []
        y1_items = (refine or {}).get("y1_items") if refine else (job.rag_result or {}).get("y0_items")
        rev = Revision(parse_id=job.id, number=1, kind=RevisionKind.PIPELINE.value, author=f"pipeline:{job.backend}",
                       notes=job.notes, status=JobStatus.SUCCEEDED.value, stage=None, y1=y1_text, y1_items=y1_items,
                       note_outcomes=(refine or {}).get("notes") or [], history=history, program=result["program"],
                       validation=validation_report(result.get("violations") or []),
                       stage_info={"act_schema": result["info"], **({"refine_checker": refine["info"]} if refine else {})},
                       finished_at=now, **provenance_of(result))
        self.repo.add(rev)
        self.repo.event(job.id, "succeeded", stage=job.stage, revision_id=rev.id)
        if job.callback_url:  # skip loading the rows when nobody is to be called back
            self._callback(self.repo.get(job.id), "parse.succeeded", revision=rev)
        return rev

    def fail(self, job: ClaimedStage, problem: dict[str, Any]) -> bool:
        now = utcnow()
        ok = self.repo.update_claimed(job.id, job.token, status=JobStatus.FAILED.value, claim_token=None,
                                      error={**problem, "stage": job.stage}, finished_at=now)
        if ok:
            self.repo.event(job.id, "failed", stage=job.stage, detail={"code": problem.get("code")})
            row = self.repo.get(job.id)
            self.session.expire(row)
            self._callback(row, "parse.failed")
        return ok

    def _callback(self, parse: Parse, event: str, revision: Revision | None = None) -> None:
        payload: dict[str, Any] = {"parse_id": str(parse.id), "protocol_id": str(parse.protocol_id),
                                   "status": parse.status, "error": parse.error}
        if revision is not None:
            payload.update(revision_number=revision.number, revision_status=revision.status,
                           revision_error=revision.error)
        CallbackService(self.session).schedule(parse.protocol, event, payload)

    # -- revisions -----------------------------------------------------------------------------
    def _new_revision(self, parse: Parse, **fields: Any) -> Revision:
        check_value({k: fields.get(k) for k in ("author", "notes", "y1", "program")}, what="the revision")
        if parse.status != JobStatus.SUCCEEDED.value:
            raise Conflict(f"parse {parse.id} is {parse.status}; revisions need a succeeded parse")
        for _ in range(5):
            number = self.repo.next_revision_number(parse.id)
            rev = Revision(parse_id=parse.id, number=number, **fields)
            try:
                with self.session.begin_nested():
                    self.repo.add(rev)
                return rev
            except IntegrityError:  # two revisions raced for the same number
                continue
        raise Conflict("could not allocate a revision number; try again")

    def add_review_notes(self, parse: Parse, *, notes: str, author: str | None) -> Revision:
        if not notes or not notes.strip():
            raise InputError("notes are empty", details=[{"pointer": "/notes", "message": "empty"}])
        rev = self._new_revision(parse, kind=RevisionKind.REVIEW_NOTES.value, author=author, notes=notes,
                                 status=JobStatus.QUEUED.value, stage=Stage.REFINE_CHECKER.value, stage_info={})
        self.repo.event(parse.id, "revision_queued", stage=rev.stage, revision_id=rev.id)
        outbox.enqueue(self.session, tasknames.REVISION_REFINE_CHECKER, revision_id=rev.id)
        return rev

    def add_edited_y1(self, parse: Parse, *, y1: str, author: str | None, notes: str | None) -> Revision:
        from protoact.ir import parse_ir, write_ir

        try:
            ir = parse_ir(y1, strict=True)
        except IRSyntaxError as exc:
            raise IRSyntaxError(exc.message.split(": ", 1)[-1] if exc.line is not None else exc.message,
                                line=exc.line, source="/y1") from None
        rev = self._new_revision(parse, kind=RevisionKind.EDITED_Y1.value, author=author, notes=notes,
                                 status=JobStatus.QUEUED.value, stage=Stage.ACT_SCHEMA.value, y1=write_ir(ir),
                                 stage_info={})
        self.repo.event(parse.id, "revision_queued", stage=rev.stage, revision_id=rev.id)
        outbox.enqueue(self.session, tasknames.REVISION_ACT_SCHEMA, revision_id=rev.id)
        return rev

    def add_edited_program(self, parse: Parse, *, program: dict[str, Any], author: str | None,
                           notes: str | None) -> Revision:
        from protoact.action_space import validate_program

        violations = [v.to_dict() for v in validate_program(program)]
        if violations:
            raise ValidationFailed(f"the program violates the action space: {len(violations)} violation(s)",
                                   details=[{**v, "pointer": "/program" + v["pointer"]} for v in violations])
        base = self.repo.latest_succeeded(parse.id)
        now = utcnow()
        rev = self._new_revision(parse, kind=RevisionKind.EDITED_PROGRAM.value, author=author, notes=notes,
                                 status=JobStatus.SUCCEEDED.value, stage=None, y1=base.y1 if base else None,
                                 y1_items=base.y1_items if base else None,
                                 history=base.history if base else [], program=program,
                                 base_number=base.number if base else None,
                                 validation=validation_report([]), stage_info={}, finished_at=now, trace=[],
                                 sentences=[])
        self.repo.event(parse.id, "revision_succeeded", revision_id=rev.id)
        self._callback(parse, "revision.succeeded", revision=rev)
        return rev

    def revert(self, parse: Parse, number: int, *, author: str | None, notes: str | None) -> Revision:
        """A new revision equal to revision `number` (its Y1, program, validation and provenance);
        every revision in between stays as it was."""
        target = self.get_revision(parse, number)
        if target.status != JobStatus.SUCCEEDED.value:
            raise Conflict(f"revision {number} is {target.status}; only a succeeded revision can be reverted to")
        rev = self._new_revision(parse, kind=RevisionKind.REVERT.value, author=author, notes=notes,
                                 status=JobStatus.SUCCEEDED.value, stage=None, y1=target.y1,
                                 y1_items=target.y1_items, note_outcomes=[],
                                 history=target.history, program=target.program, validation=target.validation,
                                 trace=target.trace, sentences=target.sentences, base_number=target.number,
                                 stage_info={}, finished_at=utcnow())
        self.repo.event(parse.id, "revision_succeeded", revision_id=rev.id, detail={"reverted_to": number})
        self._callback(parse, "revision.succeeded", revision=rev)
        return rev

    def claim_revision(self, revision_id: str | uuid.UUID, stage: str) -> ClaimedStage | None:
        rid = uuid.UUID(str(revision_id))
        token = secrets.token_hex(16)
        if not self.repo.claim_revision(rid, stage, token, self._stale_before()):
            return None
        rev = self.repo.get_revision(rid)
        self.session.refresh(rev)
        parse = self.repo.get(rev.parse_id)
        base = self.repo.latest_succeeded(parse.id, before_number=rev.number)
        self.repo.event(parse.id, "revision_claimed", stage=stage, revision_id=rid)
        return ClaimedStage(id=rid, token=token, stage=stage, backend=parse.backend, options=dict(parse.options),
                            protocol_text=parse.protocol.text, notes=rev.notes,
                            base_y1=base.y1 if base else None, base_y1_items=base.y1_items if base else None,
                            base_history=(base.history if base else None),
                            base_sentences=(base.sentences if base else None), y1=rev.y1, y1_items=rev.y1_items,
                            rag_result={"base_number": base.number if base else None})

    def release_revision(self, job: ClaimedStage, reason: str) -> bool:
        return self.repo.update_claimed_revision(job.id, job.token, claim_token=None)

    def record_revision_refine(self, job: ClaimedStage, result: dict[str, Any]) -> bool:
        ok = self.repo.update_claimed_revision(
            job.id, job.token, y1=result["y1"], y1_items=result.get("y1_items"), note_outcomes=result["notes"],
            history=result.get("history") or [],
            stage=Stage.ACT_SCHEMA.value, claim_token=None, base_number=job.rag_result.get("base_number"),
            stage_info={"refine_checker": result["info"]})
        if ok:
            outbox.enqueue(self.session, tasknames.REVISION_ACT_SCHEMA, revision_id=job.id)
        return ok

    def record_revision_schema(self, job: ClaimedStage, result: dict[str, Any]) -> bool:
        rev = self.repo.get_revision(job.id)
        info = {**(rev.stage_info or {}), "act_schema": result["info"]}
        values: dict[str, Any] = {"program": result["program"], "status": JobStatus.SUCCEEDED.value, "stage": None,
                                  "claim_token": None, "validation": validation_report(result.get("violations") or []),
                                  "finished_at": utcnow(), "stage_info": info, **provenance_of(result)}
        if rev.base_number is None and job.rag_result.get("base_number") is not None:
            values["base_number"] = job.rag_result["base_number"]
        if rev.history is None:
            values["history"] = job.base_history or []
        ok = self.repo.update_claimed_revision(job.id, job.token, **values)
        if ok:
            self.session.expire(rev)
            parse = self.repo.get(rev.parse_id)
            self.repo.event(parse.id, "revision_succeeded", stage=job.stage, revision_id=rev.id)
            self._callback(parse, "revision.succeeded", revision=rev)
        return ok

    def fail_revision(self, job: ClaimedStage, problem: dict[str, Any]) -> bool:
        ok = self.repo.update_claimed_revision(job.id, job.token, status=JobStatus.FAILED.value, claim_token=None,
                                               error={**problem, "stage": job.stage}, finished_at=utcnow())
        if ok:
            rev = self.repo.get_revision(job.id)
            self.session.expire(rev)
            parse = self.repo.get(rev.parse_id)
            self.repo.event(parse.id, "revision_failed", stage=job.stage, revision_id=rev.id,
                            detail={"code": problem.get("code")})
            self._callback(parse, "revision.failed", revision=rev)
        return ok

    # -- the sweep -----------------------------------------------------------------------------
    def sweep(self, *, queued_before: datetime | None = None, callbacks_before: datetime | None = None
              ) -> dict[str, int]:
        """Re-enqueue jobs whose worker died (claimed, no heartbeat for `stale_after`) or whose message
        was lost (queued, never claimed, older than `queued_before`). Safe to run anywhere, any number
        of times: the claim guards."""
        before = self._stale_before()
        queued_before = queued_before or before
        n_parses = n_revisions = 0
        for p in self.repo.stale_parses(before):
            cutoff = queued_before if p.claim_token is None else before  # waiting for its message
            if p.stage and p.heartbeat_at < cutoff and self.repo.touch_if_stale(p.id, cutoff):
                self.repo.event(p.id, "swept", stage=p.stage)
                outbox.enqueue(self.session, tasknames.PARSE_STAGE_TASKS[p.stage], parse_id=p.id)
                n_parses += 1
        for r in self.repo.stale_revisions(before):
            cutoff = queued_before if r.claim_token is None else before
            if r.stage and r.heartbeat_at < cutoff and self.repo.touch_revision_if_stale(r.id, cutoff):
                self.repo.event(r.parse_id, "revision_swept", stage=r.stage, revision_id=r.id)
                outbox.enqueue(self.session, tasknames.REVISION_STAGE_TASKS[r.stage], revision_id=r.id)
                n_revisions += 1
        n_callbacks = CallbackService(self.session).resend_stale(callbacks_before or before)
        return {"parses": n_parses, "revisions": n_revisions, "callbacks": n_callbacks}


def provenance_of(schema_result: dict[str, Any]) -> dict[str, list[Any]]:
    """The `trace` and `sentences` of an ActSchema result, as stored on its revision."""
    return {"trace": list(schema_result.get("trace") or []), "sentences": list(schema_result.get("sentences") or [])}


def diff_revisions(old: Revision, new: Revision) -> dict[str, Any]:
    """Unified diffs of Y1 and of the program from `old` to `new` (either may be any revision)."""
    y1 = "".join(difflib.unified_diff(
        (old.y1 or "").splitlines(keepends=True), (new.y1 or "").splitlines(keepends=True),
        fromfile=f"revision {old.number}/y1", tofile=f"revision {new.number}/y1"))
    a = json.dumps(old.program, indent=2, sort_keys=True, ensure_ascii=False).splitlines(keepends=True)
    b = json.dumps(new.program, indent=2, sort_keys=True, ensure_ascii=False).splitlines(keepends=True)
    program = "".join(difflib.unified_diff(a, b, fromfile=f"revision {old.number}/program",
                                           tofile=f"revision {new.number}/program"))
    return {"against": old.number, "y1": y1, "program": program}


def revision_diff(rev: Revision, previous: Revision | None) -> dict[str, Any]:
    """A revision against the previous succeeded one (`against` is None for the first)."""
    if previous is None or rev.status != JobStatus.SUCCEEDED.value:
        return {"against": previous.number if previous else None, "y1": None, "program": None}
    return diff_revisions(previous, rev)


def revision_diffs(revisions: list[Revision]) -> list[dict[str, Any]]:
    """Each revision against the previous succeeded one: unified diffs of Y1 and of the program."""
    out = []
    prev: Revision | None = None
    for rev in revisions:
        out.append(revision_diff(rev, prev))
        if rev.status == JobStatus.SUCCEEDED.value:
            prev = rev
    return out


__all__ = ["ACTIVE", "ClaimedStage", "ParseService", "RawJSON", "diff_revisions", "provenance_of", "revision_diff",
           "revision_diffs", "validation_report"]
