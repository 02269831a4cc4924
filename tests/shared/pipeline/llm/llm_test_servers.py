"""Loopback HTTP servers for the LLM tests.

- `start_llama_server()`: the real llama-cpp-python OpenAI-compatible server with the SmolLM2 GGUF
  model (scripts/llm_server.sh), on a free port.
- `ScriptedProxy`: a tiny real HTTP server in front of it that, per request, follows a script:
  answer with an HTTP error (429, 500, 401...), stall (to provoke client timeouts), replay a
  recorded chat-completion body, or forward to the upstream server. Every request body is kept so
  tests can check what the client sent. Replayed bodies stand in for a paid API (tests that use them
  are named `test_recorded_*`).
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[4]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_llama_server(port: int, log: Path, timeout: float = 180.0) -> subprocess.Popen:
    proc = subprocess.Popen(["bash", str(REPO / "scripts" / "llm_server.sh"), str(port), "--n_ctx", "4096"],
                            stdout=log.open("w"), stderr=subprocess.STDOUT, cwd=REPO,
                            env={**os.environ, "PYTHON": sys.executable})
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"llm server exited with {proc.returncode}; see {log}")
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/v1/models", timeout=2) as r:
                if r.status == 200:
                    return proc
        except OSError:
            time.sleep(0.5)
    proc.terminate()
    raise TimeoutError(f"llm server not ready after {timeout:.0f}s; see {log}")


def completion(content: str | None = None, *, tool_args: dict | None = None, finish: str = "stop",
               prompt_tokens: int = 100, completion_tokens: int = 50) -> dict[str, Any]:
    """A chat-completion body as an OpenAI-compatible API returns it."""
    message: dict[str, Any] = {"role": "assistant", "content": content}
    if tool_args is not None:
        message["tool_calls"] = [{"id": "call_0", "type": "function",
                                  "function": {"name": "action_program", "arguments": json.dumps(tool_args)}}]
        finish = "tool_calls"
    return {"id": "chatcmpl-recorded", "object": "chat.completion", "created": 0, "model": "recorded-model",
            "choices": [{"index": 0, "message": message, "finish_reason": finish}],
            "usage": {"prompt_tokens": prompt_tokens, "completion_tokens": completion_tokens,
                      "total_tokens": prompt_tokens + completion_tokens}}


@dataclass
class Step:
    kind: str  # "forward" | "status" | "stall" | "reply"
    status: int = 200
    body: Any = None
    headers: dict[str, str] = field(default_factory=dict)
    seconds: float = 0.0


def forward() -> Step:
    return Step("forward")


def error(status: int, message: str = "scripted failure", **headers: str) -> Step:
    return Step("status", status=status, body={"error": {"message": message, "type": "scripted"}},
                headers={k.replace("_", "-"): v for k, v in headers.items()})


def stall(seconds: float) -> Step:
    return Step("stall", seconds=seconds)


def reply(body: dict[str, Any]) -> Step:
    return Step("reply", body=body)


class ScriptedProxy:
    def __init__(self, upstream: str | None = None, script: list[Step] | None = None,
                 default: Step | None = None) -> None:
        self.upstream = upstream.rstrip("/") if upstream else None
        self.script = list(script or [])
        self.default = default or (forward() if upstream else error(500, "script exhausted"))
        self.requests: list[dict[str, Any]] = []
        self._lock = threading.Lock()
        proxy = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args: Any) -> None:
                pass

            def do_POST(self) -> None:
                length = int(self.headers.get("content-length") or 0)
                raw = self.rfile.read(length)
                with proxy._lock:
                    try:
                        proxy.requests.append(json.loads(raw or b"{}"))
                    except json.JSONDecodeError:
                        proxy.requests.append({"_raw": raw.decode("utf-8", "replace")})
                    step = proxy.script.pop(0) if proxy.script else proxy.default
                if step.kind == "stall":
                    time.sleep(step.seconds)
                    step = forward() if proxy.upstream else reply(completion("late"))
                if step.kind == "forward":
                    assert proxy.upstream, "no upstream to forward to"
                    req = urllib.request.Request(proxy.upstream + self.path.removeprefix("/v1"), data=raw,
                                                 headers={"content-type": "application/json"})
                    try:
                        with urllib.request.urlopen(req, timeout=600) as r:
                            self._send(r.status, r.read(), {})
                    except urllib.error.HTTPError as exc:
                        self._send(exc.code, exc.read(), {})
                    return
                self._send(step.status, json.dumps(step.body).encode(), step.headers)

            def _send(self, status: int, body: bytes, headers: dict[str, str]) -> None:
                try:
                    self.send_response(status)
                    self.send_header("content-type", "application/json")
                    self.send_header("content-length", str(len(body)))
                    for k, v in headers.items():
                        self.send_header(k, v)
                    self.end_headers()
                    self.wfile.write(body)
                except (BrokenPipeError, ConnectionResetError):
                    pass  # the client gave up (timeout tests)

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.server.daemon_threads = True
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)

    @property
    def base_url(self) -> str:
        return f"http://127.0.0.1:{self.server.server_address[1]}/v1"

    def __enter__(self) -> ScriptedProxy:
        self.thread.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.server.shutdown()
        self.server.server_close()
