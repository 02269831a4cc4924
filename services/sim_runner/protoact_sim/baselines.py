"""Non-expert baseline policies: what a task's success check must reject.

Each has the policy interface the runner drives (`reset(task)`, `infer(obs)` -> action chunk).
If any of them succeeds more than rarely, the check can be passed without doing the task:
- `DoNothing` holds the arm where it starts, gripper open;
- `UniformRandom` asks for a uniformly random joint target and gripper command at every step;
- `RandomWalk` drifts the target by Gaussian steps (a jittering, wandering arm);
- `GripperNeverCloses` is the scripted expert with its gripper kept open (pushes, never grasps);
- `OffsetExpert` is the scripted expert planning from object poses shifted by a fixed offset
  (it reaches where the object is not)."""

from __future__ import annotations

import numpy as np

from .expert import ScriptedPolicy
from .scene import load_model
from .tasks import ENV_STATE_NAMES, TASKS

# the environment-state fields that say where an object to be grasped is (not where it goes)
OBJECT_POSITION_FIELDS = ("tube", "dish", "hinge")


class DoNothing:
    name = "do_nothing"

    def reset(self, task=None):
        self._hold = None

    def infer(self, obs):
        if self._hold is None:
            self._hold = np.concatenate([np.asarray(obs["observation.state"], np.float32)[:6], [0.0]])
        return self._hold[None].astype(np.float32)


class UniformRandom:
    name = "uniform_random"

    def __init__(self, seed: int = 0, model=None):
        m = model if model is not None else load_model()
        self.lo, self.hi = m.actuator_ctrlrange[:6, 0].copy(), m.actuator_ctrlrange[:6, 1].copy()
        self.seed = seed
        self.episode = 0

    def reset(self, task=None):
        self.rng = np.random.default_rng([self.seed, self.episode, list(TASKS).index(task) if task else 0])
        self.episode += 1

    def infer(self, obs):
        q = self.rng.uniform(self.lo, self.hi)
        return np.concatenate([q, [self.rng.uniform(0.0, 1.0)]])[None].astype(np.float32)


class RandomWalk(UniformRandom):
    name = "random_walk"

    def __init__(self, seed: int = 0, step_rad: float = 0.08, model=None):
        super().__init__(seed, model)
        self.step_rad = step_rad

    def reset(self, task=None):
        super().reset(task)
        self._target = None

    def infer(self, obs):
        if self._target is None:
            self._target = np.concatenate([np.asarray(obs["observation.state"], float)[:6], [0.0]])
        self._target[:6] = np.clip(self._target[:6] + self.rng.normal(0.0, self.step_rad, 6), self.lo, self.hi)
        self._target[6] = np.clip(self._target[6] + self.rng.normal(0.0, 0.2), 0.0, 1.0)
        return self._target[None].astype(np.float32)


class GripperNeverCloses(ScriptedPolicy):
    name = "gripper_never_closes"

    def infer(self, obs):
        chunk = super().infer(obs).copy()
        chunk[:, 6] = 0.0
        return chunk


class OffsetExpert(ScriptedPolicy):
    """The expert, told that every graspable object is `offset` (m) away from where it is."""

    def __init__(self, offset, **kw):
        super().__init__(**kw)
        self.offset = np.asarray(offset, float)
        self.name = "offset_expert_" + "_".join(
            f"{axis}{v * 100:+.0f}cm" for axis, v in zip("xyz", self.offset, strict=True) if v)

    def infer(self, obs):
        if self._actions is None:
            env_state = np.array(obs["observation.environment_state"], dtype=np.float32)
            for field in OBJECT_POSITION_FIELDS:
                i = ENV_STATE_NAMES.index(f"{field}_x")
                env_state[i:i + 3] += self.offset
            obs = {**obs, "observation.environment_state": env_state}
        return super().infer(obs)


# far enough that the gripper closes beside or above the object (the pads are 24 x 40 mm; the
# tube is 17 mm wide with its cap 60 mm up, the dish 60 mm across, the handle bar 14 mm thick)
DEFAULT_OFFSETS = ((0.04, 0.0, 0.0), (-0.04, 0.0, 0.0), (0.0, 0.0, 0.06))
# An offset is a miss only across the way the hand meets the object. The tube and the dish are
# taken from above, so +-x and +z miss them. On the closed lid (lid_open) the hand meets the handle
# bar moving along +x with the bar between its pads: aiming 4 cm beyond the bar only takes it deeper
# between the pads, which is still a grasp, so lid_open aims short, high and low instead. With the
# lid open (lid_close) the approach is rotated with the lid: aiming 4 cm low there still grasped the
# bar in 100 of 100 resets (not a miss), while +-x and 6 cm high miss it, so lid_close keeps those.
TASK_OFFSETS = {
    "lid_open": ((-0.04, 0.0, 0.0), (0.0, 0.0, 0.06), (0.0, 0.0, -0.04)),
}


def offsets_for(task: str | None):
    return TASK_OFFSETS.get(task or "", DEFAULT_OFFSETS)


def baseline_policies(seed: int = 0, offsets=None, model=None, task: str | None = None) -> list:
    """The baselines for one task (its offsets: `offsets_for(task)`), or with the offsets given."""
    m = model if model is not None else load_model()
    offsets = offsets if offsets is not None else offsets_for(task)
    return [DoNothing(), UniformRandom(seed, model=m), RandomWalk(seed, model=m),
            GripperNeverCloses(model=m), *(OffsetExpert(o, model=m) for o in offsets)]
