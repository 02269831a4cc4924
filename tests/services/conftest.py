"""Fixtures for the service tests: a private PostgreSQL and redis-server on free loopback ports, a
real `celery worker` subprocess per database, and the real FastAPI app (in-process ASGI) over the
same database and broker. Rows are built through the API or the store's services, never faked."""

from __future__ import annotations

import os
import time
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from service_servers import (
    CALLBACK_SECRET,
    REPO,
    Chroma,
    Postgres,
    Redis,
    Worker,
    alembic_config,
    missing_binaries,
)

LOOPBACK = '["127.0.0.0/8", "::1/128", "localhost"]'
FAST_JOB_SETTINGS = {
    # Short limits so that a killed worker's stages are swept within seconds.
    # (generous enough for a 2-core machine shared with other jobs).
    "PROTOACT_TASK_SOFT_TIME_LIMIT_S": "40",
    "PROTOACT_TASK_HARD_TIME_LIMIT_S": "50",
    "PROTOACT_HEARTBEAT_INTERVAL_S": "1",
    "PROTOACT_STALE_AFTER_S": "6",
    "PROTOACT_SWEEP_INTERVAL_S": "2",
    "PROTOACT_BROKER_VISIBILITY_TIMEOUT_S": "600",  # recovery must come from the sweep
    "PROTOACT_BACKEND_RETRY_BACKOFF_S": "0.2",
    "PROTOACT_BACKEND_MAX_RETRIES": "2",
    "PROTOACT_CALLBACK_BACKOFF_S": "0.2",
    "PROTOACT_CALLBACK_MAX_ATTEMPTS": "4",
    "PROTOACT_CALLBACK_SECRET": CALLBACK_SECRET,
    "PROTOACT_OUTBOUND_ALLOW": LOOPBACK,
    "PROTOACT_SIM_POLL_INTERVAL_S": "0.3",
}


@pytest.fixture(scope="session")
def servers_available() -> None:
    reason = missing_binaries()
    if reason:
        pytest.skip(reason)


@pytest.fixture(scope="session")
def postgres(servers_available: None) -> Iterator[Postgres]:
    pg = Postgres().start()
    yield pg
    pg.stop()


@pytest.fixture(scope="session")
def redis_server(servers_available: None) -> Iterator[Redis]:
    r = Redis().start()
    yield r
    r.stop()


@pytest.fixture(scope="session")
def chroma_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Chroma]:
    """One Chroma server (`chroma run`) that the API and the workers of both stacks share."""
    c = Chroma(tmp_path_factory.mktemp("chroma")).start()
    yield c
    c.stop()


