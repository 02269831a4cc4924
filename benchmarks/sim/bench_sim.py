"""sim_runner benchmark: physics steps/s of the scene vs a raw mj_step loop on the same model;
rendered frames/s for both cameras; policy round-trip latency p50/p99 for the scripted policy
over HTTP on loopback (msgpack and JSON) vs in-process; end-to-end control-loop rate.

    MUJOCO_GL=egl .venv-sim/bin/python benchmarks/sim/bench_sim.py [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import time

import mujoco
import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

from protoact_sim import wire
from protoact_sim.client import PolicyClient
from protoact_sim.expert import ScriptedPolicy
from protoact_sim.runner import run_episode
from protoact_sim.scene import CAMERAS
from protoact_sim.tasks import WetLabEnv


def pct(xs, q):
    return float(np.percentile(np.asarray(xs), q))


def expert_actions(env: WetLabEnv, task: str, seed: int) -> np.ndarray:
    pol = ScriptedPolicy(model=env.model)
    env.set_task(task)
    obs = env.reset(seed=seed)
    pol.reset(task)
    acts = []
    while not env.timed_out():
        for a in pol.infer(obs):
            acts.append(a)
            obs = env.step(a)
    return np.asarray(acts)


def bench_physics(image_size: int) -> dict:
    env = WetLabEnv("dish_place", image_size=image_size, render=False)
    acts = expert_actions(env, "dish_place", 0)
    env.reset(seed=0)
    t0 = time.perf_counter()
    for a in acts:
        env.data.ctrl[:6] = a[:6]
        env.data.ctrl[6:8] = a[6] * 0.045
        mujoco.mj_step(env.model, env.data, nstep=env.n_substeps)
    dt_raw = time.perf_counter() - t0
    raw = len(acts) * env.n_substeps / dt_raw
    env.reset(seed=0)
    t0 = time.perf_counter()
    for a in acts:
        env.data.ctrl[:6] = a[:6]
        env.data.ctrl[6:8] = a[6] * 0.045
        for _ in range(env.n_substeps):
            mujoco.mj_step(env.model, env.data)
    raw_py = len(acts) * env.n_substeps / (time.perf_counter() - t0)
    env.reset(seed=0)
    t0 = time.perf_counter()
    for a in acts:
        env.step(a)  # validation + clipping + nstep mj_step + state/env-state observation
        env.success()
    dt_env = time.perf_counter() - t0
    return {"raw_mj_step_per_s (nstep loop)": raw, "raw_mj_step_per_s (python loop)": raw_py,
            "scene_physics_steps_per_s (env.step + predicate)": len(acts) * env.n_substeps / dt_env,
            "control_steps_per_s (no render)": len(acts) / dt_env, "substeps_per_control_step": env.n_substeps,
            "timestep_s": env.model.opt.timestep}


def bench_render(image_size: int, n: int = 300) -> dict:
    env = WetLabEnv("lid_open", image_size=image_size, render=True)
    env.reset(seed=0)
    out = {}
    for cam in CAMERAS:
        env.render(cam)
        t0 = time.perf_counter()
        for _ in range(n):
            env.render(cam)
        out[f"{cam}_fps@{image_size}px"] = n / (time.perf_counter() - t0)
    env.close()
    return out


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def bench_latency(image_size: int, n: int = 300) -> dict:
    env = WetLabEnv("lid_open", image_size=image_size, render=True)
    obs = env.reset(seed=0)
    env.close()
    send = {k: v for k, v in obs.items()}
    res = {}
    pol = ScriptedPolicy()
    pol.reset("lid_open")
    pol.infer(send)  # plan once
    lat = []
    for _ in range(n):
        t0 = time.perf_counter()
        pol.infer(send)
        lat.append((time.perf_counter() - t0) * 1000)
    res["in_process_ms"] = {"p50": pct(lat, 50), "p99": pct(lat, 99)}
    plan = []
    for _ in range(10):  # the scripted expert plans (IK over the whole trajectory) on its first call
        pol.reset("lid_open")
        t0 = time.perf_counter()
        pol.infer(send)
        plan.append((time.perf_counter() - t0) * 1000)
    res["in_process_first_call_with_planning_ms"] = {"p50": pct(plan, 50), "p99": pct(plan, 99)}
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "protoact_sim.cli", "serve", "--policy", "scripted",
                             "--port", str(port)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    url = f"http://127.0.0.1:{port}"
    try:
        for _ in range(300):
            try:
                PolicyClient(url, timeout=1).health()
                break
            except Exception:
                time.sleep(0.2)
        for name, fmt in (("http_msgpack_ms", wire.MSGPACK), ("http_json_ms", wire.JSON)):
            c = PolicyClient(url, fmt=fmt)
            c.reset("lid_open")
            c.infer(send)
            lat, srv = [], []
            for _ in range(n):
                t0 = time.perf_counter()
                c.infer(send)
                lat.append((time.perf_counter() - t0) * 1000)
                srv.append(c.last_timing["server_ms"])
            res[name] = {"p50": pct(lat, 50), "p99": pct(lat, 99), "server_p50": pct(srv, 50)}
            c.close()
        # the same observation over the websocket (openpi's protocol and its real client)
        try:
            from openpi_client.websocket_client_policy import WebsocketClientPolicy

            ws = WebsocketClientPolicy(host="127.0.0.1", port=port)
            ws.infer({"reset": True, "task": "lid_open"})
            ws_obs = {k: v for k, v in send.items() if k != "task"}
            ws.infer(ws_obs)
            lat, srv = [], []
            for _ in range(n):
                t0 = time.perf_counter()
                out = ws.infer(ws_obs)
                lat.append((time.perf_counter() - t0) * 1000)
                srv.append(out["server_timing"]["infer_ms"])
            res["websocket_openpi_ms"] = {"p50": pct(lat, 50), "p99": pct(lat, 99), "server_p50": pct(srv, 50)}
            ws._ws.close()
        except ImportError:
            res["websocket_openpi_ms"] = "openpi-client not installed"
        # end-to-end control loop over HTTP: render both cameras, send, apply chunks, check predicate
        c = PolicyClient(url)
        spec = c.metadata()["observation"]
        env = WetLabEnv("lid_open", image_size=image_size, render=True)
        steps, t0 = 0, time.perf_counter()
        for seed in range(3):
            steps += run_episode(env, c, "lid_open", seed, set(spec)).steps
        res["end_to_end_http_control_hz (2 cameras rendered)"] = steps / (time.perf_counter() - t0)
        steps, t0 = 0, time.perf_counter()
        ip = ScriptedPolicy(model=env.model)
        for seed in range(3):
            steps += run_episode(env, ip, "lid_open", seed).steps
        res["end_to_end_in_process_control_hz (2 cameras rendered)"] = steps / (time.perf_counter() - t0)
        env.close()
    finally:
        proc.kill()
        proc.wait()
    return res


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--image-size", type=int, default=96)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    out = {"mujoco": mujoco.__version__, "MUJOCO_GL": os.environ.get("MUJOCO_GL"), "cpus": os.cpu_count()}
    out["physics"] = bench_physics(a.image_size)
    out["render"] = bench_render(a.image_size)
    out["policy_roundtrip"] = bench_latency(a.image_size)
    for section, vals in out.items():
        if isinstance(vals, dict):
            print(f"[{section}]")
            for k, v in vals.items():
                if isinstance(v, dict):
                    print(f"  {k}: " + ", ".join(f"{kk}={vv:.3f}" for kk, vv in v.items()))
                else:
                    print(f"  {k}: {v:,.4g}" if isinstance(v, float) else f"  {k}: {v}")
        else:
            print(f"{section}: {vals}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
