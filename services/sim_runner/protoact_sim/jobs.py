"""Evaluation job service for the main API/worker (services talk over HTTP, never by import).

POST /v1/evaluations      {"policy_server_url", "tasks": [...] | "all", "episodes", "seed"} -> 202 job
GET  /v1/evaluations/{id} -> {"id", "status": queued|running|succeeded|failed, "progress", "table", "error"?,
                               "videos"?: [file name, ...]}
GET  /v1/evaluations/{id}/videos/{name} -> one recorded episode (mp4, or gif without ffmpeg)
POST /v1/programs/execute {"program": {...}, "seed"} -> step report
GET  /healthz

Jobs run one at a time in a background thread. With a jobs folder (PROTOACT_SIM_JOBS_DIR), each job
document is also written there as JSON (and read back on start), so a restart loses nothing
recorded; a job that was queued or running when the process stopped is marked failed on start.
Episode videos (`videos_per_task`) are recorded only with a jobs folder, under `<folder>/<id>/videos`."""

from __future__ import annotations

import json
import os
import threading
import time
import uuid
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Annotated, Literal

from fastapi import Depends, FastAPI, Request
from fastapi.responses import JSONResponse
from pydantic import BaseModel, Field, field_validator

from .errors import NotFoundError, SimError, UnknownTaskError
from .http_common import BodySizeLimit, install_error_handlers
from .outbound import check_policy_url
from .runner import empty_row
from .tasks import resolve_tasks


class EvaluationRequest(BaseModel):
    policy_server_url: str = Field(pattern=r"^https?://[^\s/]+(/.*)?$")
    tasks: list[str] | Literal["all"] = "all"
    episodes: int = Field(10, ge=1, le=1000)
    seed: int = 0
    videos_per_task: int = Field(0, ge=0, le=10)

    @field_validator("tasks")
    @classmethod
    def _known(cls, v):
        if isinstance(v, list) and not v:
            raise ValueError("tasks must name at least one task, or be 'all'")
        return v


class ProgramRequest(BaseModel):
    program: dict
    seed: int = 0


class JobStore:
    def __init__(self, folder: str | None = None):
        self.jobs: dict[str, dict] = {}
        self.lock = threading.Lock()
        self.folder = Path(folder) if folder else None
        self.pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="sim-eval")
        if self.folder:
            self.folder.mkdir(parents=True, exist_ok=True)
            for f in self.folder.glob("*.json"):
                doc = json.loads(f.read_text())
                if doc.get("status") in ("queued", "running"):
                    doc["status"] = "failed"
                    doc["error"] = "the runner stopped before this evaluation finished"
                self.jobs[doc["id"]] = doc
                self._save(doc)

    def _save(self, doc: dict) -> None:
        if self.folder:
            tmp = self.folder / f".{doc['id']}.tmp"
            tmp.write_text(json.dumps(doc))
            os.replace(tmp, self.folder / f"{doc['id']}.json")

    def update(self, job_id: str, **fields) -> None:
        with self.lock:
            doc = self.jobs[job_id]
            doc.update(fields)
            doc["updated_at"] = time.time()
            self._save(doc)

    def video(self, job_id: str, name: str) -> Path:
        """A video this job recorded (only names listed in its document: no path from the request)."""
        doc = self.get(job_id)
        if name not in (doc.get("videos") or []) or self.folder is None:
            raise NotFoundError(f"evaluation {job_id!r} has no video {name!r}")
        path = self.folder / job_id / "videos" / name
        if not path.is_file():
            raise NotFoundError(f"video {name!r} of evaluation {job_id!r} is no longer on disk")
        return path

    def get(self, job_id: str) -> dict:
        with self.lock:
            if job_id not in self.jobs:
                raise NotFoundError(f"no evaluation with id {job_id!r}")
            return json.loads(json.dumps(self.jobs[job_id]))

    def create(self, req: EvaluationRequest, tasks: list[str]) -> dict:
        job_id = uuid.uuid4().hex
        doc = {"id": job_id, "status": "queued", "request": req.model_dump(), "tasks": tasks,
               "progress": {"done": 0, "total": len(tasks) * req.episodes},
               "table": {t: empty_row() for t in tasks}, "created_at": time.time(), "updated_at": time.time()}
        with self.lock:
            self.jobs[job_id] = doc
            self._save(doc)
        self.pool.submit(self._run, job_id, req, tasks)
        return json.loads(json.dumps(doc))

    def _run(self, job_id: str, req: EvaluationRequest, tasks: list[str]) -> None:
        from .client import PolicyClient
        from .runner import evaluate
        from .settings import get_settings

        self.update(job_id, status="running")
        try:
            check_policy_url(req.policy_server_url, get_settings().policy_allow)  # again: DNS may have changed
            client = PolicyClient(req.policy_server_url, get_settings().http_timeout_s)
            md = client.metadata()
            size = next((int(v["shape"][0]) for k, v in md["observation"].items()
                         if k.startswith("observation.images.")), get_settings().image_size)

            def progress(done, total, table):
                self.update(job_id, progress={"done": done, "total": total}, table=table)

            out = self.folder / job_id if req.videos_per_task and self.folder else None
            res = evaluate(client, tasks, req.episodes, req.seed, out, req.videos_per_task, progress=False,
                           image_size=size, on_progress=progress, spec=md["observation"])
            self.update(job_id, status="succeeded", table=res["table"],
                        episodes=[{k: e[k] for k in ("task", "seed", "status", "steps", "error")}
                                  for e in res["episodes"]], videos=[Path(v).name for v in res["videos"]])
        except SimError as exc:
            self.update(job_id, status="failed", error=str(exc))
        except Exception as exc:
            self.update(job_id, status="failed", error=f"{type(exc).__name__}: {exc}")


def get_store(request: Request) -> JobStore:
    return request.app.state.store


Store = Annotated[JobStore, Depends(get_store)]


def create_app(jobs_dir: str | None = None) -> FastAPI:
    from .settings import get_settings

    app = FastAPI(title="ProtoAct sim_runner job service", version="0.2.0")
    install_error_handlers(app)
    app.add_middleware(BodySizeLimit, max_bytes=get_settings().max_body_bytes)
    app.state.store = JobStore(jobs_dir or os.environ.get("PROTOACT_SIM_JOBS_DIR"))

    @app.get("/healthz")
    def healthz():
        return {"status": "ok"}

    @app.post("/v1/evaluations", status_code=202)
    def create_evaluation(req: EvaluationRequest, s: Store):
        try:
            tasks = resolve_tasks(req.tasks)
        except UnknownTaskError as exc:
            exc.status = 422
            raise
        check_policy_url(req.policy_server_url, get_settings().policy_allow)
        doc = s.create(req, tasks)
        return JSONResponse(doc, status_code=202, headers={"Location": f"/v1/evaluations/{doc['id']}"})

    @app.get("/v1/evaluations/{job_id}")
    def get_evaluation(job_id: str, s: Store):
        return s.get(job_id)

    @app.get("/v1/evaluations/{job_id}/videos/{name}")
    def get_video(job_id: str, name: str, s: Store):
        from fastapi.responses import FileResponse

        path = s.video(job_id, name)
        return FileResponse(path, media_type="video/mp4" if path.suffix == ".mp4" else "image/gif")

    @app.post("/v1/programs/execute")
    def execute(req: ProgramRequest):
        from .program import execute_program

        return execute_program(req.program, seed=req.seed)

    return app
