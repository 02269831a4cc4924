"""What users' clients need from the policy server: openpi's websocket protocol (driven by the
real `openpi-client` package), per-session policy state, input limits, Gymnasium registration."""

import threading

import httpx
import msgpack
import numpy as np
import pytest
from protoact_sim import wire
from protoact_sim.client import PolicyClient
from protoact_sim.policies import load_policy
from protoact_sim.runner import evaluate
from protoact_sim.server import create_app
from protoact_sim.tasks import TASKS, WetLabEnv
from sim_helpers import ThreadServer

STATE_ONLY = {"observation.state": {}, "observation.environment_state": {}}


@pytest.fixture(scope="module")
def obs():
    env = WetLabEnv("lid_open", image_size=96, render=False)
    o = env.reset(seed=3)
    env.close()
    return {k: v for k, v in o.items() if k != "task"}


@pytest.fixture(scope="module")
def small_server():
    with ThreadServer(create_app(load_policy("scripted"), name="scripted", max_body_bytes=200_000,
                                 max_sessions=4)) as srv:
        yield srv


def test_openpi_websocket_client_gets_metadata_and_actions(scripted_server, obs):
    from openpi_client.websocket_client_policy import WebsocketClientPolicy

    client = WebsocketClientPolicy(host="127.0.0.1", port=scripted_server.port)
    md = client.get_server_metadata()
    assert md["policy_type"] == "scripted" and md["action"]["names"][-1] == "gripper_cmd"
    assert md["observation"]["observation.state"]["names"][0] == "j1"
    reply = client.infer({"reset": True, "task": TASKS["lid_open"].instruction})  # by instruction text
    assert reply == {"ok": True, "task": TASKS["lid_open"].instruction}
    out = client.infer(obs)  # openpi's own msgpack-numpy encoding: bytes keys, '<f4' dtypes
    assert out["actions"].dtype == np.float32 and out["actions"].shape == (10, 7)
    assert out["done"] is False and out["server_timing"]["infer_ms"] > 0
    with pytest.raises(RuntimeError, match="shape"):  # a bad observation: a text frame naming it
        client.infer({**obs, "observation.state": np.zeros(5, np.float32)})
    assert client.infer(obs)["actions"].shape == (10, 7)  # the connection is still usable


def test_openpi_encoding_over_http_too(scripted_server, obs):
    from openpi_client import msgpack_numpy

    sid = {"x-session-id": "openpi-http"}
    httpx.post(scripted_server.url + "/reset", json={"task": "lid_open"}, headers=sid).raise_for_status()
    r = httpx.post(scripted_server.url + "/infer", content=msgpack_numpy.packb(obs),
                   headers={"content-type": wire.MSGPACK, **sid})
    assert r.status_code == 200, r.text
    assert wire.unpack(r.content)["actions"].shape == (10, 7)


