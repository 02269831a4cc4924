from __future__ import annotations

from fastapi import APIRouter, Response, status
from protoact.store.evaluations.service import EvaluationService

from protoact_api.deps import Lims, Reader, UoW
from protoact_api.evaluations.schemas import EvaluationCreate, EvaluationOut

router = APIRouter(prefix="/v1/evaluations", tags=["evaluations"])


@router.post("", status_code=status.HTTP_201_CREATED, response_model=EvaluationOut)
def create_evaluation(body: EvaluationCreate, uow: UoW, principal: Lims, response: Response) -> EvaluationOut:
    row = EvaluationService(uow.session, principal.tenant_id).evaluate(body.parse_id, body.ground_truth, revision=body.revision)
    uow.commit()
    response.headers["Location"] = f"/v1/evaluations/{row.id}"
    return EvaluationOut.of(row)


@router.get("/{evaluation_id}", response_model=EvaluationOut)
def get_evaluation(evaluation_id: str, uow: UoW, principal: Reader) -> EvaluationOut:
    return EvaluationOut.of(EvaluationService(uow.session, principal.tenant_id).get(evaluation_id))
