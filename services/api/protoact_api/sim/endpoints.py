from __future__ import annotations

from fastapi import APIRouter, Response, status
from protoact.store.sim.service import SimService

from protoact_api.deps import Lims, Outbound, Reader, UoW
from protoact_api.sim.schemas import SimEvaluationCreate, SimEvaluationOut

router = APIRouter(prefix="/v1/sim/evaluations", tags=["simulation"])


@router.post("", status_code=status.HTTP_202_ACCEPTED, response_model=SimEvaluationOut)
def create_sim_evaluation(body: SimEvaluationCreate, uow: UoW, outbound: Outbound, principal: Lims,
                          response: Response) -> SimEvaluationOut:
    url = str(body.policy_server_url)
    outbound.check(url, resolve=not outbound.allowlist, pointer="/policy_server_url")
    row = SimService(uow.session, principal.tenant_id).create(policy_server_url=url, tasks=body.tasks,
                                                              episodes=body.episodes, seed=body.seed)
    uow.commit()
    response.headers["Location"] = f"/v1/sim/evaluations/{row.id}"
    return SimEvaluationOut.of(row)


@router.get("/{sim_id}", response_model=SimEvaluationOut)
def get_sim_evaluation(sim_id: str, uow: UoW, principal: Reader) -> SimEvaluationOut:
    return SimEvaluationOut.of(SimService(uow.session, principal.tenant_id).get(sim_id))