def test_two_concurrent_evaluations_equal_two_sequential_ones(scripted_server):
    """Each client is its own session: interleaved requests of two evaluations of different tasks
    must not touch each other's plans."""
    def run(task, seed, out):
        client = PolicyClient(scripted_server.url)
        out[task] = evaluate(client, task, 2, seed, progress=False, spec=STATE_ONLY)["episodes"]

    sequential, concurrent = {}, {}
    run("lid_open", 3, sequential)
    run("dish_takeout", 4, sequential)
    threads = [threading.Thread(target=run, args=("lid_open", 3, concurrent)),
               threading.Thread(target=run, args=("dish_takeout", 4, concurrent))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert concurrent == sequential
    assert all(e["status"] == "success" for eps in sequential.values() for e in eps)


def test_sessions_are_separate_and_bounded(small_server, obs):
    a = {"x-session-id": "a"}
    httpx.post(small_server.url + "/reset", json={"task": "lid_open"}, headers=a).raise_for_status()
    # session b was never reset, so it has no task: its own error, not session a's plan
    r = httpx.post(small_server.url + "/infer", content=wire.pack(obs), headers={"content-type": wire.MSGPACK,
                                                                                  "x-session-id": "b"})
    assert r.status_code == 422 and "task" in r.json()["detail"]
    r = httpx.post(small_server.url + "/infer", content=wire.pack(obs), headers={"content-type": wire.MSGPACK, **a})
    assert r.status_code == 200
    for i in range(6):
        httpx.post(small_server.url + "/reset", json={"task": "lid_open"}, headers={"x-session-id": f"s{i}"})
    assert httpx.get(small_server.url + "/healthz").json()["sessions"] <= 4


def _typed(dtype, shape, data: bytes):
    return {"__ndarray__": True, "dtype": dtype, "shape": shape, "data": data}


@pytest.mark.parametrize("array,match", [
    (_typed("float32", [2**40, 2**40], b""), "elements"),            # product overflows int64
    (_typed("float32", [7, -1], b""), "non-negative"),
    (_typed("float32", [1] * 12, b"\0" * 4), "axes"),
    (_typed("float32", [7], b"\0" * 27), "needs 28"),                 # inconsistent with the shape
    (_typed(">f4", [7], b"\0" * 28), "big-endian"),
    (_typed("object", [7], b"\0" * 28), "not allowed"),
    (_typed("V8", [7], b"\0" * 56), "not allowed"),
])
def test_overflowing_or_inconsistent_shapes_are_422(scripted_server, obs, array, match):
    body = msgpack.packb({**{k: wire._enc(v, True) for k, v in obs.items()}, "observation.state": array},
                         use_bin_type=True)
    r = httpx.post(scripted_server.url + "/infer", content=body, headers={"content-type": wire.MSGPACK})
    assert r.status_code == 422, r.text
    p = r.json()
    assert match in p["detail"] and p["code"] == "malformed_observation" and p["status"] == 422


def test_bodies_are_size_limited(small_server, obs):
    big = wire.pack({**obs, "padding": np.zeros(300_000, np.uint8)})
    r = httpx.post(small_server.url + "/infer", content=big, headers={"content-type": wire.MSGPACK})
    assert r.status_code == 413 and r.headers["content-type"] == "application/problem+json"
    assert r.json()["code"] == "payload_too_large"

    def chunks():  # no Content-Length: counted as it streams
        for _ in range(30):
            yield b"\0" * 10_000

    r = httpx.post(small_server.url + "/infer", content=chunks(), headers={"content-type": wire.MSGPACK})
    assert r.status_code == 413
    assert httpx.get(small_server.url + "/healthz").status_code == 200


def test_problem_details_shape(scripted_server):
    r = httpx.post(scripted_server.url + "/reset", json={"task": "make_coffee"})
    p = r.json()
    assert set(p) >= {"type", "title", "status", "detail", "code"} and p["code"] == "unknown_task"


def test_tasks_are_gymnasium_environments():
    import gymnasium as gym
    import protoact_sim  # noqa: F401  (registers the environments)

    env = gym.make("protoact_sim/LidOpen-v0", obs_type="state")
    obs, info = env.reset(seed=5)
    assert set(obs) == {"agent_pos", "environment_state"} and env.observation_space.contains(obs)
    steps, truncated, reward = 0, False, None
    hold = np.concatenate([obs["agent_pos"][:6], [0.0]]).astype(np.float32)
    while not truncated:
        obs, reward, terminated, truncated, info = env.step(hold)
        assert not terminated
        steps += 1
    assert steps == TASKS["lid_open"].max_steps and info["is_success"] is False and reward == 0.0
    env.close()
    pix = gym.make("protoact_sim/TubePickup-v0", image_size=32)
    o, _ = pix.reset(seed=0)
    assert o["pixels"]["front"].shape == (32, 32, 3) and o["agent_pos"].shape == (7,)
    pix.close()
