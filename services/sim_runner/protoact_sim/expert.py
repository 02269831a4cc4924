"""Scripted experts: waypoint plans (approach, grasp, lift, move, release) in TCP space, turned
into joint targets with the damped-least-squares controller.

The expert sees only what a policy sees over the wire: `observation.state` and
`observation.environment_state` (object poses) plus the task name given at reset. It plans once
from the first observation of an episode and then hands out action chunks."""

from __future__ import annotations

import numpy as np

from .controller import R_DOWN, R_FORWARD, Ik, rot_y
from .errors import ObservationError
from .scene import load_model
from .tasks import DISH_HALF_HEIGHT, ENV_STATE_NAMES, FPS, get_task

IDX = {n: i for i, n in enumerate(ENV_STATE_NAMES)}
BAR_REL = np.array([-0.235, 0.0, 0.012])  # handle bar in the lid frame (hinge at origin)
OPEN, CLOSED, STRADDLE = 0.0, 1.0, 0.6
DISH_GRASP_DZ = -DISH_HALF_HEIGHT + 0.022  # TCP height above dish centre for a rim grasp


def _quat(m: np.ndarray) -> np.ndarray:
    import mujoco

    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, m.reshape(9))
    return q


def _mat(q: np.ndarray) -> np.ndarray:
    import mujoco

    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, q / np.linalg.norm(q))
    return m.reshape(3, 3)


def _slerp(q0, q1, s):
    d = float(np.dot(q0, q1))
    if d < 0:
        q1, d = -q1, -d
    if d > 0.9995:
        q = q0 + s * (q1 - q0)
        return q / np.linalg.norm(q)
    th = np.arccos(d)
    return (np.sin((1 - s) * th) * q0 + np.sin(s * th) * q1) / np.sin(th)


class Plan:
    """Keyframes (pos, rotation, grip, seconds) -> per-step TCP poses."""

    def __init__(self, pos, mat, grip):
        self.keys = [(np.asarray(pos, float), np.asarray(mat, float), float(grip), 0.0)]

    def to(self, pos=None, mat=None, grip=None, secs=1.0):
        p, m, g, _ = self.keys[-1]
        self.keys.append((p if pos is None else np.asarray(pos, float), m if mat is None else np.asarray(mat, float),
                          g if grip is None else float(grip), float(secs)))
        return self

    def steps(self, speed: float = 1.0):
        out = []
        for (p0, m0, g0, _), (p1, m1, g1, secs) in zip(self.keys, self.keys[1:], strict=False):
            n = max(1, round(secs / speed * FPS))
            q0, q1 = _quat(m0), _quat(m1)
            for i in range(1, n + 1):
                s = i / n
                e = s * s * (3 - 2 * s)  # smoothstep
                out.append((p0 + e * (p1 - p0), _mat(_slerp(q0, q1, e)), g0 + s * (g1 - g0)))
        return out


def _arc(plan: Plan, hinge, th0, th1, secs, grip):
    n = max(2, int(abs(th1 - th0) / 0.1))
    for th in np.linspace(th0, th1, n + 1)[1:]:
        plan.to(hinge + rot_y(th) @ BAR_REL, rot_y(th) @ R_FORWARD, grip, secs / n)


