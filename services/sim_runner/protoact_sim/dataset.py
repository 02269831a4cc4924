"""Scripted demonstrations recorded as a LeRobot dataset (LeRobotDataset.create of 0.4.4).

Two cameras (front, wrist) stored as PNG frames, joint state, environment state (object poses),
action and the task's language instruction. Augmentation: lighting and execution speed.
Success filtering: an episode that fails its task is not written (augmented or not)."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .expert import ScriptedPolicy
from .scene import CAMERAS
from .spec import ENV_KEY, STATE_KEY, image_key
from .tasks import ACTION_NAMES, ENV_STATE_NAMES, FPS, STATE_NAMES, TASKS, WetLabEnv, resolve_tasks

ROBOT_TYPE = "protoact_lab_arm"


def features(image_size: int, cameras: bool = True) -> dict:
    f = {
        STATE_KEY: {"dtype": "float32", "shape": (len(STATE_NAMES),), "names": STATE_NAMES},
        ENV_KEY: {"dtype": "float32", "shape": (len(ENV_STATE_NAMES),), "names": ENV_STATE_NAMES},
        "action": {"dtype": "float32", "shape": (len(ACTION_NAMES),), "names": ACTION_NAMES},
    }
    for cam in CAMERAS if cameras else ():
        f[image_key(cam)] = {"dtype": "image", "shape": (image_size, image_size, 3),
                             "names": ["height", "width", "channel"]}
    return f


@dataclass
class DemoReport:
    kept: dict = field(default_factory=dict)
    dropped_augmented: dict = field(default_factory=dict)
    dropped_plain: dict = field(default_factory=dict)
    frames: int = 0


def record_expert_episode(env: WetLabEnv, expert: ScriptedPolicy, task: str, seed: int,
                          augment: bool, speed: float):
    """Runs the expert once, to the task's time limit (after its plan it holds still, which is
    what a learned policy must also do until the episode ends); returns (success judged over the
    settling window, frames as dicts for add_frame)."""
    from .runner import settle

    env.set_task(task)
    obs = env.reset(seed=seed, augment=augment)
    expert.reset(task, speed=speed)
    frames = []
    while not env.timed_out():
        for a in expert.infer(obs):
            frames.append({**{k: v for k, v in obs.items() if k != "task"},
                           "action": np.asarray(a, np.float32), "task": env.task.instruction})
            obs = env.step(a)
            if env.timed_out():
                break
    return settle(env), frames


def collect_demos(tasks, episodes: int, out: Path | str, repo_id: str = "protoact/sim_demos", seed: int = 0,
                  augment: bool = True, image_size: int = 96, progress: bool = True,
                  max_attempts_factor: int = 2, cameras: bool = True) -> DemoReport:
    """Records `episodes` successful demonstrations per task (at most `max_attempts_factor` times as
    many attempts); odd attempts are augmented (lighting, execution speed 0.8-1.25x)."""
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    names = resolve_tasks(tasks)
    out = Path(out)
    ds = LeRobotDataset.create(repo_id=repo_id, fps=FPS, features=features(image_size, cameras), root=out,
                               robot_type=ROBOT_TYPE, use_videos=False, image_writer_threads=2 if cameras else 0)
    env = WetLabEnv(names[0], image_size=image_size, render=cameras)
    expert = ScriptedPolicy(model=env.model)
    report = DemoReport()
    rng = np.random.default_rng(seed)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(desc="demos", unit="attempt")
    try:
        for t in names:
            report.kept[t] = report.dropped_augmented[t] = report.dropped_plain[t] = 0
            i = 0
            while report.kept[t] < episodes and i < max_attempts_factor * episodes:
                aug = augment and i % 2 == 1
                speed = float(rng.uniform(0.8, 1.25)) if aug else 1.0
                ep_seed = seed * 100_003 + list(TASKS).index(t) * 10_007 + 5_000 + i
                ok, frames = record_expert_episode(env, expert, t, ep_seed, aug, speed)
                if not ok:
                    key = "dropped_augmented" if aug else "dropped_plain"
                    getattr(report, key)[t] += 1
                else:
                    for fr in frames:
                        ds.add_frame(fr)
                    ds.save_episode()
                    report.kept[t] += 1
                    report.frames += len(frames)
                    if bar is not None:
                        bar.set_postfix_str(f"{t} kept {report.kept[t]}")
                i += 1
                if bar is not None:
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
        env.close()
        ds.finalize()
    return report
