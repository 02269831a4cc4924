"""The five tasks as Gymnasium environments, registered the way gym-aloha registers its own:

    import gymnasium as gym
    import protoact_sim  # registers protoact_sim/TubePickup-v0 ... (or gym.make("protoact_sim:protoact_sim/..."))
    env = gym.make("protoact_sim/LidOpen-v0", obs_type="pixels_agent_pos")

Observations (`obs_type`): "pixels_agent_pos" (default; `{"pixels": {"front", "wrist"}, "agent_pos"}`,
what LeRobot's gym processing reads), "pixels" (cameras only), or "state" (`agent_pos` plus
`environment_state`, the object poses). Actions: 6 joint targets + gripper command, as in the
simulator (`Box(7)`). An episode is truncated at the task's time limit; then the settling window
is run and `info["is_success"]` says whether the task held (reward 1.0 on that last step,
0 otherwise). No step before the end is called a success, as in the evaluation runner."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .scene import CAMERAS
from .spec import ENV_KEY, STATE_KEY, image_key
from .tasks import ENV_STATE_NAMES, FPS, STATE_NAMES, TASKS, WetLabEnv

OBS_TYPES = ("pixels_agent_pos", "pixels", "state")


def env_id(task: str) -> str:
    return "protoact_sim/" + "".join(w.capitalize() for w in task.split("_")) + "-v0"


class WetLabGymEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": FPS}  # noqa: RUF012 (gymnasium's own convention)

    def __init__(self, task: str = "tube_pickup", obs_type: str = "pixels_agent_pos", image_size: int = 96,
                 render_mode: str | None = "rgb_array"):
        if obs_type not in OBS_TYPES:
            raise ValueError(f"obs_type must be one of {', '.join(OBS_TYPES)}, not {obs_type!r}")
        self.task = task
        self.obs_type = obs_type
        self.render_mode = render_mode
        self._sim = WetLabEnv(task, image_size=image_size, render=obs_type != "state")
        lo = np.concatenate([self._sim.lo, [0.0]]).astype(np.float32)
        hi = np.concatenate([self._sim.hi, [1.0]]).astype(np.float32)
        self.action_space = spaces.Box(lo, hi, dtype=np.float32)
        agent = spaces.Box(-np.inf, np.inf, (len(STATE_NAMES),), np.float32)
        pixels = spaces.Dict({c: spaces.Box(0, 255, (image_size, image_size, 3), np.uint8) for c in CAMERAS})
        if obs_type == "pixels_agent_pos":
            self.observation_space = spaces.Dict({"pixels": pixels, "agent_pos": agent})
        elif obs_type == "pixels":
            self.observation_space = spaces.Dict({"pixels": pixels})
        else:
            self.observation_space = spaces.Dict({
                "agent_pos": agent,
                "environment_state": spaces.Box(-np.inf, np.inf, (len(ENV_STATE_NAMES),), np.float32)})
        self.task_description = TASKS[task].instruction

    def _convert(self, obs: dict) -> dict:
        out = {}
        if self.obs_type != "state":
            out["pixels"] = {c: obs[image_key(c)] for c in CAMERAS}
        if self.obs_type != "pixels":
            out["agent_pos"] = obs[STATE_KEY]
        if self.obs_type == "state":
            out["environment_state"] = obs[ENV_KEY]
        return out

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(0, 2**31 - 1))
        obs = self._sim.reset(seed=seed)
        return self._convert(obs), {"is_success": False, "task": self.task_description}

    def step(self, action):
        from .runner import settle

        obs = self._sim.step(action)
        truncated = self._sim.timed_out()
        info = {"is_success": False}
        reward = 0.0
        if truncated:
            info["is_success"] = settle(self._sim)
            reward = float(info["is_success"])
            obs = self._sim.observation()
        return self._convert(obs), reward, False, truncated, info

    def render(self):
        return np.concatenate([self._sim.render(c) for c in CAMERAS], axis=1)

    def close(self):
        self._sim.close()


def register_envs() -> None:
    for name, task in TASKS.items():
        eid = env_id(name)
        if eid not in gym.registry:
            gym.register(id=eid, entry_point="protoact_sim.gym_env:WetLabGymEnv",
                         max_episode_steps=task.max_steps, nondeterministic=False,
                         kwargs={"task": name, "obs_type": "pixels_agent_pos"})
