"""Real servers for the service tests: a private PostgreSQL (initdb in a temp folder, run as the
`postgres` user when we are root), a redis-server and `celery worker` subprocesses, all on free
loopback ports. Nothing here is a test double."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

PG_BIN = Path("/usr/lib/postgresql/15/bin")
# A Standard Webhooks secret made for the tests (not a published default: the stacks run outside
# development mode, as a deployment would).
CALLBACK_SECRET = "whsec_dGVzdC1vbmx5LWNhbGxiYWNrLXNlY3JldC1mb3ItcHJvdG9hY3Q="
REPO = Path(__file__).resolve().parents[2]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(pred: Callable[[], bool], timeout: float, what: str, interval: float = 0.1) -> None:
    deadline = time.monotonic() + timeout
    last: Exception | None = None
    while time.monotonic() < deadline:
        try:
            if pred():
                return
        except Exception as exc:  # not up yet
            last = exc
        time.sleep(interval)
    raise TimeoutError(f"{what} not ready after {timeout:.0f}s (last error: {last})")


def missing_binaries() -> str | None:
    if not (PG_BIN / "postgres").exists() or not (PG_BIN / "initdb").exists():
        return f"PostgreSQL 15 server binaries not in {PG_BIN}: run scripts/setup_services.sh"
    if shutil.which("redis-server") is None:
        return "redis-server not installed: run scripts/setup_services.sh"
    return None


class Postgres:
    def __init__(self) -> None:
        self.port = free_port()
        self.root = Path(tempfile.mkdtemp(prefix="protoact-pg-"))
        self.data = self.root / "data"
        self.proc: subprocess.Popen | None = None
        self.as_root = os.geteuid() == 0

    def _cmd(self, *args: str) -> list[str]:
        return ["runuser", "-u", "postgres", "--", *args] if self.as_root else list(args)

    def start(self) -> Postgres:
        if self.as_root:
            shutil.chown(self.root, "postgres", "postgres")
        subprocess.run(self._cmd(str(PG_BIN / "initdb"), "-D", str(self.data), "-A", "trust", "-U", "postgres",
                                 "-E", "UTF8", "--no-sync"), check=True, capture_output=True)
        self.log = open(self.root / "postgres.log", "wb")  # noqa: SIM115
        self.proc = subprocess.Popen(
            self._cmd(str(PG_BIN / "postgres"), "-D", str(self.data), "-p", str(self.port), "-k", str(self.root),
                      "-c", "listen_addresses=127.0.0.1", "-c", "fsync=off", "-c", "synchronous_commit=off",
                      "-c", "full_page_writes=off", "-c", "max_connections=200"),
            stdout=self.log, stderr=subprocess.STDOUT, start_new_session=True)
        import psycopg

        wait_for(lambda: psycopg.connect(self.dsn("postgres"), connect_timeout=1).close() is None, 30, "postgres")
        return self

    def dsn(self, db: str) -> str:
        return f"postgresql://postgres@127.0.0.1:{self.port}/{db}"

    def url(self, db: str) -> str:
        # The server trusts loopback, so the password is not checked; it is there because the
        # services refuse a database URL without one outside development mode.
        return f"postgresql+psycopg://postgres:test-only-pw-{self.port}@127.0.0.1:{self.port}/{db}"

    def create_database(self, name: str) -> str:
        import psycopg

        with psycopg.connect(self.dsn("postgres"), autocommit=True) as conn:
            conn.execute(f'DROP DATABASE IF EXISTS "{name}"')
            conn.execute(f'CREATE DATABASE "{name}"')
        return self.url(name)

    def stop(self) -> None:
        if self.proc and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)  # fast shutdown
            try:
                self.proc.wait(15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
        shutil.rmtree(self.root, ignore_errors=True)


class Redis:
    def __init__(self, appendonly: bool = False) -> None:
        self.port = free_port()
        self.root = Path(tempfile.mkdtemp(prefix="protoact-redis-"))
        self.proc: subprocess.Popen | None = None
        self.appendonly = appendonly

    def start(self) -> Redis:
        """Start (again, on the same port and folder: with AOF the data comes back)."""
        self.proc = subprocess.Popen(["redis-server", "--port", str(self.port), "--bind", "127.0.0.1", "--save", "",
                                      "--appendonly", "yes" if self.appendonly else "no", "--appendfsync", "everysec",
                                      "--dir", str(self.root)],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        import redis

        wait_for(lambda: redis.Redis(port=self.port, socket_timeout=1).ping(), 20, "redis")
        return self

    def url(self, db: int = 0) -> str:
        return f"redis://127.0.0.1:{self.port}/{db}"

    def kill9(self) -> None:
        assert self.proc is not None
        self.proc.kill()
        self.proc.wait(10)

    def stop(self) -> None:
        if self.proc and self.proc.poll() is None:
            self.proc.terminate()
            self.proc.wait(10)
        shutil.rmtree(self.root, ignore_errors=True)


class Chroma:
    """A Chroma server (`chroma run`, the binary the chromadb package installs) on a free port."""

    def __init__(self, root: Path):
        self.root = root
        self.port = free_port()
        self.proc: subprocess.Popen | None = None

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def start(self) -> Chroma:
        exe = Path(sys.executable).with_name("chroma")
        self.log = open(self.root / "chroma.log", "wb")  # noqa: SIM115
        self.proc = subprocess.Popen([str(exe), "run", "--path", str(self.root / "data"), "--host", "127.0.0.1",
                                      "--port", str(self.port)], stdout=self.log, stderr=subprocess.STDOUT,
                                     start_new_session=True, env={**os.environ, "ANONYMIZED_TELEMETRY": "False"})
        import httpx

        wait_for(lambda: httpx.get(f"{self.url}/api/v2/heartbeat", timeout=1).status_code == 200, 60, "chroma")
        return self

    def stop(self) -> None:
        if self.proc and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()


class Worker:
    """A real `celery worker` (prefork, with the beat scheduler embedded for the sweep)."""

    def __init__(self, env: dict[str, str], name: str, concurrency: int = 2, loglevel: str = "info"):
        self.loglevel = loglevel
        self.env = env
        self.name = name
        self.concurrency = concurrency
        self.root = Path(tempfile.mkdtemp(prefix=f"protoact-worker-{name}-"))
        self.proc: subprocess.Popen | None = None
        self.starts = 0

    @property
    def log_path(self) -> Path:
        return self.root / f"worker-{self.starts}.log"

    def start(self, timeout: float = 60) -> Worker:
        self.starts += 1
        self.log = open(self.log_path, "wb")  # noqa: SIM115
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "celery", "-A", "protoact_worker.celery_app:app", "worker", "-B",
             "--schedule", str(self.root / "beat-schedule"), "-c", str(self.concurrency), "--pool", "prefork",
             "-Q", "protoact,protoact.maintenance", "-n", f"{self.name}-{self.starts}@%h", "-l", self.loglevel, "--without-gossip",
             "--without-mingle"],
            env=self.env, cwd=REPO, stdout=self.log, stderr=subprocess.STDOUT, start_new_session=True)
        wait_for(lambda: self._ready() or self._died(), timeout, f"celery worker {self.name}")
        if self._died():
            raise RuntimeError(f"celery worker exited: {self.log_path.read_text()[-3000:]}")
        return self

    def _ready(self) -> bool:
        if b" ready." in self.log_path.read_bytes():
            return True
        if self.loglevel.lower() == "info":
            return False
        # Quieter log levels do not print the ready line: ask the node itself.
        out = subprocess.run([sys.executable, "-m", "celery", "-A", "protoact_worker.celery_app:app", "inspect", "ping",
                              "-d", f"{self.name}-{self.starts}@{socket.gethostname()}", "--timeout", "1"],
                             env=self.env, cwd=REPO, capture_output=True, text=True)
        return out.returncode == 0 and "pong" in out.stdout

    def _died(self) -> bool:
        return self.proc is not None and self.proc.poll() is not None

    def kill9(self) -> None:
        """SIGKILL the whole worker: the main process, its pool children and the embedded beat."""
        assert self.proc is not None
        os.killpg(self.proc.pid, signal.SIGKILL)
        self.proc.wait(10)

    def stop(self) -> None:
        if self.proc and self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(8)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(10)

    def logs(self) -> str:
        return "\n".join(p.read_text(errors="replace") for p in sorted(self.root.glob("worker-*.log")))


def alembic_config(url: str):
    from alembic.config import Config

    cfg = Config(str(REPO / "alembic.ini"))
    cfg.attributes["url"] = url
    return cfg


class LoopbackHTTPServer:
    """A small real HTTP server on 127.0.0.1 (a thread); `handler(method, path, headers, body)`
    returns (status, json body). Stands in for a remote party (a LIMS callback receiver, sim_runner)."""

    def __init__(self, handler):
        import threading
        from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

        outer = self
        self.handler = handler
        self.requests: list[dict] = []

        class H(BaseHTTPRequestHandler):
            def _do(self):
                import json

                n = int(self.headers.get("Content-Length") or 0)
                body = self.rfile.read(n) if n else b""
                req = {"method": self.command, "path": self.path, "headers": dict(self.headers), "body": body}
                outer.requests.append(req)
                status, payload = outer.handler(req)
                raw = json.dumps(payload).encode()
                self.send_response(status)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(raw)))
                self.end_headers()
                self.wfile.write(raw)

            do_GET = do_POST = _do

            def log_message(self, *args):
                pass

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), H)
        self.port = self.server.server_address[1]
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.server.shutdown()
        self.server.server_close()
