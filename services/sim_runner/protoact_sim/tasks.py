"""The five wet-lab tasks and the environment that runs them.

Each task has a randomised reset (object poses within ranges, lighting, arm start), a language
instruction, a success predicate computed from simulator state only, and a time limit.

Action (7 floats): six arm joint position targets (rad) and a gripper command in [0, 1]
(0 open, 1 closed). State (7 floats): six arm joint positions and the gripper closure in [0, 1].
`observation.environment_state` (16 floats) carries object poses (see ENV_STATE_NAMES).

Integrity (what keeps a task from being solved by flailing):
- the arm obeys joint velocity and acceleration limits and the gripper a closing-speed limit
  (`JointLimiter`): a requested target is approached no faster than a real arm could;
- success is judged at the end of the episode (time limit or the policy's done signal), over a
  settling window (`Task.settle_s`, 0.5 s) in which the arm holds still: the predicate must hold
  at every step of it;
- each task's predicate also needs the gripper to have acted on the object: the lid tasks need
  the handle pinched between both pads while the lid was carried past the threshold, the dish
  tasks need the dish carried (lifted between both pads), the tube must be held at the end."""


from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from .controller import R_DOWN, Ik
from .errors import ActionError, UnknownTaskError
from .scene import ARM_JOINTS, CAMERAS, FINGER_JOINTS, FINGER_MAX, ensure_gl, load_model

FPS = 20
CONTROL_DT = 1.0 / FPS
STATE_NAMES = [*ARM_JOINTS, "gripper"]
ACTION_NAMES = [*(f"{j}_target" for j in ARM_JOINTS), "gripper_cmd"]
ENV_STATE_NAMES = [
    "tube_x", "tube_y", "tube_z", "dish_x", "dish_y", "dish_z", "lid_angle",
    "hinge_x", "hinge_y", "hinge_z", "goal_x", "goal_y", "goal_z", "rack_x", "rack_y", "rack_z",
]

LID_OPEN_LIMIT = 1.745
LID_OPEN_THRESHOLD = 1.31   # 75 degrees
LID_CLOSED_THRESHOLD = 0.05  # 3 degrees
DOOR_OPEN = 0.285           # the incubator door's slide at its open stop (m)
DOOR_OPEN_THRESHOLD = 0.27  # open enough: the opening is clear of the door
DOOR_CLOSED_THRESHOLD = 0.005
AT_REST_SPEED = 0.05        # rad/s or m/s
DISH_HALF_HEIGHT = 0.0075
TUBE_BOTTOM_OFFSET = 0.045  # tube body origin is 45 mm above the tube's bottom
RACK_TOP = 0.06


SETTLE_S = 0.5              # success must hold this long with the arm still, at the episode's end

# Joint limits of the arm's controller, in the range of a real 6-DOF arm's (a Franka's are
# 2.2-2.6 rad/s and 10-20 rad/s^2): shoulder/elbow joints, then the wrist joints.
JOINT_VEL_LIMIT = np.array([2.0, 2.0, 2.0, 3.0, 3.0, 3.0])      # rad/s
JOINT_ACC_LIMIT = np.array([15.0, 15.0, 15.0, 25.0, 25.0, 25.0])  # rad/s^2
GRIPPER_RATE_LIMIT = 4.0    # gripper command units (0 open .. 1 closed) per second: 0.25 s to close


@dataclass(frozen=True)
class Task:
    name: str
    instruction: str
    time_limit_s: float
    reset: Callable[[WetLabEnv, np.random.Generator], None]
    success: Callable[[WetLabEnv], bool]
    # called after every control step to record what the gripper did (env.progress)
    monitor: Callable[[WetLabEnv], None] | None = None
    settle_s: float = SETTLE_S

    @property
    def max_steps(self) -> int:
        return round(self.time_limit_s * FPS)

    @property
    def settle_steps(self) -> int:
        return max(1, round(self.settle_s * FPS))


