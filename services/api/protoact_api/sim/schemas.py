from __future__ import annotations

import uuid
from datetime import datetime
from typing import Annotated, Any

from pydantic import BaseModel, Field

from protoact_api.body import Body, Int32, OutboundUrl


class SimEvaluationCreate(Body):
    policy_server_url: OutboundUrl = Field(description="Reached by sim_runner; must pass the outbound URL policy")
    tasks: list[Annotated[str, Field(min_length=1, max_length=100)]] = Field(min_length=1, max_length=50)
    episodes: int = Field(ge=1, le=10_000)
    seed: Int32 = 0


class SimEvaluationOut(BaseModel):
    id: uuid.UUID
    status: str
    policy_server_url: str
    tasks: list[str]
    episodes: int
    seed: int
    remote_id: str | None
    progress: dict[str, Any] | None
    table: dict[str, Any] | None
    error: dict[str, Any] | None
    videos: list[str] = Field(default_factory=list, description="Episode videos recorded by sim_runner (names; "
                                                                 "played on the reviewer pages)")
    created_at: datetime
    finished_at: datetime | None

    @classmethod
    def of(cls, r: Any) -> SimEvaluationOut:
        return cls(id=r.id, status=r.status, policy_server_url=r.policy_server_url, tasks=r.tasks, episodes=r.episodes,
                   seed=r.seed, remote_id=r.remote_id, progress=r.progress, table=r.table, error=r.error,
                   videos=r.videos or [], created_at=r.created_at, finished_at=r.finished_at)
