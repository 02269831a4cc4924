"""A tiny dataset recorded and loaded back with LeRobotDataset; a few ACT training steps with
LeRobot's own training code; the checkpoint served over HTTP and evaluated; bad checkpoints."""

import json

import numpy as np
import pytest
from protoact_sim.client import PolicyClient
from protoact_sim.dataset import collect_demos
from protoact_sim.errors import PolicyLoadError
from protoact_sim.policies import load_policy
from protoact_sim.runner import evaluate
from protoact_sim.server import create_app
from protoact_sim.train import train
from sim_helpers import ThreadServer, cli

IMG = 64


@pytest.fixture(scope="module")
def tiny_dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("ds") / "tube_demo"
    rep = collect_demos("tube_pickup", 2, root, repo_id="protoact/tube_demo", seed=3, image_size=IMG,
                        progress=False)
    assert rep.kept == {"tube_pickup": 2}
    return root


def test_dataset_loads_with_lerobot(tiny_dataset):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset("protoact/tube_demo", root=tiny_dataset)
    assert ds.num_episodes == 2 and ds.fps == 20
    item = ds[0]
    assert item["observation.images.front"].shape == (3, IMG, IMG)
    assert item["observation.images.wrist"].shape == (3, IMG, IMG)
    assert item["observation.state"].shape == (7,) and item["action"].shape == (7,)
    assert item["task"].startswith("Pick up the 15 mL tube")
    info = json.loads((tiny_dataset / "meta" / "info.json").read_text())
    assert info["robot_type"] == "protoact_lab_arm"


def test_failed_augmented_episodes_are_dropped(tmp_path, monkeypatch):
    import protoact_sim.dataset as dmod

    real = dmod.record_expert_episode

    def flaky(env, expert, task, seed, augment, speed, **kw):
        ok, frames = real(env, expert, task, seed, augment, speed, **kw)
        return (ok and not augment), frames  # pretend every augmented episode failed its task

    monkeypatch.setattr(dmod, "record_expert_episode", flaky)
    rep = collect_demos("lid_open", 2, tmp_path / "d", seed=0, image_size=32, progress=False)
    # attempts: 0 plain (kept), 1 augmented (dropped), 2 plain (kept)
    assert rep.kept == {"lid_open": 2} and rep.dropped_augmented == {"lid_open": 1}


def test_act_trains_serves_and_evaluates(tiny_dataset, tmp_path):
    stats_before = (tiny_dataset / "meta" / "stats.json").read_bytes()
    ckpt = train(tiny_dataset, "act", 3, tmp_path / "ckpt", "cpu", batch_size=2, num_workers=0)
    assert (tiny_dataset / "meta" / "stats.json").read_bytes() == stats_before  # floored on a copy
    assert (ckpt / "model.safetensors").is_file()
    policy = load_policy(str(tmp_path / "ckpt"), "cpu")
    assert policy.policy_type == "act" and policy.chunk_size == 10
    assert policy.spec["observation.images.front"]["shape"] == [IMG, IMG, 3]
    with ThreadServer(create_app(policy)) as srv:
        c = PolicyClient(srv.url)
        md = c.metadata()
        assert md["policy_type"] == "act"
        res = evaluate(c, "tube_pickup", 1, progress=False, image_size=IMG, spec=md["observation"])
    row = res["table"]["tube_pickup"]
    assert row["episodes"] == 1 and row["error"] == 0, res["episodes"]
    assert res["episodes"][0]["steps"] > 0


def test_folder_that_is_not_a_policy(tmp_path):
    with pytest.raises(PolicyLoadError, match="not a policy checkpoint"):
        load_policy(str(tmp_path), "cpu")
    (tmp_path / "config.json").write_text('{"hello": 1}')
    with pytest.raises(PolicyLoadError, match="no policy 'type'"):
        load_policy(str(tmp_path), "cpu")
    r = cli("serve", "--policy", str(tmp_path), "--port", "1")
    assert r.returncode == 2 and "error:" in r.stderr and "not a LeRobot policy checkpoint" in r.stderr
    assert np.__version__  # numpy present in the sim env


def test_state_only_act_and_diffusion_paths(tiny_dataset, tmp_path):
    """`--inputs state` (derived dataset without cameras via LeRobot's dataset tools) and the
    Diffusion policy: a couple of training steps each, then one chunk through the server."""
    from protoact_sim.tasks import WetLabEnv

    env = WetLabEnv("tube_pickup", image_size=IMG)
    obs = env.reset(seed=0)
    env.close()
    ckpt = train(tiny_dataset, "act", 2, tmp_path / "act_state", "cpu", batch_size=4, num_workers=0, inputs="state")
    pol = load_policy(str(ckpt), "cpu")
    assert not any(k.startswith("observation.images.") for k in pol.spec)
    ckpt = train(tiny_dataset, "diffusion", 2, tmp_path / "diff", "cpu", batch_size=2, num_workers=0)
    diff = load_policy(str(ckpt), "cpu")
    assert diff.policy_type == "diffusion" and diff.chunk_size == 8
    for p in (pol, diff):
        with ThreadServer(create_app(p)) as srv:
            c = PolicyClient(srv.url)
            c.reset("tube_pickup")
            send = {k: v for k, v in obs.items() if k in c.metadata()["observation"]}
            acts = c.infer(send)
            assert acts.shape == (p.chunk_size, 7) and np.all(np.isfinite(acts))