class JointLimiter:
    """Turns requested joint targets into the targets a real arm's controller would command:
    velocity and acceleration limited per joint (the velocity never exceeds what still lets the
    joint stop at the target), and the gripper command rate limited."""

    def __init__(self, vel=JOINT_VEL_LIMIT, acc=JOINT_ACC_LIMIT, grip_rate=GRIPPER_RATE_LIMIT,
                 dt: float = CONTROL_DT):
        self.vel, self.acc, self.grip_rate, self.dt = np.asarray(vel), np.asarray(acc), grip_rate, dt
        self.q = np.zeros(len(self.vel))
        self.v = np.zeros(len(self.vel))
        self.grip = 0.0

    def reset(self, q, grip: float = 0.0) -> None:
        self.q = np.array(q, dtype=float)
        self.v = np.zeros_like(self.q)
        self.grip = float(grip)

    def step(self, q_target, grip_target: float) -> tuple[np.ndarray, float]:
        err = np.asarray(q_target, float) - self.q
        reachable = np.minimum(np.abs(err) / self.dt, self.vel)
        stoppable = np.sqrt(2.0 * self.acc * np.abs(err))
        v_want = np.sign(err) * np.minimum(reachable, stoppable)
        dv = np.clip(v_want - self.v, -self.acc * self.dt, self.acc * self.dt)
        self.v = self.v + dv
        self.q = self.q + self.v * self.dt
        dg = np.clip(grip_target - self.grip, -self.grip_rate * self.dt, self.grip_rate * self.dt)
        self.grip = float(self.grip + dg)
        return self.q.copy(), self.grip


# ----------------------------------------------------------------------------- resets

def _place_dish_on_shelf(env: WetLabEnv, rng) -> np.ndarray:
    inc = env.data.body("incubator").xpos.copy() if env._forwarded else env.nominal["incubator"]
    xy = inc[:2] + np.array([rng.uniform(-0.04, 0.0), rng.uniform(-0.04, 0.04)])
    return np.array([xy[0], xy[1], 0.09 + DISH_HALF_HEIGHT + 0.0005])


def _bench_dish_spot(rng) -> np.ndarray:
    return np.array([rng.uniform(0.30, 0.36), rng.uniform(-0.03, 0.07), DISH_HALF_HEIGHT + 0.0005])


def _common_reset(env: WetLabEnv, rng, *, lid: float = 0.0, dish: np.ndarray | None = None) -> None:
    env.set_body_offset("tube_rack", [rng.uniform(-0.03, 0.03), rng.uniform(-0.02, 0.02), 0.0])
    env.set_body_offset("centrifuge", [rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02), 0.0])
    rack = env.model.body("tube_rack").pos
    env.set_free("tube", [rack[0], rack[1], 0.05])
    env.set_joint("lid_hinge", lid)
    env.set_joint("door_slide", DOOR_OPEN)
    env.set_free("dish", dish if dish is not None else _place_dish_on_shelf(env, rng),
                 yaw=rng.uniform(-np.pi, np.pi))


def _reset_tube(env, rng):
    _common_reset(env, rng)
    env.goal = env.model.body("tube_rack").pos + np.array([0.0, 0.0, 0.20])


def _reset_lid_open(env, rng):
    _common_reset(env, rng, lid=0.0)
    env.goal = np.zeros(3)


def _reset_lid_close(env, rng):
    _common_reset(env, rng, lid=LID_OPEN_LIMIT)
    env.goal = np.zeros(3)


def _reset_dish_takeout(env, rng):
    _common_reset(env, rng, dish=_place_dish_on_shelf(env, rng))
    env.goal = _bench_dish_spot(rng)


def _reset_dish_place(env, rng):
    _common_reset(env, rng, dish=_bench_dish_spot(rng))
    g = _place_dish_on_shelf(env, rng)
    env.goal = g


# ----------------------------------------------------------------------------- predicates

PADS = {"pad_left", "pad_right"}
LID_CARRIED_OPEN = 1.05     # 60 degrees: the pinched handle must have carried the lid at least this far up
LID_CARRIED_CLOSED = 0.35   # 20 degrees: ... or down to within this of closed


def _tube_held(env) -> bool:
    tube_bottom = env.data.body("tube").xpos[2] - TUBE_BOTTOM_OFFSET
    if tube_bottom < RACK_TOP + 0.04:
        return False
    touching = env.contacts_of("tube")
    held = touching >= PADS
    return held and not (touching - PADS - {"finger_left", "finger_right"})