class Stack:
    """One database + its worker + the API app, with helpers that talk HTTP like a client would."""

    def __init__(self, kind: str, db_url: str, broker_url: str, tmp: Path, kb_url: str,
                 sim_runner_url: str = "http://127.0.0.1:9"):
        from fastapi.testclient import TestClient
        from protoact_api.app import create_app

        self.kind = kind
        self.db_url = db_url
        self.broker_url = broker_url
        # Each stack its own collection on the shared Chroma server.
        collection = f"protoact_{kind}_{uuid.uuid4().hex[:6]}"
        self.env = {**os.environ, **FAST_JOB_SETTINGS, "PROTOACT_DATABASE_URL": db_url,
                    "PROTOACT_BROKER_URL": broker_url, "PROTOACT_KB_URL": kb_url, "PROTOACT_KB_COLLECTION": collection,
                    "PROTOACT_KB_DIR": str(tmp / "kb-unused"),
                    "PROTOACT_SIM_RUNNER_URL": sim_runner_url, "PYTHONPATH": str(REPO)}
        self.settings = self.api_settings(kb_url=kb_url, kb_collection=collection, kb_dir=tmp / "kb-unused",
                                          kb_uploads_dir=tmp / "kb_uploads")
        self.app = create_app(self.settings)
        self.client = TestClient(self.app, raise_server_exceptions=False)
        self.client.__enter__()
        self.worker = Worker(self.env, name=f"{kind}-{uuid.uuid4().hex[:6]}")
        self.admin_key = self._bootstrap_key()
        self.lims_key = self.create_key("lims", ["lims"])
        self.reviewer_key = self.create_key("reviewer", ["reviewer"])

    def api_settings(self, **overrides: Any):
        """The API's settings for this stack, as a deployment would have them (no development mode)."""
        import json

        from protoact_api.settings import ApiSettings

        base = {"database_url": self.db_url, "broker_url": self.broker_url, "stale_after_s": 6,
                "api_key_cache_s": 0.5, "webhook_tolerance_s": 300, "callback_secret": CALLBACK_SECRET,
                "outbound_allow": json.loads(LOOPBACK), "rate_limit_per_ip": "100000/minute",
                "rate_limit_per_key": "100000/minute", "rate_limit_auth_failures_per_ip": "100000/minute",
                "metrics_token": "test-metrics-token"}
        if hasattr(self, "settings"):
            base.update(self.settings.model_dump(include={"kb_url", "kb_collection", "kb_dir", "kb_uploads_dir"}))
        return ApiSettings(**{**base, **overrides})

    def _bootstrap_key(self, tenant: str | None = None) -> str:
        from protoact.store.auth.service import AuthService

        with self.app.state.database.unit_of_work() as uow:
            svc = AuthService(uow.session)
            tenant_id = svc.create_tenant(tenant).id if tenant else svc.ensure_default_tenant().id
            _, key = svc.create_api_key("test-admin", ["admin"], tenant_id=tenant_id)
            uow.commit()
        return key

    def new_tenant(self) -> dict[str, str]:
        """A fresh tenant with an admin key and a lims+reviewer key: {"admin": key, "user": key}."""
        admin = self._bootstrap_key(f"tenant-{uuid.uuid4().hex[:8]}")
        r = self.client.post("/v1/admin/api-keys", json={"name": "user", "scopes": ["lims", "reviewer"]},
                             headers=self.h(admin))
        assert r.status_code == 201, r.text
        return {"admin": admin, "user": r.json()["key"]}

    def create_key(self, name: str, scopes: list[str]) -> str:
        r = self.client.post("/v1/admin/api-keys", json={"name": name, "scopes": scopes}, headers=self.h(self.admin_key))
        assert r.status_code == 201, r.text
        return r.json()["key"]

    @staticmethod
    def h(key: str) -> dict[str, str]:
        return {"Authorization": f"Bearer {key}"}

    @property
    def lims(self) -> dict[str, str]:
        return self.h(self.lims_key)

    @property
    def reviewer(self) -> dict[str, str]:
        return self.h(self.reviewer_key)

    @property
    def admin(self) -> dict[str, str]:
        return self.h(self.admin_key)

    # -- helpers -------------------------------------------------------------------------------
    def create_protocol(self, text: str, external_id: str | None = None, **extra: Any) -> dict[str, Any]:
        body = {"external_id": external_id or f"LIMS-{uuid.uuid4().hex[:8]}", "title": "A protocol", "text": text,
                "metadata": {"lab": "B2"}, **extra}
        r = self.client.post("/v1/protocols", json=body, headers=self.lims)
        assert r.status_code in (200, 201), r.text
        return r.json()

    def start_parse(self, protocol_id: str, **body: Any) -> str:
        return self.start_parse_with(protocol_id, self.lims, **body)

    def start_parse_with(self, protocol_id: str, headers: dict[str, str], **body: Any) -> str:
        r = self.client.post(f"/v1/protocols/{protocol_id}/parses", json={"backend": "rules", **body},
                             headers=headers)
        assert r.status_code == 202, r.text
        return r.json()["id"]

    def wait_parse(self, parse_id: str, timeout: float = 60) -> dict[str, Any]:
        return self.wait_parse_with(parse_id, self.lims, timeout)

    def wait_parse_with(self, parse_id: str, headers: dict[str, str], timeout: float = 60) -> dict[str, Any]:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            body = self.client.get(f"/v1/parses/{parse_id}", headers=headers).json()
            if body["status"] in ("succeeded", "failed"):
                return body
            time.sleep(0.1)
        raise AssertionError(f"parse {parse_id} not finished after {timeout}s: {body}\n{self.worker.logs()[-4000:]}")

    def wait_revision(self, parse_id: str, number: int, timeout: float = 60) -> dict[str, Any]:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            r = self.client.get(f"/v1/parses/{parse_id}/revisions/{number}", headers=self.reviewer)
            if r.status_code == 200 and r.json()["status"] in ("succeeded", "failed"):
                return r.json()
            time.sleep(0.1)
        raise AssertionError(f"revision {number} of {parse_id} not finished\n{self.worker.logs()[-4000:]}")

    def wait_batch(self, batch_id: str, timeout: float = 120) -> dict[str, Any]:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            body = self.client.get(f"/v1/batches/{batch_id}", params={"results": "false"}, headers=self.lims).json()
            if body["done"]:
                return self.client.get(f"/v1/batches/{batch_id}", headers=self.lims).json()
            time.sleep(0.25)
        raise AssertionError(f"batch not done after {timeout}s: {body['counts']}\n{self.worker.logs()[-4000:]}")

    def close(self) -> None:
        self.worker.stop()
        self.client.__exit__(None, None, None)


