"""Policy server (FastAPI): GET /healthz, GET /metadata, POST /reset, POST /infer.

Bodies are msgpack (application/msgpack) or JSON; the response uses the request's format
(or the Accept header). Every response carries server-side timing (`timing` field and a
Server-Timing header). Errors are RFC 9457 problem details."""

from __future__ import annotations

import threading
import time

import numpy as np
from fastapi import FastAPI, Request, Response

from . import wire
from .errors import ActionError, ObservationError
from .http_common import install_error_handlers
from .spec import metadata, validate_observation


def _fmt(request: Request) -> str:
    accept = request.headers.get("accept", "")
    ctype = request.headers.get("content-type", "")
    if wire.MSGPACK in accept:
        return wire.MSGPACK
    if wire.JSON in accept and wire.MSGPACK not in ctype:
        return wire.JSON
    return wire.MSGPACK if wire.MSGPACK in ctype else wire.JSON


def create_app(policy, name: str = "policy") -> FastAPI:
    app = FastAPI(title="ProtoAct sim policy server", version="0.1.0")
    install_error_handlers(app)
    lock = threading.Lock()
    state = {"infers": 0, "task": None}

    def reply(request: Request, body: dict, t0: float) -> Response:
        body["timing"] = {**body.get("timing", {}), "server_ms": (time.perf_counter() - t0) * 1000.0}
        fmt = _fmt(request)
        return Response(wire.pack(body, fmt), media_type=fmt)

    async def read(request: Request):
        raw = await request.body()
        ctype = request.headers.get("content-type", wire.JSON)
        if not raw:
            return {}
        try:
            return wire.unpack(raw, wire.MSGPACK if wire.MSGPACK in ctype else wire.JSON)
        except wire.WireError as exc:
            raise ObservationError(str(exc)) from None

    @app.get("/healthz")
    async def healthz(request: Request):
        t0 = time.perf_counter()
        return reply(request, {"status": "ok", "policy_type": policy.policy_type}, t0)

    @app.get("/metadata")
    async def get_metadata(request: Request):
        t0 = time.perf_counter()
        md = metadata(policy.policy_type, policy.chunk_size, policy.spec, {"name": name})
        return reply(request, md, t0)

    @app.post("/reset")
    async def reset(request: Request):
        t0 = time.perf_counter()
        body = await read(request)
        if not isinstance(body, dict):
            raise ObservationError("reset body must be an object, e.g. {\"task\": \"tube_pickup\"}")
        task = body.get("task")
        if task is not None and not isinstance(task, str):
            raise ObservationError("task must be a string")
        with lock:
            policy.reset(task)
            state["task"] = task
        return reply(request, {"ok": True, "task": task}, t0)

    @app.post("/infer")
    async def infer(request: Request):
        t0 = time.perf_counter()
        body = await read(request)
        obs = body.get("observation", body) if isinstance(body, dict) else body
        obs = validate_observation(obs, policy.spec)
        t1 = time.perf_counter()
        with lock:
            actions = np.asarray(policy.infer(obs), dtype=np.float32)
            state["infers"] += 1
        if actions.ndim != 2 or actions.shape[1] != 7:
            raise ActionError(f"policy returned actions of shape {list(actions.shape)}, expected [n, 7]")
        if not np.all(np.isfinite(actions)):
            raise ActionError("policy returned NaN or infinite actions")
        return reply(request, {"actions": actions, "chunk_size": int(actions.shape[0]),
                               "timing": {"infer_ms": (time.perf_counter() - t1) * 1000.0}}, t0)

    return app


def serve(policy_spec: str, host: str = "127.0.0.1", port: int = 8100, device: str | None = None) -> None:
    import uvicorn

    from .policies import load_policy
    from .settings import get_settings

    s = get_settings()
    policy = load_policy(policy_spec, device or s.resolve_device(), s.chunk_size, s.image_size)
    uvicorn.run(create_app(policy, name=policy_spec), host=host, port=port, log_level="warning")
