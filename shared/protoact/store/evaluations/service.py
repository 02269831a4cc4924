"""Scoring a parse's current program against a ground truth with `protoact.metrics`."""

from __future__ import annotations

import uuid
from typing import Any

from sqlalchemy.orm import Session

from protoact.errors import Conflict, InputError, NotFound
from protoact.store.evaluations.models import Evaluation
from protoact.store.evaluations.repository import EvaluationRepository
from protoact.store.ids import parse_id as to_uuid
from protoact.store.parses.service import ParseService
from protoact.store.values import check_value, finite_or_none

FLAT_KEYS = ("action_f1", "monitor_f1", "action_param_f1", "monitor_param_f1", "action_bleu", "monitor_bleu", "ldn")


class EvaluationService:
    def __init__(self, session: Session, tenant_id: uuid.UUID | None = None):
        self.session = session
        self.tenant_id = tenant_id
        self.repo = EvaluationRepository(session)
        self.parses = ParseService(session, tenant_id=tenant_id)

    def evaluate(self, parse_id: str, ground_truth: Any, *, revision: int | None = None, scibert: Any = None) -> Evaluation:
        from protoact.metrics import score_program

        if not isinstance(ground_truth, dict) or not isinstance(ground_truth.get("stages"), list):
            raise InputError("ground_truth must be an action program: an object with a `stages` list",
                             details=[{"pointer": "/ground_truth/stages", "message": "expected a list"}])
        check_value(ground_truth, pointer="/ground_truth", what="the ground truth")
        parse = self.parses.get(parse_id)
        rev = self.parses.get_revision(parse, revision) if revision else self.parses.current_revision(parse)
        if rev is None or rev.program is None:
            raise Conflict(f"parse {parse.id} has no program yet (status {parse.status})")
        score = score_program(ground_truth, rev.program, scibert=scibert)
        summary = finite_or_none(score.summary())
        row = Evaluation(tenant_id=parse.tenant_id, parse_id=parse.id, revision_number=rev.number, ground_truth=ground_truth, summary=summary,
                         details=finite_or_none(score.to_dict()))
        self.repo.add(row)
        return row

    def get(self, evaluation_id: str | uuid.UUID) -> Evaluation:
        row = self.repo.get(to_uuid(evaluation_id, "evaluation"))
        if row is None or (self.tenant_id is not None and row.tenant_id != self.tenant_id):
            raise NotFound(f"no evaluation {str(evaluation_id)!r}")
        return row