def plan_task(task: str, ik: Ik, q: np.ndarray, env_state: np.ndarray) -> Plan:
    s = env_state
    tube = s[IDX["tube_x"]:IDX["tube_z"] + 1]
    dish = s[IDX["dish_x"]:IDX["dish_z"] + 1]
    hinge = s[IDX["hinge_x"]:IDX["hinge_z"] + 1]
    goal = s[IDX["goal_x"]:IDX["goal_z"] + 1]
    lid = float(s[IDX["lid_angle"]])
    p0, m0 = ik.fk(q)
    plan = Plan(p0, m0, OPEN)
    if task == "tube_pickup":
        grasp = tube + np.array([0.0, 0.0, 0.04])
        plan.to(grasp + [0, 0, 0.14], R_DOWN, OPEN, 1.5).to(grasp, secs=1.0).to(grip=CLOSED, secs=0.6)
        plan.to(grasp + [0, 0, 0.15], secs=1.2).to(secs=0.8)
    elif task in ("lid_open", "lid_close"):
        th0 = lid if task == "lid_close" else 0.0
        th1 = 1.65 if task == "lid_open" else 0.0
        if task == "lid_close":
            th0 = max(lid, 0.3)
        bar0 = hinge + rot_y(th0) @ BAR_REL
        r0 = rot_y(th0) @ R_FORWARD
        approach = r0[:, 2]
        pre = bar0 - 0.09 * approach
        if task == "lid_close":  # go round the incubator's side wall: via a point in front of the lid
            plan.to(np.array([hinge[0] - 0.15, bar0[1], pre[2]]), r0, OPEN, 1.0)
            plan.to(pre, r0, OPEN, 0.8)
        else:
            plan.to(pre, r0, OPEN, 1.8)
        plan.to(bar0, secs=1.0).to(grip=CLOSED, secs=0.6)
        _arc(plan, hinge, th0, th1, 3.0, CLOSED)
        r1 = rot_y(th1) @ R_FORWARD
        bar1 = hinge + rot_y(th1) @ BAR_REL
        plan.to(grip=OPEN, secs=0.5).to(bar1 - 0.09 * r1[:, 2], secs=0.8).to(secs=0.6)
    elif task in ("dish_takeout", "dish_place"):
        lift = 0.04 if task == "dish_takeout" else 0.05
        g = dish + [0, 0, DISH_GRASP_DZ]
        plan.to(g + [0, 0, 0.05 if task == 'dish_takeout' else 0.10], R_DOWN, OPEN, 1.8).to(g, secs=1.0).to(grip=CLOSED, secs=0.6)
        plan.to(g + [0, 0, lift], secs=0.7)
        target = np.array([goal[0], goal[1], goal[2] + DISH_GRASP_DZ])
        plan.to(target + [0, 0, lift], secs=2.2).to(target + [0, 0, 0.002], secs=0.9).to(grip=OPEN, secs=0.5)
        if task == "dish_takeout":
            plan.to(target + [0, 0, 0.12], secs=0.8).to(secs=0.5)
        else:
            plan.to(target + [0, 0, 0.05], secs=0.6).to(np.array([0.36, target[1], 0.20]), secs=1.2).to(secs=0.5)
    else:
        get_task(task)  # raises UnknownTaskError
    return plan


class ScriptedPolicy:
    """The scripted expert as a chunking policy (same interface as the learned ones)."""

    policy_type = "scripted"

    def __init__(self, chunk_size: int = 10, speed: float = 1.0, model=None):
        self.ik = Ik(model if model is not None else load_model())
        self.chunk_size = chunk_size
        self.speed = speed
        self.task: str | None = None
        self._actions: np.ndarray | None = None
        self._t = 0

    def reset(self, task: str | None = None, speed: float | None = None) -> None:
        if task is not None:
            get_task(task)
        self.task = task
        if speed is not None:
            self.speed = speed
        self._actions = None
        self._t = 0

    def _plan(self, obs: dict) -> None:
        if self.task is None:
            raise ObservationError("the scripted policy needs the task: call reset(task=...) first")
        if "observation.environment_state" not in obs:
            raise ObservationError("the scripted policy needs observation.environment_state")
        q = np.asarray(obs["observation.state"], float)[:6]
        plan = plan_task(self.task, self.ik, q, np.asarray(obs["observation.environment_state"], float))
        acts, qi = [], q.copy()
        for pos, mat, grip in plan.steps(self.speed):
            qi, _ = self.ik.solve(qi, pos, mat, iters=15)
            acts.append(np.concatenate([qi, [grip]]))
        self._actions = np.asarray(acts, dtype=np.float32)

    def infer(self, obs: dict) -> np.ndarray:
        if self._actions is None:
            self._plan(obs)
        n = max(1, min(self.chunk_size, len(self._actions) - self._t))
        idx = np.minimum(np.arange(self._t, self._t + n), len(self._actions) - 1)
        self._t += n
        return self._actions[idx]

    @property
    def done(self) -> bool:
        """True once the chunk just returned ends the plan."""
        return self._actions is not None and self._t >= len(self._actions)

    @property
    def plan_length(self) -> int:
        return 0 if self._actions is None else len(self._actions)