def test_training_normalises_object_poses_and_leaves_the_dataset_as_recorded(tiny_dataset, tmp_path):
    """LeRobot leaves ENV features raw by default; our training normalises them (so the policy can
    read object poses that vary by centimetres) with a std floor for near-constant features, on a
    copy of the stats: the user's dataset is untouched."""
    import torch
    from protoact_sim.train import MIN_STATE_STD

    stats_file = tiny_dataset / "meta" / "stats.json"
    before = stats_file.read_bytes()
    stats = json.loads(before)["observation.environment_state"]
    mean, std = np.array(stats["mean"]), np.array(stats["std"])
    ckpt = train(tiny_dataset, "act", 1, tmp_path / "act_env", "cpu", batch_size=2, num_workers=0, inputs="state")
    assert stats_file.read_bytes() == before
    pol = load_policy(str(ckpt), "cpu")
    assert str(pol.cfg.normalization_mapping["ENV"]).endswith("MEAN_STD")

    def normalised_env(env_state):
        batch = {"observation.state": torch.zeros(1, 7),
                 "observation.environment_state": torch.tensor(env_state, dtype=torch.float32)[None],
                 "task": ["x"]}
        return pol.pre(batch)["observation.environment_state"][0].numpy()

    wide = std >= MIN_STATE_STD
    assert wide.any() and (~wide).any()
    at_mean = normalised_env(mean)
    assert np.allclose(at_mean, 0.0, atol=1e-3)
    one_std = normalised_env(mean + np.maximum(std, MIN_STATE_STD))
    assert np.allclose(one_std, 1.0, atol=1e-3)
    # a 0.1 mm wobble of a near-constant feature stays a small input, not an episode fingerprint
    assert np.all(np.abs(normalised_env(mean + 1e-4)[~wide]) <= 1e-4 / MIN_STATE_STD + 1e-3)


@pytest.mark.slow
@pytest.mark.timeout(1500)  # 270 s in a quiet CI run; demos now run to the time limit
def test_briefly_trained_state_policy_grasps_the_randomised_tube(tmp_path):
    """The learning path end to end, at CI size: 10 scripted demonstrations, 600 ACT steps on
    joint state + object poses, 10 unseen resets (rack offsets of up to 3 cm). The policy has to
    read the tube's position to close on it; with the environment state left unnormalised (as
    LeRobot's defaults do) this run grasped 2 of 10, with it 10 of 10."""
    data = tmp_path / "tube10"
    collect_demos("tube_pickup", 10, data, repo_id="protoact/tube10", seed=7, image_size=32, progress=False)
    ckpt = train(data, "act", 600, tmp_path / "ckpt", "cpu", batch_size=32, num_workers=0, inputs="state")
    policy = load_policy(str(ckpt), "cpu")
    res = evaluate(policy, "tube_pickup", 10, seed=0, progress=False, spec=policy.spec)
    row = res["table"]["tube_pickup"]
    assert row["error"] == 0, res["episodes"]
    assert row["success"] >= 7, row


def test_camera_policy_sees_no_object_poses_and_multitask_reads_the_instruction(tmp_path):
    """`--inputs cameras`: the two cameras and the joint state, nothing of the simulator's object
    poses. With `--instruction` (multi-task) the policy is conditioned on the MiniLM embedding of
    the instruction text, which the server computes from the `task` the client sends."""
    from protoact_sim.instruction import embed_instruction
    from protoact_sim.tasks import TASKS, WetLabEnv

    data = tmp_path / "two_tasks"
    collect_demos(["lid_open", "tube_pickup"], 1, data, repo_id="protoact/two_tasks", seed=5, image_size=32,
                  progress=False, augment=False)
    from lerobot.datasets.lerobot_dataset import LeRobotDataset
    from protoact_sim.train import derived_dataset

    cam = derived_dataset(data, tmp_path / "cam_only", "cameras")
    feats = LeRobotDataset("protoact/cam_only", root=cam).meta.features
    assert {k for k in feats if k.startswith("observation.")} == {
        "observation.images.front", "observation.images.wrist", "observation.state"}
    multi = load_policy(str(train(data, "act", 1, tmp_path / "multi", "cpu", batch_size=2, num_workers=0,
                                  inputs="cameras", instruction=True)), "cpu")
    assert "observation.environment_state" not in multi.spec and multi.spec["task"]["required"]
    stats = json.loads((tmp_path / "multi_cameras_instruction_dataset" / "meta" / "stats.json").read_text())
    emb = [embed_instruction(TASKS[t].instruction) for t in ("lid_open", "tube_pickup")]
    mean = np.array(stats["observation.environment_state"]["mean"])
    assert mean.shape == (384,) and np.allclose(mean, np.mean(emb, axis=0), atol=0.02)  # per-frame weighting
    assert np.linalg.norm(emb[0] - emb[1]) > 0.3 and np.isclose(np.linalg.norm(emb[0]), 1.0, atol=1e-4)
    env = WetLabEnv("lid_open", image_size=32)
    obs = env.reset(seed=0)
    env.close()
    send = {k: v for k, v in obs.items() if k in multi.spec}
    with ThreadServer(create_app(multi)) as srv:
        c = PolicyClient(srv.url)
        md = c.metadata()
        assert md["observation"]["observation.state"]["names"][0] == "j1"
        c.reset("lid_open")
        assert c.infer(send).shape == (multi.chunk_size, 7)
        r = httpx_post_without_task(srv.url, {k: v for k, v in send.items() if k != "task"})
        assert r.status_code == 422 and "task" in r.json()["detail"]


def httpx_post_without_task(url, obs):
    import httpx
    from protoact_sim import wire

    return httpx.post(url + "/infer", content=wire.pack(obs), headers={"content-type": wire.MSGPACK})
