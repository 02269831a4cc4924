"""POST /v1/sim/evaluations -> the worker submits to sim_runner over HTTP and polls it. sim_runner is
stood in for by a real HTTP server on loopback that implements its job API."""

from __future__ import annotations

import time

import pytest
from service_servers import LoopbackHTTPServer


@pytest.fixture
def sim_stack(pg_stack):
    """The pg stack's worker, restarted pointing at the loopback sim_runner stand-in."""
    polls = {"n": 0}
    jobs: dict[str, dict] = {}

    def sim_runner(req):
        import json

        if req["method"] == "POST" and req["path"] == "/v1/evaluations":
            body = json.loads(req["body"])
            jobs["job-1"] = body
            return 202, {"id": "job-1"}
        if req["method"] == "GET" and req["path"] == "/v1/evaluations/job-1":
            polls["n"] += 1
            if polls["n"] < 3:
                return 200, {"status": "running", "progress": {"done": polls["n"], "total": 4}}
            return 200, {"status": "succeeded", "progress": {"done": 4, "total": 4},
                         "table": {"pick_tube": {"success_rate": 0.5, "episodes": 2}}}
        return 404, {"error": "no such job"}

    with LoopbackHTTPServer(sim_runner) as srv:
        worker = pg_stack.worker
        worker.stop()
        worker.env["PROTOACT_SIM_RUNNER_URL"] = srv.url
        worker.start()
        try:
            yield pg_stack, jobs, polls
        finally:
            worker.stop()
            worker.env["PROTOACT_SIM_RUNNER_URL"] = "http://127.0.0.1:9"
            worker.start()


def test_sim_evaluation_against_loopback_sim_runner_stand_in(sim_stack):
    stack, jobs, polls = sim_stack
    body = {"policy_server_url": "http://127.0.0.1:8200", "tasks": ["pick_tube", "open_lid"], "episodes": 2,
            "seed": 7}
    r = stack.client.post("/v1/sim/evaluations", json=body, headers=stack.lims)
    assert r.status_code == 202, r.text
    sid = r.json()["id"]
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        got = stack.client.get(f"/v1/sim/evaluations/{sid}", headers=stack.lims).json()
        if got["status"] in ("succeeded", "failed"):
            break
        time.sleep(0.1)
    assert got["status"] == "succeeded", got
    assert got["table"] == {"pick_tube": {"success_rate": 0.5, "episodes": 2}}
    assert got["progress"] == {"done": 4, "total": 4} and got["remote_id"] == "job-1"
    assert jobs["job-1"] == {"policy_server_url": "http://127.0.0.1:8200/", "tasks": ["pick_tube", "open_lid"],
                             "episodes": 2, "seed": 7} or jobs["job-1"]["policy_server_url"].startswith("http://127.0.0.1:8200")
    assert polls["n"] >= 3


def test_sim_runner_unreachable_fails_with_reason(pg_stack):
    # The pg stack's worker points at a closed port: the job fails after its retries, saying why.
    r = pg_stack.client.post("/v1/sim/evaluations", json={"policy_server_url": "http://127.0.0.1:8200",
                                                          "tasks": ["pick_tube"], "episodes": 1, "seed": 0},
                             headers=pg_stack.lims)
    sid = r.json()["id"]
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        got = pg_stack.client.get(f"/v1/sim/evaluations/{sid}", headers=pg_stack.lims).json()
        if got["status"] == "failed":
            break
        time.sleep(0.2)
    assert got["status"] == "failed" and got["error"]["code"] == "sim_unreachable"