def _watch_lid(env) -> None:
    """Records the hinge angles reached while the handle was pinched between both pads."""
    if env.geom_contacts("lid_handle") >= PADS:
        angle = env.joint_q("lid_hinge")
        env.progress["pinched_max"] = max(env.progress.get("pinched_max", -np.inf), angle)
        env.progress["pinched_min"] = min(env.progress.get("pinched_min", np.inf), angle)


def _lid_at_rest(env) -> bool:
    return abs(env.joint_v("lid_hinge")) < AT_REST_SPEED


def _lid_open(env) -> bool:
    carried = env.progress.get("pinched_max", -np.inf) >= LID_CARRIED_OPEN
    return carried and env.joint_q("lid_hinge") > LID_OPEN_THRESHOLD and _lid_at_rest(env)


def _lid_closed(env) -> bool:
    carried = env.progress.get("pinched_min", np.inf) <= LID_CARRIED_CLOSED
    return carried and env.joint_q("lid_hinge") < LID_CLOSED_THRESHOLD and _lid_at_rest(env)


def _watch_dish(env) -> None:
    """Records whether the dish was ever carried: held between both pads, touching nothing else."""
    touching = env.contacts_of("dish")
    if touching >= PADS and not (touching - env.gripper_geoms):
        env.progress["carried"] = True


def _dish_at_rest_free(env) -> bool:
    v = np.linalg.norm(env.data.joint("dish").qvel[:3])
    return (env.progress.get("carried", False) and v < AT_REST_SPEED
            and not (env.contacts_of("dish") & env.gripper_geoms))


def _dish_on_bench(env) -> bool:
    p = env.data.body("dish").xpos
    inc_front = env.data.body("incubator").xpos[0] - 0.12
    return (p[2] < DISH_HALF_HEIGHT + 0.004 and p[0] < inc_front - 0.03 and "bench_top" in env.contacts_of("dish")
            and _dish_at_rest_free(env))


def _dish_in_incubator(env) -> bool:
    p = env.data.body("dish").xpos
    inc = env.data.body("incubator").xpos
    inside = (inc[0] - 0.11 < p[0] < inc[0] + 0.11) and (inc[1] - 0.12 < p[1] < inc[1] + 0.12)
    on_shelf = abs(p[2] - (0.09 + DISH_HALF_HEIGHT)) < 0.004 and "incubator_shelf" in env.contacts_of("dish")
    return inside and on_shelf and _dish_at_rest_free(env)


TASKS: dict[str, Task] = {
    t.name: t
    for t in [
        Task("tube_pickup", "Pick up the 15 mL tube from the rack and hold it above the rack.", 8.0,
             _reset_tube, _tube_held),
        Task("lid_open", "Open the centrifuge lid.", 10.0, _reset_lid_open, _lid_open, _watch_lid),
        Task("lid_close", "Close the centrifuge lid.", 10.0, _reset_lid_close, _lid_closed, _watch_lid),
        Task("dish_takeout", "Take the petri dish out of the incubator and put it on the bench.", 12.0,
             _reset_dish_takeout, _dish_on_bench, _watch_dish),
        Task("dish_place", "Put the petri dish from the bench onto the incubator shelf.", 12.0,
             _reset_dish_place, _dish_in_incubator, _watch_dish),
    ]
}


def get_task(name: str) -> Task:
    try:
        return TASKS[name]
    except KeyError:
        raise UnknownTaskError(f"unknown task {name!r}; known tasks: {', '.join(TASKS)}") from None


def task_for(name_or_instruction: str) -> str:
    """A task name from its name or its exact instruction text (what openpi-style clients send
    as the prompt)."""
    if name_or_instruction in TASKS:
        return name_or_instruction
    for t in TASKS.values():
        if name_or_instruction.strip() == t.instruction:
            return t.name
    return get_task(name_or_instruction).name  # raises UnknownTaskError


def resolve_tasks(spec) -> list[str]:
    if spec in (None, "all", ["all"]):
        return list(TASKS)
    names = [spec] if isinstance(spec, str) else list(spec)
    names = [n.strip() for name in names for n in name.split(",") if n.strip()]
    for n in names:
        get_task(n)
    return names


# ----------------------------------------------------------------------------- environment

HOME_TCP = np.array([0.30, 0.0, 0.30])


