"""Simulator client: steps the scene, sends observations to a policy (over HTTP or in-process),
applies the returned action chunks, checks each task's success predicate, and tabulates.

An episode that errors (server down, malformed reply, NaN actions) is recorded as an error,
neither failure nor success, and the evaluation goes on."""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .errors import SimError
from .scene import CAMERAS
from .spec import image_key
from .tasks import TASKS, WetLabEnv, resolve_tasks

log = logging.getLogger(__name__)


@dataclass
class EpisodeResult:
    task: str
    seed: int
    status: str  # success | failure | error
    steps: int
    error: str | None = None
    frames: list = field(default_factory=list, repr=False)


def episode_seed(base: int, task: str, i: int) -> int:
    return int(base) * 100_003 + list(TASKS).index(task) * 10_007 + i


def _needed_keys(spec: dict | None) -> set[str] | None:
    if spec is None:
        return None
    return set(spec)


def policy_done(policy) -> bool:
    """A policy signals that it has finished by a true `done` attribute after `infer` (the
    scripted expert when its plan is played out; the client when the server's reply says so)."""
    return bool(getattr(policy, "done", False))


def settle(env: WetLabEnv, on_step: Callable[[dict], None] | None = None) -> bool:
    """The end of an episode: the arm holds still for the task's settling time and the success
    predicate must hold at every step of it (a transient success, or one the arm is still
    propping up, does not count)."""
    ok = env.success()
    for _ in range(env.task.settle_steps):
        obs = env.hold_step()
        if on_step is not None:
            on_step(obs)
        ok = ok and env.success()
    return ok


def run_episode(env: WetLabEnv, policy, task: str, seed: int, keys: set[str] | None = None,
                record: bool = False, max_steps: int | None = None) -> EpisodeResult:
    """Runs the policy until the task's time limit or until it signals done, then judges the
    settling window. Success is never counted at the first step the predicate holds."""
    env.set_task(task)
    steps = 0
    frames = []
    try:
        obs = env.reset(seed=seed)
        policy.reset(task)
        limit = max_steps or env.task.max_steps
        if record:
            frames.append(_frame(env, obs))
        done = False
        while steps < limit and not done:
            send = obs if keys is None else {k: v for k, v in obs.items() if k in keys}
            chunk = np.asarray(policy.infer(send))
            if chunk.ndim != 2 or chunk.shape[0] == 0:
                raise SimError(f"policy returned an action chunk of shape {list(chunk.shape)}")
            done = policy_done(policy)
            for a in chunk:
                obs = env.step(a)
                steps += 1
                if record:
                    frames.append(_frame(env, obs))
                if steps >= limit:
                    break
        ok = settle(env, (lambda o: frames.append(_frame(env, o))) if record else None)
        return EpisodeResult(task, seed, "success" if ok else "failure", steps, frames=frames)
    except SimError as exc:
        return EpisodeResult(task, seed, "error", steps, error=f"{type(exc).__name__}: {exc}", frames=frames)
    except Exception as exc:
        log.exception("episode error")
        return EpisodeResult(task, seed, "error", steps, error=f"{type(exc).__name__}: {exc}", frames=frames)


def _frame(env: WetLabEnv, obs: dict) -> np.ndarray:
    imgs = [obs.get(image_key(c)) for c in CAMERAS]
    imgs = [i if i is not None else env.render(c) for i, c in zip(imgs, CAMERAS, strict=True)]
    return np.concatenate(imgs, axis=1)


def write_video(frames: list, path_stem: Path, fps: int = 20) -> Path:
    import imageio.v2 as imageio

    path_stem.parent.mkdir(parents=True, exist_ok=True)
    try:
        import imageio_ffmpeg  # noqa: F401

        p = path_stem.with_suffix(".mp4")
        imageio.mimsave(p, frames, fps=fps, macro_block_size=16)
        return p
    except Exception:
        p = path_stem.with_suffix(".gif")
        imageio.mimsave(p, frames, duration=1.0 / fps, loop=0)
        return p


def empty_row() -> dict:
    return {"success": 0, "failure": 0, "error": 0, "episodes": 0, "success_rate": 0.0}


def evaluate(policy, tasks="all", episodes: int = 10, seed: int = 0, out: Path | None = None,
             videos_per_task: int = 1, progress: bool = True, image_size: int = 96,
             on_progress: Callable[[int, int, dict], None] | None = None, spec: dict | None = None) -> dict:
    """`policy` has reset(task) and infer(obs) (a PolicyClient or an in-process policy)."""
    names = resolve_tasks(tasks)
    keys = _needed_keys(spec)
    need_images = keys is None or any(k.startswith("observation.images.") for k in keys)
    env = WetLabEnv(names[0], image_size=image_size, render=need_images)
    table = {t: empty_row() for t in names}
    episodes_log = []
    total = len(names) * episodes
    done = 0
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=total, desc="eval", unit="ep")
    videos = []
    try:
        for t in names:
            for i in range(episodes):
                record = out is not None and i < videos_per_task
                res = run_episode(env, policy, t, episode_seed(seed, t, i), keys, record=record)
                row = table[t]
                row[res.status] += 1
                row["episodes"] += 1
                row["success_rate"] = row["success"] / row["episodes"]
                entry = {k: v for k, v in asdict(res).items() if k != "frames"}
                episodes_log.append(entry)
                if record and res.frames:
                    videos.append(str(write_video(res.frames, Path(out) / "videos" / f"{t}_ep{i}_{res.status}")))
                done += 1
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix_str(f"{t} {row['success']}/{row['episodes']}")
                if on_progress:
                    on_progress(done, total, table)
    finally:
        if bar is not None:
            bar.close()
        env.close()
    result = {"table": table, "episodes": episodes_log, "videos": videos}
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "results.json").write_text(json.dumps(result, indent=2))
        (out / "table.md").write_text(format_table(table))
    return result


def format_table(table: dict) -> str:
    lines = ["| task | success | failure | error | episodes | success rate |", "|---|---|---|---|---|---|"]
    for t, r in table.items():
        lines.append(f"| {t} | {r['success']} | {r['failure']} | {r['error']} | {r['episodes']} | "
                     f"{100 * r['success_rate']:.1f}% |")
    return "\n".join(lines) + "\n"