def _make_stack(kind: str, db_url: str, broker_url: str, tmp: Path, kb_url: str) -> Stack:
    from alembic import command

    command.upgrade(alembic_config(db_url), "head")
    stack = Stack(kind, db_url, broker_url, tmp, kb_url)
    stack.worker.start()
    return stack


@pytest.fixture(scope="session")
def pg_stack(postgres: Postgres, redis_server: Redis, chroma_server: Chroma,
             tmp_path_factory: pytest.TempPathFactory) -> Iterator[Stack]:
    stack = _make_stack("postgresql", postgres.create_database("protoact_stack"), redis_server.url(1),
                        tmp_path_factory.mktemp("pg-stack"), chroma_server.url)
    yield stack
    stack.close()


@pytest.fixture(scope="session")
def sqlite_stack(redis_server: Redis, chroma_server: Chroma,
                 tmp_path_factory: pytest.TempPathFactory) -> Iterator[Stack]:
    tmp = tmp_path_factory.mktemp("sqlite-stack")
    stack = _make_stack("sqlite", f"sqlite:///{tmp / 'protoact.db'}", redis_server.url(2), tmp, chroma_server.url)
    yield stack
    stack.close()


@pytest.fixture(params=["postgresql", "sqlite"])
def stack(request: pytest.FixtureRequest) -> Stack:
    """Both databases: PostgreSQL (deployments) and SQLite (the embedded default)."""
    return request.getfixturevalue("pg_stack" if request.param == "postgresql" else "sqlite_stack")


PROTOCOL = ("Aspirate the old medium from the culture dish. Wash the cells twice with 5 mL PBS. "
            "Add 2 mL of 0.25% trypsin and incubate at 37°C for 3 min. Add 6 mL complete medium and "
            "move everything into a 15 mL tube. Centrifuge the tube for 5 min at 300 g. "
            "Discard the supernatant, then resuspend the cells in 5 mL of fresh medium.")


@pytest.fixture
def protocol_text() -> str:
    return PROTOCOL


@pytest.fixture(scope="session")
def example_texts() -> list[str]:
    texts = [p.read_text(encoding="utf-8") for p in sorted((REPO / "examples").glob("*/original_protocol.txt"))]
    return texts or [PROTOCOL]


_MINE = (str(REPO / "tests" / "services" / "api"), str(REPO / "tests" / "services" / "worker"))


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Everything under tests/services/{api,worker} needs the real servers: mark it `services`."""
    for item in items:
        if str(item.path).startswith(_MINE):
            item.add_marker(pytest.mark.services)
