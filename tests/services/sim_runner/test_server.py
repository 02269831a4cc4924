"""Policy server endpoints over real HTTP on loopback (msgpack and JSON), the client, the
evaluation loop, and episodes that error when the server dies."""

import subprocess
import sys

import httpx
import msgpack
import numpy as np
import pytest
from protoact_sim import wire
from protoact_sim.client import PolicyClient
from protoact_sim.errors import PolicyServerError
from protoact_sim.runner import evaluate
from protoact_sim.tasks import WetLabEnv
from sim_helpers import free_port, wait_http


@pytest.fixture(scope="module")
def obs():
    env = WetLabEnv("lid_open", image_size=96)
    o = env.reset(seed=3)
    env.close()
    return o


def test_healthz_and_metadata(scripted_server):
    r = httpx.get(scripted_server.url + "/healthz")
    assert r.status_code == 200 and r.json()["status"] == "ok"
    assert "timing" in r.json() and "Server-Timing" in r.headers
    md = httpx.get(scripted_server.url + "/metadata").json()
    assert md["policy_type"] == "scripted" and md["fps"] == 20 and md["chunk_size"] == 10
    assert md["action"]["shape"] == [7]
    assert md["observation"]["observation.state"] == {
        "dtype": "float32", "shape": [7], "names": md["observation"]["observation.state"]["names"], "required": True}
    assert md["observation"]["observation.images.front"]["shape"] == [96, 96, 3]


def test_infer_msgpack_typed_buffers(scripted_server, obs):
    c = PolicyClient(scripted_server.url, fmt=wire.MSGPACK)
    c.reset("lid_open")
    acts = c.infer(obs)
    assert acts.shape == (10, 7) and acts.dtype == np.float32
    assert c.last_timing["server_ms"] > 0 and c.last_timing["infer_ms"] > 0
    # the raw wire really is msgpack with typed buffers (no pickle)
    body = wire.pack({"observation.state": obs["observation.state"],
                      "observation.environment_state": obs["observation.environment_state"]})
    r = httpx.post(scripted_server.url + "/infer", content=body,
                   headers={"content-type": wire.MSGPACK, "x-session-id": c.session_id})  # c's session: reset
    assert r.headers["content-type"] == wire.MSGPACK
    raw = msgpack.unpackb(r.content)
    assert raw["actions"]["dtype"] == "float32" and raw["actions"]["shape"] == [10, 7]
    assert isinstance(raw["actions"]["data"], bytes)


def test_infer_json_lists_and_typed(scripted_server, obs):
    httpx.post(scripted_server.url + "/reset", json={"task": "lid_open"}).raise_for_status()
    r = httpx.post(scripted_server.url + "/infer", json={
        "observation.state": obs["observation.state"].tolist(),
        "observation.environment_state": obs["observation.environment_state"].tolist()})
    assert r.status_code == 200, r.text
    body = r.json()
    acts = wire.decode_array(body["actions"])
    assert acts.shape == (10, 7) and body["timing"]["server_ms"] > 0
    c = PolicyClient(scripted_server.url, fmt=wire.JSON)
    c.reset("lid_open")
    assert c.infer(obs).shape == (10, 7)


@pytest.mark.parametrize("fmt", [wire.MSGPACK, wire.JSON])
@pytest.mark.parametrize("bad,match", [
    ({"observation.state": np.zeros(6, np.float32)}, "shape"),
    ({"observation.state": np.zeros(7, np.float64)}, "dtype"),
    ({"observation.images.front": np.zeros((96, 96, 3), np.float32)}, "dtype"),
    ({"observation.images.front": np.zeros((64, 64, 3), np.uint8)}, "shape"),
    ({"observation.state": np.full(7, np.nan, np.float32)}, "NaN"),
])
def test_malformed_observation_is_422_problem(scripted_server, obs, fmt, bad, match):
    good = {k: v for k, v in obs.items() if k != "task"}
    good.update(bad)
    r = httpx.post(scripted_server.url + "/infer", content=wire.pack(good, fmt), headers={"content-type": fmt})
    assert r.status_code == 422
    assert r.headers["content-type"] == "application/problem+json"
    p = r.json()
    assert p["status"] == 422 and p["title"] and match in p["detail"] and p["type"].startswith("https://")


def test_missing_feature_and_garbage_body(scripted_server):
    r = httpx.post(scripted_server.url + "/infer", json={"observation.state": [0.0] * 7})
    assert r.status_code == 422 and "observation.environment_state" in r.json()["detail"]
    r = httpx.post(scripted_server.url + "/infer", content=b"\xc1\xff", headers={"content-type": wire.MSGPACK})
    assert r.status_code == 422 and "msgpack" in r.json()["detail"]
    r = httpx.post(scripted_server.url + "/infer", content=b"{not json", headers={"content-type": wire.JSON})
    assert r.status_code == 422


def test_unknown_task_reset_is_404_problem(scripted_server):
    r = httpx.post(scripted_server.url + "/reset", json={"task": "make_coffee"})
    assert r.status_code == 404 and "unknown task" in r.json()["detail"]


def test_client_eval_against_scripted_server(scripted_server, tmp_path):
    c = PolicyClient(scripted_server.url)
    md = c.metadata()
    res = evaluate(c, ["tube_pickup", "lid_close"], 2, seed=5, out=tmp_path, videos_per_task=1,
                   progress=False, spec=md["observation"])
    assert res["table"]["tube_pickup"]["success"] == 2 and res["table"]["lid_close"]["success"] == 2
    assert (tmp_path / "table.md").read_text().count("|") > 10
    assert len(res["videos"]) == 2 and all((tmp_path / "videos").iterdir())


def test_server_down_mid_episode_is_an_error_not_a_failure(tmp_path):
    port = free_port()
    exe = [sys.executable, "-m", "protoact_sim.cli", "serve", "--policy", "scripted", "--port", str(port)]
    proc = subprocess.Popen(exe, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    try:
        wait_http(url + "/healthz", proc=proc)
        client = PolicyClient(url, timeout=5)
        md = client.metadata()

        class KillingClient:
            calls = 0

            def reset(self, task):
                client.reset(task)

            def infer(self, o):
                KillingClient.calls += 1
                if KillingClient.calls == 3:
                    proc.kill()
                    proc.wait()
                return client.infer(o)

        res = evaluate(KillingClient(), "dish_place", 3, progress=False, spec=md["observation"])
    finally:
        if proc.poll() is None:
            proc.kill()
    row = res["table"]["dish_place"]
    assert row == {"success": 0, "failure": 0, "error": 3, "episodes": 3, "success_rate": 0.0}
    assert "unreachable" in res["episodes"][0]["error"]
    with pytest.raises(PolicyServerError, match="unreachable"):
        PolicyClient(url, timeout=2).health()


def test_nan_actions_are_an_episode_error():
    class NanPolicy:
        def reset(self, task):
            pass

        def infer(self, o):
            return np.full((5, 7), np.nan, np.float32)

    res = evaluate(NanPolicy(), "lid_open", 2, progress=False)
    assert res["table"]["lid_open"]["error"] == 2
    assert "NaN" in res["episodes"][0]["error"]
