"""Policy server (FastAPI): GET /healthz, GET /metadata, POST /reset, POST /infer, and a websocket
at `/` (also `/ws`) speaking openpi's protocol.

HTTP bodies are msgpack (application/msgpack) or JSON; the response uses the request's format
(or the Accept header). Every response carries server-side timing (`timing` field and a
Server-Timing header). Errors are RFC 9457 problem details. Bodies over `max_body_bytes` get 413.

Sessions: every client has its own policy state (task, plan, observation history). Over HTTP the
session is named by the `X-Session-Id` header (or `?session=`; absent: the "default" session);
each websocket connection is one session. At most `max_sessions` are kept (least recently used
dropped first).

Websocket (openpi's `WebsocketClientPolicy`): on connect the server sends the metadata; then each
binary message is a msgpack map in openpi's msgpack-numpy encoding. An observation (our feature
keys; `prompt` is read as `task`) is answered with `{"actions": float32 [n, 7], "done",
"server_timing": {"infer_ms"}}`; `{"reset": true, "task": NAME_OR_INSTRUCTION}` resets the session
and is answered with `{"ok": true, "task"}`. A bad message is answered with a text frame naming
the problem (openpi's client raises it) and the connection stays open."""

from __future__ import annotations

import asyncio
import threading
import time
from collections import OrderedDict

import numpy as np
from fastapi import FastAPI, Request, Response, WebSocket, WebSocketDisconnect

from . import wire
from .errors import ActionError, ObservationError, SimError
from .http_common import BodySizeLimit, install_error_handlers
from .spec import metadata, validate_observation

SESSION_HEADER = "x-session-id"


def _fmt(request: Request) -> str:
    accept = request.headers.get("accept", "")
    ctype = request.headers.get("content-type", "")
    if wire.MSGPACK in accept:
        return wire.MSGPACK
    if wire.JSON in accept and wire.MSGPACK not in ctype:
        return wire.JSON
    return wire.MSGPACK if wire.MSGPACK in ctype else wire.JSON


class Sessions:
    """Per-client policy state, least recently used dropped past `limit`."""

    def __init__(self, policy, limit: int = 64):
        self.policy = policy
        self.limit = limit
        self._items: OrderedDict[str, object] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, sid: str):
        with self._lock:
            if sid not in self._items:
                self._items[sid] = self.policy.session()
                while len(self._items) > self.limit:
                    self._items.popitem(last=False)
            self._items.move_to_end(sid)
            return self._items[sid]

    def drop(self, sid: str) -> None:
        with self._lock:
            self._items.pop(sid, None)

    def __len__(self) -> int:
        return len(self._items)


def _session_id(request: Request) -> str:
    sid = request.headers.get(SESSION_HEADER) or request.query_params.get("session") or "default"
    if len(sid) > 128:
        raise ObservationError("session id must be at most 128 characters")
    return sid


def check_actions(actions) -> np.ndarray:
    actions = np.asarray(actions, dtype=np.float32)
    if actions.ndim != 2 or actions.shape[1] != 7 or actions.shape[0] == 0:
        raise ActionError(f"policy returned actions of shape {list(actions.shape)}, expected [n, 7]")
    if not np.all(np.isfinite(actions)):
        raise ActionError("policy returned NaN or infinite actions")
    return actions


def create_app(policy, name: str = "policy", max_body_bytes: int | None = None,
               max_sessions: int | None = None) -> FastAPI:
    from .settings import get_settings

    s = get_settings()
    app = FastAPI(title="ProtoAct sim policy server", version="0.2.0")
    install_error_handlers(app)
    app.add_middleware(BodySizeLimit, max_bytes=max_body_bytes or s.max_body_bytes)
    sessions = Sessions(policy, max_sessions or s.max_sessions)
    app.state.sessions = sessions
    md = metadata(policy.policy_type, policy.chunk_size, policy.spec, {"name": name})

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

    def do_reset(session, body) -> dict:
        if not isinstance(body, dict):
            raise ObservationError("reset body must be an object, e.g. {\"task\": \"tube_pickup\"}")
        task = body.get("task")
        if task is not None and not isinstance(task, str):
            raise ObservationError("task must be a string")
        session.reset(task)
        return {"ok": True, "task": task}

    def do_infer(session, obs) -> dict:
        obs = validate_observation(obs, policy.spec)
        t1 = time.perf_counter()
        actions = check_actions(session.infer(obs))
        return {"actions": actions, "chunk_size": int(actions.shape[0]),
                "done": bool(getattr(session, "done", False)),
                "timing": {"infer_ms": (time.perf_counter() - t1) * 1000.0}}

    @app.get("/healthz")
    async def healthz(request: Request):
        t0 = time.perf_counter()
        return reply(request, {"status": "ok", "policy_type": policy.policy_type, "sessions": len(sessions)}, t0)

    @app.get("/metadata")
    async def get_metadata(request: Request):
        return reply(request, dict(md), time.perf_counter())

    @app.post("/reset")
    async def reset(request: Request):
        t0 = time.perf_counter()
        body = await read(request)
        session = sessions.get(_session_id(request))
        return reply(request, await asyncio.to_thread(do_reset, session, body), t0)

    @app.post("/infer")
    async def infer(request: Request):
        t0 = time.perf_counter()
        body = await read(request)
        obs = body.get("observation", body) if isinstance(body, dict) else body
        session = sessions.get(_session_id(request))
        return reply(request, await asyncio.to_thread(do_infer, session, obs), t0)

    async def websocket_session(ws: WebSocket):
        await ws.accept()
        sid = f"ws-{id(ws)}-{time.monotonic_ns()}"
        session = sessions.get(sid)
        limit = max_body_bytes or s.max_body_bytes
        try:
            await ws.send_bytes(wire.pack_openpi(md))
            while True:
                msg = await ws.receive()
                if msg["type"] == "websocket.disconnect":
                    break
                raw = msg.get("bytes")
                if raw is None:
                    await ws.send_text("error: send binary msgpack frames (openpi msgpack-numpy encoding)")
                    continue
                t0 = time.perf_counter()
                try:
                    if len(raw) > limit:
                        raise ObservationError(f"message of {len(raw)} bytes is over the {limit}-byte limit")
                    try:
                        body = wire.unpack(raw, wire.MSGPACK)
                    except wire.WireError as exc:
                        raise ObservationError(str(exc)) from None
                    if isinstance(body, dict) and body.get("reset"):
                        out = await asyncio.to_thread(do_reset, session, body)
                    else:
                        if isinstance(body, dict) and "prompt" in body and "task" not in body:
                            body = {**body, "task": body["prompt"]}
                        out = await asyncio.to_thread(do_infer, session, body)
                        out.pop("timing")
                        out["server_timing"] = {"infer_ms": (time.perf_counter() - t0) * 1000.0}
                except SimError as exc:
                    await ws.send_text(f"error {exc.status} {exc.title}: {exc}")
                    continue
                await ws.send_bytes(wire.pack_openpi(out))
        except WebSocketDisconnect:
            pass
        finally:
            sessions.drop(sid)

    app.add_api_websocket_route("/", websocket_session)
    app.add_api_websocket_route("/ws", websocket_session)
    return app


def serve(policy_spec: str, host: str = "127.0.0.1", port: int = 8100, device: str | None = None) -> None:
    import uvicorn

    from .policies import load_policy
    from .settings import get_settings

    s = get_settings()
    policy = load_policy(policy_spec, device or s.resolve_device(), s.chunk_size, s.image_size)
    uvicorn.run(create_app(policy, name=policy_spec), host=host, port=port, log_level="warning",
                ws_max_size=s.max_body_bytes)