class WetLabEnv:
    """One scene, one task at a time. `render=False` skips the cameras (fast expert runs)."""

    def __init__(self, task: str = "tube_pickup", image_size: int = 96, render: bool = True, model=None):
        self.model = model if model is not None else load_model()
        self.data = mujoco.MjData(self.model)
        self.n_substeps = round(CONTROL_DT / self.model.opt.timestep)
        self.image_size = image_size
        self.render_enabled = render
        self._renderer = None
        self._forwarded = False
        self.nominal = {b: self.model.body(b).pos.copy() for b in ("tube_rack", "centrifuge", "incubator")}
        self._light0 = self.model.light_diffuse.copy()
        self._rgba0 = self.model.geom_rgba.copy()  # device status lights change colour
        self._lightdir0 = self.model.light_dir.copy()
        self._head0 = (self.model.vis.headlight.diffuse.copy(), self.model.vis.headlight.ambient.copy())
        self.arm_qadr = np.array([self.model.joint(j).qposadr[0] for j in ARM_JOINTS])
        self.finger_qadr = np.array([self.model.joint(j).qposadr[0] for j in FINGER_JOINTS])
        self.gripper_geoms = {"pad_left", "pad_right"} | {
            self.model.geom(i).name or f"g{i}" for i in range(self.model.ngeom)
            if self.model.body(self.model.geom_bodyid[i]).name in ("finger_left", "finger_right", "hand")}
        self.lo = self.model.actuator_ctrlrange[:6, 0].copy()
        self.hi = self.model.actuator_ctrlrange[:6, 1].copy()
        self.ik = Ik(self.model)
        self.home_q = self._home_q()
        self.goal = np.zeros(3)
        self.t = 0
        self.progress: dict = {}
        self.limiter = JointLimiter()
        self._geom_names = [self.model.geom(i).name or f"g{i}" for i in range(self.model.ngeom)]
        self.set_task(task)

    # -- setup helpers
    def set_task(self, name: str) -> None:
        self.task = get_task(name)

    def begin_task(self, name: str) -> None:
        """Starts `name` from the scene as it is (programs chain tasks in one scene)."""
        self.set_task(name)
        self.progress = {}
        self.t = 0

    def _home_q(self) -> np.ndarray:
        q, _ = self.ik.solve(np.array([0.0, -0.3, 2.0, 0.0, 1.4, 0.0]), HOME_TCP, R_DOWN, iters=200)
        return q

    def set_body_offset(self, body: str, offset) -> None:
        self.model.body(body).pos[:] = self.nominal[body] + np.asarray(offset)

    def set_free(self, joint: str, pos, yaw: float = 0.0) -> None:
        adr = self.model.joint(joint).qposadr[0]
        self.data.qpos[adr:adr + 3] = pos
        self.data.qpos[adr + 3:adr + 7] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
        dadr = self.model.joint(joint).dofadr[0]
        self.data.qvel[dadr:dadr + 6] = 0.0

    def set_joint(self, joint: str, value: float) -> None:
        self.data.qpos[self.model.joint(joint).qposadr[0]] = value

    def joint_q(self, joint: str) -> float:
        return float(self.data.qpos[self.model.joint(joint).qposadr[0]])

    def joint_v(self, joint: str) -> float:
        return float(self.data.qvel[self.model.joint(joint).dofadr[0]])

    def _contact_pairs(self) -> np.ndarray:
        """(ncon, 2) geom ids of the active contacts."""
        return np.asarray(self.data.contact.geom[: self.data.ncon]).reshape(-1, 2)

    def contacts_of(self, body: str) -> set[str]:
        """Names of the geoms touching any geom of `body`."""
        pairs = self._contact_pairs()
        if not len(pairs):
            return set()
        bid = self.model.body(body).id
        bodies = self.model.geom_bodyid[pairs]
        others = np.concatenate([pairs[bodies[:, 0] == bid, 1], pairs[bodies[:, 1] == bid, 0]])
        return {self._geom_names[g] for g in others}

    def geom_contacts(self, geom: str) -> set[str]:
        """Names of the geoms touching the geom `geom`."""
        pairs = self._contact_pairs()
        if not len(pairs):
            return set()
        gid = self.model.geom(geom).id
        others = np.concatenate([pairs[pairs[:, 0] == gid, 1], pairs[pairs[:, 1] == gid, 0]])
        return {self._geom_names[g] for g in others}

    # -- episode
    def reset(self, seed: int | None = None, augment: bool = False) -> dict:
        rng = np.random.default_rng(seed)
        mujoco.mj_resetData(self.model, self.data)
        for b, p in self.nominal.items():
            self.model.body(b).pos[:] = p
        self.model.geom_rgba[:] = self._rgba0
        self._forwarded = False
        self.task.reset(self, rng)
        q0 = self.home_q + rng.uniform(-0.05, 0.05, size=6)
        self.data.qpos[self.arm_qadr] = q0
        self.data.ctrl[:6] = q0
        self.data.ctrl[6:8] = 0.0
        self.limiter.reset(q0, 0.0)
        self.progress = {}
        self._randomise_lighting(rng, augment)
        mujoco.mj_forward(self.model, self.data)
        self._forwarded = True
        for _ in range(4):  # let objects settle under the held arm
            mujoco.mj_step(self.model, self.data, nstep=self.n_substeps)
        self.t = 0
        return self.observation()

    def _randomise_lighting(self, rng, augment: bool) -> None:
        lo, hi = (0.25, 1.3) if augment else (0.6, 1.0)
        self.model.light_diffuse[:] = self._light0 * rng.uniform(lo, hi)
        if augment:
            self.model.light_diffuse[:] *= rng.uniform(0.8, 1.2, size=3)
        d = self._lightdir0 + rng.uniform(-0.3, 0.3, size=self._lightdir0.shape) * (2.0 if augment else 1.0)
        d[:, 2] = -np.abs(d[:, 2]) - 0.2
        self.model.light_dir[:] = d / np.linalg.norm(d, axis=1, keepdims=True)
        self.model.vis.headlight.diffuse[:] = self._head0[0] * rng.uniform(lo, hi)
        self.model.vis.headlight.ambient[:] = self._head0[1] * rng.uniform(lo, hi)

    def step(self, action) -> dict:
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (7,):
            raise ActionError(f"action must have 7 values, got shape {tuple(np.shape(action))}")
        if not np.all(np.isfinite(a)):
            raise ActionError("action contains NaN or infinite values")
        q, grip = self.limiter.step(np.clip(a[:6], self.lo, self.hi), float(np.clip(a[6], 0.0, 1.0)))
        self._apply(q, grip)
        return self.observation()

    def hold_step(self) -> dict:
        """One control step with the arm holding still (the settling window): the controller
        brakes within its acceleration limit and keeps the gripper command."""
        q, grip = self.limiter.step(self.limiter.q, self.limiter.grip)
        self._apply(q, grip)
        return self.observation()

    def _apply(self, q: np.ndarray, grip: float) -> None:
        self.data.ctrl[:6] = q
        self.data.ctrl[6:8] = grip * FINGER_MAX
        mujoco.mj_step(self.model, self.data, nstep=self.n_substeps)
        self.t += 1
        if self.task.monitor is not None:
            self.task.monitor(self)

    def success(self) -> bool:
        return bool(self.task.success(self))

    def timed_out(self) -> bool:
        return self.t >= self.task.max_steps

    def state(self) -> np.ndarray:
        q = self.data.qpos[self.arm_qadr]
        g = float(np.mean(self.data.qpos[self.finger_qadr])) / FINGER_MAX
        return np.concatenate([q, [g]]).astype(np.float32)

    def env_state(self) -> np.ndarray:
        d = self.data
        return np.concatenate([
            d.body("tube").xpos, d.body("dish").xpos, [self.joint_q("lid_hinge")],
            d.joint("lid_hinge").xanchor, self.goal, d.body("tube_rack").xpos,
        ]).astype(np.float32)

    def render(self, camera: str) -> np.ndarray:
        if self._renderer is None:
            ensure_gl()
            self._renderer = mujoco.Renderer(self.model, self.image_size, self.image_size)
        self._renderer.update_scene(self.data, camera=camera)
        return self._renderer.render().copy()

    def observation(self) -> dict:
        obs = {
            "observation.state": self.state(),
            "observation.environment_state": self.env_state(),
            "task": self.task.instruction,
        }
        if self.render_enabled:
            for cam in CAMERAS:
                obs[f"observation.images.{cam}"] = self.render(cam)
        return obs

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
