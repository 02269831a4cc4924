"""Execute a parsed ProtoAct action program in one continuous scene, step by step.

Every step is reported with a `mode`:
- physical: the arm does it in the scene (a chain of skills; each skill's outcome is read from
  simulator state, with the arm held still over a settling window, as in the task evaluations);
- symbolic: a state change with no motion, named so (a device's programmed settings);
- unsupported: the scene cannot host it, with the reason (no such instrument, no such container...).
A program's object that the scene does not have exactly (a 96-well plate, a T75 flask, a 50 mL
tube) is played by the scene's nearest object and reported as a `substitution`, never silently.
A step whose precondition does not hold in the scene (the dish is not in the incubator, the lid
is open when the centrifuge is started) fails with that reason, and the program goes on.

Physical skills (scripted, planned from simulator state; the five benchmark tasks can be played
by a policy instead, `execute_program(..., policy=...)`):
  put_into_centrifuge  -> [lid_open] tube_to_rotor lid_close
  take_out_centrifuge  -> [lid_open] tube_to_rack lid_close
  put_into_incubator   -> [door_open] dish_place door_close
  take_out_incubator   -> [door_open] dish_takeout door_close   (the door slides; pushed by its handle)
  start_device         -> press the device's start button; the centrifuge spins its rotor (lid
                          closed only) and both show a green status light
  pick_and_place/transfer of the tube to the rack or the centrifuge -> the skills above
  aspirate, dispense, transfer_liquid, discard_supernatant/discard_medium, resuspension,
  add_reagent_to_plate -> pipette_pick, tip_into_<container>, the plunger strokes (see
                          pipetting.py: volumes tracked and checked), pipette_return after the
                          last of a run of liquid steps
  shake                -> shake_tube / shake_dish: grasp, move it back and forth, set it down
  repeat               -> the steps from the named earlier action up to it, replayed `count` times
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .controller import R_DOWN
from .errors import ProgramError
from .expert import CLOSED, DISH_GRASP_DZ, OPEN, Plan, ScriptedPolicy
from .pipetting import CONTAINER_NAMES, PIPETTE_CAPACITY_ML, RESUSPENSION_CYCLES, Pipetting, volume_ml
from .runner import settle
from .tasks import (
    AT_REST_SPEED,
    DISH_HALF_HEIGHT,
    DOOR_CLOSED_THRESHOLD,
    DOOR_OPEN,
    DOOR_OPEN_THRESHOLD,
    HOME_TCP,
    LID_CLOSED_THRESHOLD,
    LID_OPEN_THRESHOLD,
    PADS,
    TASKS,
    TUBE_BOTTOM_OFFSET,
    WetLabEnv,
)

SCENE_OBJECTS = {"tube": "15 mL conical tube", "dish": "60 mm petri dish"}
SCENE_DEVICES = ("centrifuge", "incubator")
TUBE_WORDS = ("tube", "falcon", "conical", "cryovial", "vial")
DISH_WORDS = ("dish", "petri", "plate", "flask")
LIQUID_PRIMITIVES = {"aspirate", "dispense", "transfer_liquid", "discard_supernatant", "discard_medium",
                     "resuspension", "add_reagent_to_plate"}
UNSUPPORTED_LIQUID = {"cell_dilution": "a dilution series (several containers at once)",
                      "gradient_dilution": "a dilution series (several containers at once)",
                      "cell_seed": "seeding into wells (the scene has no multi-well plate)",
                      "filter_cell_suspension": "a cell strainer"}
ORDINALS = re.compile(r"\b(second|third|fourth|another|other|new|fresh|two|three|four|\d+ \w*\s*(?:tubes|dishes|flasks))\b")
WASTE_WORDS = ("waste",)
BENCH_WORDS = ("workspace", "work area", "workbench", "bench", "hood", "biosafety cabinet", "clean bench")
INSTRUMENT_PRIMITIVES = {"microscopic_observe": "a microscope", "count_cells_trypan_blue": "a cell counter",
                         "measure_cell_viability": "a plate reader", "cut_in_piece": "a scalpel",
                         "cell_storage": "a freezer or liquid-nitrogen tank"}
CENTRIFUGE_RUN_S = 2.0   # simulated run length; the programmed time is recorded, not waited out
ROTOR_SPEED = 10.0       # rad/s while running (a visible spin; the tube stays in its slot)
GREEN, IDLE = (0.1, 0.85, 0.2, 1.0), (0.35, 0.35, 0.35, 1.0)
SAFE_X, SAFE_Z = 0.28, 0.34
DOOR_PUSH_CONTACT = 0.021   # TCP beside the handle's axis when the closed fingers touch it (8 mm bar + 13 mm)
SHAKE_CYCLES, SHAKE_HALF_PERIOD_S = 3, 0.5   # a gentle swirl: three back-and-forth moves of 1 s
  # a TCP corridor in front of the furniture for moves between devices


def _words(text) -> str:
    return str(text or "").lower()


def scene_object(text) -> tuple[str | None, dict | None]:
    """(the scene object that plays `text`, the substitution record or None). A container the
    program names as another one ('second 15 mL tube', 'new dish') is played by the scene's one
    tube or dish and reported as a substitution."""
    t = _words(text)
    if any(w in t for w in TUBE_WORDS) and "flask" not in t:
        exact = "15 ml" in t.replace("ml", " ml").replace("  ", " ") or t.strip() in ("tube", "the tube")
        exact = exact and not re.search(r"\b(two|three|\d+ )\w*\s*tubes\b", t) and not ORDINALS.search(t)
        return "tube", None if exact else {"program": text, "scene": SCENE_OBJECTS["tube"]}
    if any(w in t for w in DISH_WORDS):
        exact = ("60 mm" in t or "60mm" in t) and ("dish" in t) and not ORDINALS.search(t)
        return "dish", None if exact else {"program": text, "scene": SCENE_OBJECTS["dish"]}
    return None, None


def _device(text) -> str | None:
    t = _words(text)
    return next((d for d in SCENE_DEVICES if d in t), None)


@dataclass
class StepPlan:
    mode: str                      # physical | symbolic | unsupported
    skills: list[str]
    detail: str | None = None
    substitution: dict | None = None
    device: str | None = None
    settings: dict | None = None
    liquid: list | None = None     # pipetting operations: (op, container, mL or None)
    substitutions: list | None = None
    place: dict | None = None      # a place the program names, played by a place of the scene


def liquid_container(text, source: bool = False) -> tuple[str | None, dict | None]:
    """The scene container for a program's container text; for a liquid drawn up (`source`)
    that names no container, the reagent reservoir (a substitution)."""
    t = _words(text)
    if any(w in t for w in WASTE_WORDS):
        return "waste", None
    obj, sub = scene_object(text)
    if obj == "tube" and ORDINALS.search(t):  # another tube the program names: the scene has a second one
        exact = "second" in t and "15 ml" in t.replace("ml", " ml").replace("  ", " ")
        return "tube_b", None if exact else {"program": text, "scene": CONTAINER_NAMES["tube_b"]}
    if obj is not None:
        return obj, sub
    if source and t:
        return "reservoir", {"program": text, "scene": CONTAINER_NAMES["reservoir"]}
    return None, None


def _plan_liquid(act: str, sub: dict) -> StepPlan:
    def need(text, source=False):
        c, rec = liquid_container(text, source)
        if c is None:
            raise LookupError(f"{act}: the scene has no {text!r} (it has two 15 mL tubes, a 60 mm dish, "
                              "a reagent reservoir and a waste container)")
        if rec:
            subs.append(rec)
        return c

    subs: list[dict] = []
    try:
        if act == "aspirate":
            ops = [("aspirate", need(sub.get("object"), source=True), volume_ml(sub.get("amount")))]
        elif act == "dispense":
            ops = [("dispense", need(sub.get("place")), volume_ml(sub.get("amount")))]
        elif act == "add_reagent_to_plate":
            ml = volume_ml(sub.get("volume"))
            ops = [("aspirate", need(sub.get("reagent"), source=True), ml), ("dispense", need(sub.get("plate")), ml)]
        elif act == "transfer_liquid":
            src, dst = need(sub.get("source")), need(sub.get("target"))
            if src == dst:
                return StepPlan("unsupported", [], f"transfer_liquid from {sub.get('source')!r} to {sub.get('target')!r}: "
                                f"both are played by the scene's one {CONTAINER_NAMES[src]}", substitutions=subs)
            ops = [("aspirate", src, None), ("dispense", dst, None)]
        elif act in ("discard_supernatant", "discard_medium"):
            c = need(sub.get("object"))
            ops = [("aspirate", c, None), ("dispense", "waste", None)]
        else:  # resuspension
            ops = [("resuspend", need(sub.get("object")), None)]
    except LookupError as e:
        return StepPlan("unsupported", [], str(e))
    skills = ["pipette_pick"]
    for op, c, _ in ops:
        skills += [f"tip_into_{c}", "resuspend" if op == "resuspend" else op]
    return StepPlan("physical", skills, substitution=subs[0] if subs else None, liquid=ops,
                    substitutions=subs if len(subs) > 1 else None)


def plan_step(sub: dict) -> StepPlan:
    act = sub.get("action")
    obj_text = sub.get("object") or sub.get("source")
    if act in LIQUID_PRIMITIVES:
        return _plan_liquid(act, sub)
    if act in UNSUPPORTED_LIQUID:
        return StepPlan("unsupported", [], f"the scene has no {UNSUPPORTED_LIQUID[act]}")
    if act == "shake":
        obj, sub_rec = scene_object(obj_text)
        if obj is None:
            return StepPlan("unsupported", [], f"shake of {obj_text!r}: the scene has no such container")
        return StepPlan("physical", [f"shake_{obj}"], substitution=sub_rec)
    if act in INSTRUMENT_PRIMITIVES:
        return StepPlan("unsupported", [], f"the scene has no {INSTRUMENT_PRIMITIVES[act]}")
    if act in ("set_centrifuge", "set_incubator", "set_device"):
        dev = "centrifuge" if act == "set_centrifuge" else "incubator" if act == "set_incubator" else _device(sub.get("device"))
        if dev is None:
            return StepPlan("unsupported", [], f"the scene has no {sub.get('device')!r}")
        settings = {k: v for k, v in sub.items() if k not in ("action", "device")}
        return StepPlan("symbolic", [], f"{dev} settings recorded (no motion)", device=dev, settings=settings)
    if act == "start_device":
        dev = _device(sub.get("device"))
        if dev is None:
            return StepPlan("unsupported", [], f"the scene has no {sub.get('device')!r}")
        return StepPlan("physical", [f"press_{dev}_button"], device=dev)
    if act in ("put_into_centrifuge", "take_out_centrifuge", "put_into_incubator", "take_out_incubator"):
        obj, sub_rec = scene_object(obj_text)
        want = "tube" if "centrifuge" in act else "dish"
        if obj != want:
            return StepPlan("unsupported", [], f"{act} of {obj_text!r}: the scene's {act.split('_')[-1]} "
                                               f"takes only the {SCENE_OBJECTS[want]}")
        skills = {"put_into_centrifuge": ["lid_open?", "tube_to_rotor", "lid_close"],
                  "take_out_centrifuge": ["lid_open?", "tube_to_rack", "lid_close"],
                  "put_into_incubator": ["door_open?", "dish_place", "door_close"],
                  "take_out_incubator": ["door_open?", "dish_takeout", "door_close"]}[act]
        return StepPlan("physical", skills, substitution=sub_rec)
    if act in ("pick_and_place", "transfer"):
        obj, sub_rec = scene_object(obj_text)
        dest = _words(sub.get("place") or sub.get("target"))
        if obj == "tube" and "centrifuge" in dest:
            return StepPlan("physical", ["lid_open?", "tube_to_rotor", "lid_close"], substitution=sub_rec)
        if obj == "tube" and "rack" in dest:
            return StepPlan("physical", ["tube_to_rack"], substitution=sub_rec)
        if obj == "dish" and "incubator" in dest:
            return StepPlan("physical", ["door_open?", "dish_place", "door_close"], substitution=sub_rec)
        if obj == "dish" and "bench" in dest:
            return StepPlan("physical", ["dish_to_bench"], substitution=sub_rec)
        if obj in ("dish", "tube") and any(w in dest for w in BENCH_WORDS):
            return StepPlan("physical", ["dish_to_bench" if obj == "dish" else "tube_to_rack"], substitution=sub_rec,
                            place={"program": sub.get("place") or sub.get("target"), "scene": "the bench"
                                   if obj == "dish" else "the tube rack on the bench"})
        where = sub.get("place") or sub.get("target")
        return StepPlan("unsupported", [], f"{act} of {obj_text!r} to {where!r}: the scene has no such place "
                                           "for it (it has a tube rack, a centrifuge, an incubator and the bench)")
    if act in ("put_into_device", "take_out_device"):
        dev = _device(sub.get("device"))
        return StepPlan("unsupported", [], f"the scene has no {sub.get('device')!r}" if dev is None
                        else f"{act} into the {dev}: use the {dev}'s own primitive")
    return StepPlan("unsupported", [], f"primitive {act!r} has no skill in this scene")


def validate_program(program) -> list[tuple[int, int, dict]]:
    if not isinstance(program, dict) or not isinstance(program.get("stages"), list):
        raise ProgramError("an action program is an object with a 'stages' list")
    out = []
    for si, stage in enumerate(program["stages"]):
        if not isinstance(stage, dict) or not isinstance(stage.get("subtasks", []), list):
            raise ProgramError(f"stages[{si}] must be an object with a 'subtasks' list")
        if not isinstance(stage.get("monitor", []), list):
            raise ProgramError(f"stages[{si}].monitor must be a list")
        for ti, sub in enumerate(stage.get("subtasks", [])):
            if not isinstance(sub, dict) or not isinstance(sub.get("action"), str):
                raise ProgramError(f"stages[{si}].subtasks[{ti}] must be an object with a string 'action'")
            out.append((si, ti, sub))
    return out


# ----------------------------------------------------------------------------- the scene's state

def _tube_upright(env) -> bool:
    return float(env.data.body("tube").xmat.reshape(3, 3)[2, 2]) > 0.95


def _tube_free_at_rest(env) -> bool:
    v = np.linalg.norm(env.data.joint("tube").qvel[:3])
    return v < AT_REST_SPEED and not (env.contacts_of("tube") & env.gripper_geoms) and _tube_upright(env)


def in_slot(env, body: str, site: str) -> bool:
    """A tube standing free and upright, at rest, in a rack slot."""
    slot = env.data.site(site).xpos
    tube = env.data.body(body).xpos
    bottom = tube[2] - TUBE_BOTTOM_OFFSET
    v = np.linalg.norm(env.data.joint(body).qvel[:3])
    upright = float(env.data.body(body).xmat.reshape(3, 3)[2, 2]) > 0.95
    return bool(np.linalg.norm(tube[:2] - slot[:2]) < 0.008 and bottom < slot[2] + 0.012 and v < AT_REST_SPEED
                and upright and not (env.contacts_of(body) & env.gripper_geoms))


def tube_in_rotor(env) -> bool:
    slot = env.data.site("rotor_slot").xpos
    tube = env.data.body("tube").xpos
    bottom = tube[2] - TUBE_BOTTOM_OFFSET
    return bool(np.linalg.norm(tube[:2] - slot[:2]) < 0.008 and bottom < slot[2] + 0.012 and _tube_free_at_rest(env))


def tube_in_rack(env) -> bool:
    slot = env.data.site("rack_slot").xpos
    tube = env.data.body("tube").xpos
    bottom = tube[2] - TUBE_BOTTOM_OFFSET
    return bool(np.linalg.norm(tube[:2] - slot[:2]) < 0.008 and bottom < slot[2] + 0.012 and _tube_free_at_rest(env))


def _lid(env) -> float:
    return env.joint_q("lid_hinge")


class Scene:
    """The program's scene: the simulator, the devices' state, the expert that plans skills."""

    def __init__(self, seed: int, policy=None, frames: list | None = None, image_size: int = 128):
        self.env = WetLabEnv("tube_pickup", image_size=image_size, render=False)
        self.env.reset(seed=seed)  # tube in the rack, lid closed, dish on the incubator shelf
        self.rng = np.random.default_rng(seed)
        self.expert = ScriptedPolicy(model=self.env.model)
        self.policy = policy
        self.frames = frames
        self.devices = {d: {"running": False, "settings": {}} for d in SCENE_DEVICES}
        self.rotor_ctrl = self.env.model.actuator("rotor_motor").id
        self.pip = Pipetting(self)

    def close(self):
        self.env.close()

    def _record(self, obs=None):
        if self.frames is not None and self.env.t % 2 == 0:
            self.frames.append(self.env.render("front"))

    # -- moving
    def hold(self, steps: int) -> None:
        for _ in range(steps):
            self.env.hold_step()
            self._record()

    def follow(self, plan: Plan, watch=None, max_wait: int = 40) -> None:
        """Plays the plan's TCP poses; where a pose is further than the joint limits allow in
        one step, the same target is repeated until the arm has caught up, so a long move never
        runs ahead of the arm."""
        q = self.env.state()[:6].astype(float)
        for pos, mat, grip in plan.steps():
            q, _ = self.expert.ik.solve(q, pos, mat, iters=15)
            action = np.concatenate([q, [grip]])
            for _ in range(max_wait):
                self.env.step(action)
                if watch is not None:
                    watch()
                self._record()
                if np.max(np.abs(self.env.limiter.q - q)) < 1e-3:
                    break

    def park(self) -> None:
        """The hand back to the home pose in front of the furniture (a skill that ends beside the
        pipette stand would leave the arm where the dish expert's direct moves cannot start)."""
        p0, m0 = self.tcp()
        grip = float(self.env.limiter.grip)
        plan = Plan(p0, m0, grip)
        plan.to([p0[0], p0[1], max(p0[2], HOME_TCP[2])], R_DOWN, grip, 0.6).to(HOME_TCP, secs=1.2)
        self.follow(plan)

    def tcp(self):
        return self.expert.ik.fk(self.env.state()[:6].astype(float))

    def start_plan(self, toward, grip: float = OPEN, secs: float = 1.0) -> Plan:
        """A plan from the arm's pose that first draws the hand back toward the robot and then
        crosses to above `toward` (xy) on that side: a straight move between two devices would
        sweep the hand through the incubator."""
        p0, m0 = self.tcp()
        plan = Plan(p0, m0, grip)
        back = SAFE_X
        plan.to([back, p0[1], max(p0[2], SAFE_Z)], R_DOWN, grip, secs)
        plan.to([back, toward[1], SAFE_Z], secs=secs)
        return plan

    # -- the five benchmark tasks, played by the policy (or the expert) from the scene as it is
    def run_task(self, task: str) -> dict:
        env = self.env
        if task == "dish_takeout":
            env.goal = np.array([self.rng.uniform(0.30, 0.36), self.rng.uniform(-0.03, 0.07), DISH_HALF_HEIGHT + 0.0005])
        elif task == "dish_place":
            inc = env.data.body("incubator").xpos
            env.goal = np.array([inc[0] - 0.02, inc[1], 0.09 + DISH_HALF_HEIGHT + 0.0005])
        env.begin_task(task)
        agent = self.policy or self.expert
        agent.reset(task)
        obs = env.observation()
        obs["task"] = TASKS[task].instruction
        while not env.timed_out():
            for a in agent.infer(obs):
                obs = env.step(a)
                self._record()
                if env.timed_out():
                    break
            if getattr(agent, "done", False):
                break
        ok = settle(env, self._record)
        return {"skill": task, "succeeded": bool(ok), "by": "policy" if self.policy else "scripted expert"}

    # -- skills without a benchmark task
    def tube_to(self, where: str) -> dict:
        """Pick the tube up from wherever it stands and stand it in the rotor slot or the rack."""
        env = self.env
        tube = env.data.body("tube").xpos.copy()
        site = env.data.site("rotor_slot" if where == "rotor" else "rack_slot").xpos.copy()
        target = np.array([site[0], site[1], site[2] + TUBE_BOTTOM_OFFSET + 0.004])
        grasp = tube + [0, 0, 0.04]
        clear = 0.32  # tube bottom above the centrifuge walls
        drop = target + [0, 0, 0.04]
        plan = self.start_plan(grasp)
        plan.to([grasp[0], grasp[1], clear], R_DOWN, OPEN, 1.0).to(grasp, secs=1.2).to(grip=CLOSED, secs=0.6)
        plan.to([grasp[0], grasp[1], clear], secs=1.2)
        plan.to([SAFE_X, grasp[1], clear], secs=1.0).to([SAFE_X, drop[1], clear], secs=1.5)
        plan.to([drop[0], drop[1], clear], secs=1.0).to(drop + [0, 0, 0.004], secs=1.4).to(grip=OPEN, secs=0.5)
        plan.to([drop[0], drop[1], clear], secs=1.0)
        self.follow(plan)
        pred = tube_in_rotor if where == "rotor" else tube_in_rack
        ok = self.settled(pred)
        return {"skill": f"tube_to_{where}", "succeeded": ok}

    def settled(self, pred) -> bool:
        ok = pred(self.env)
        for _ in range(10):
            self.env.hold_step()
            self._record()
            ok = ok and pred(self.env)
        return bool(ok)

    def press_button(self, device: str) -> dict:
        env = self.env
        geom = f"{device}_button"
        gid = env.model.geom(geom).id
        top = env.data.geom_xpos[gid] + [0, 0, env.model.geom_size[gid][2]]
        pressed = {"seen": False}

        def watch():
            if env.geom_contacts(geom) & env.gripper_geoms:
                pressed["seen"] = True

        # fingertips (20 mm below the TCP with the gripper closed) press 2 mm into the button
        touch = top + [0, 0, 0.02 - 0.002]
        plan = self.start_plan(touch, CLOSED)
        plan.to(touch + [0, 0, 0.10], R_DOWN, CLOSED, 1.2).to(touch, secs=0.8)
        plan.to(secs=0.3).to(touch + [0, 0, 0.10], secs=0.7)
        self.follow(plan, watch)
        self.park()  # from above the incubator the dish expert's direct move would sweep through its top
        out = {"skill": f"press_{device}_button", "succeeded": pressed["seen"]}
        if not pressed["seen"]:
            out["detail"] = "the gripper did not reach the button"
            return out
        return {**out, **self.start(device)}

    def start(self, device: str) -> dict:
        env = self.env
        light = env.model.geom(f"{device}_light").id
        if device == "centrifuge":
            if _lid(env) > LID_CLOSED_THRESHOLD:
                return {"succeeded": False, "detail": "the centrifuge does not start with its lid open"}
            env.model.geom_rgba[light] = GREEN
            a0 = env.joint_q("rotor")
            env.data.ctrl[self.rotor_ctrl] = ROTOR_SPEED
            self.hold(round(CENTRIFUGE_RUN_S * 20))
            turned = abs(env.joint_q("rotor") - a0)
            env.data.ctrl[self.rotor_ctrl] = 0.0
            self.hold(20)
            env.model.geom_rgba[light] = IDLE
            settings = self.devices["centrifuge"]["settings"]
            return {"succeeded": bool(turned > 2 * np.pi), "rotor_turns": round(turned / (2 * np.pi), 1),
                    "detail": f"ran {CENTRIFUGE_RUN_S:.0f} s of simulated time (programmed: "
                              f"{settings or 'no settings'}); the rotor spun and stopped"}
        env.model.geom_rgba[light] = GREEN
        self.devices[device]["running"] = True
        return {"succeeded": True, "detail": f"{device} running (status light green)"}

    # -- shaking: grasp, move back and forth within limits, set down; read from sim state
    def _carried(self, body: str) -> bool:
        touching = self.env.contacts_of(body)
        return touching >= PADS and not (touching - self.env.gripper_geoms)

    def _oscillate(self, body: str, amp: float, cycles: int = SHAKE_CYCLES) -> tuple[bool, float]:
        """Moves the held object +-amp in y; (held at every step and at the end, y range travelled)."""
        p0, m0 = self.tcp()
        plan = Plan(p0, m0, CLOSED)
        for _ in range(cycles):
            plan.to(p0 + [0, amp, 0], R_DOWN, CLOSED, SHAKE_HALF_PERIOD_S / 2)
            plan.to(p0 - [0, amp, 0], secs=SHAKE_HALF_PERIOD_S)
            plan.to(p0, secs=SHAKE_HALF_PERIOD_S / 2)
        seen = {"held": True, "ys": []}

        def watch():
            seen["held"] = seen["held"] and self._carried(body)
            seen["ys"].append(float(self.env.data.body(body).xpos[1]))

        self.follow(plan, watch)
        held = seen["held"] and self.settled(lambda env: self._carried(body))
        return held, (max(seen["ys"]) - min(seen["ys"])) if seen["ys"] else 0.0

    def shake(self, obj: str) -> dict:
        env = self.env
        name = f"shake_{obj}"
        if self.pip.pipette_held():
            return {"skill": name, "succeeded": False, "detail": "precondition: the gripper holds the pipette"}
        if obj == "tube":
            if not tube_in_rack(env):
                return {"skill": name, "succeeded": False, "detail": "precondition: the tube is not in the rack"}
            tube = env.data.body("tube").xpos.copy()
            grasp = tube + [0, 0, 0.04]
            up = grasp + [0, 0, 0.08]
            plan = self.start_plan(grasp)
            plan.to(up + [0, 0, 0.04], R_DOWN, OPEN, 1.0).to(grasp, secs=1.2).to(grip=CLOSED, secs=0.6).to(up, secs=1.0)
            amp, lower, release, done = 0.02, grasp + [0, 0, 0.004], OPEN, tube_in_rack
        else:
            dish = env.data.body("dish").xpos.copy()
            if dish[0] > env.data.body("incubator").xpos[0] - 0.12 or dish[2] > 0.05:
                return {"skill": name, "succeeded": False, "detail": "precondition: the dish is not on the bench"}
            grasp = dish + [0, 0, DISH_GRASP_DZ]
            up = grasp + [0, 0, 0.03]
            plan = self.start_plan(grasp)
            plan.to(grasp + [0, 0, 0.06], R_DOWN, OPEN, 1.0).to(grasp, secs=1.0).to(grip=CLOSED, secs=0.6).to(up, secs=0.7)
            amp, lower, release = 0.015, grasp + [0, 0, 0.002], OPEN

            def done(env):
                p = env.data.body("dish").xpos
                v = np.linalg.norm(env.data.joint("dish").qvel[:3])
                return bool(p[2] < DISH_HALF_HEIGHT + 0.004 and "bench_top" in env.contacts_of("dish")
                            and v < AT_REST_SPEED and not (env.contacts_of("dish") & env.gripper_geoms))
        self.follow(plan)
        if not self._carried(obj):
            return {"skill": name, "succeeded": False, "detail": f"the {obj} was not grasped"}
        held, travel = self._oscillate(obj, amp)
        p0, m0 = self.tcp()
        plan = Plan(p0, m0, CLOSED)
        plan.to(lower, R_DOWN, CLOSED, 1.0).to(grip=release, secs=0.5).to(lower + [0, 0, 0.10], secs=0.8)
        self.follow(plan)
        down = self.settled(done)
        self.park()
        ok = held and travel >= amp and down
        out = {"skill": name, "succeeded": bool(ok), "travel_m": round(travel, 3), "held_throughout": bool(held),
               "set_down": bool(down)}
        if not ok:
            out["detail"] = ("the object was not held all through the shaking" if not held
                             else "it did not move back and forth" if travel < amp else "it was not set back down")
        return out

    # -- the incubator's sliding door: pushed by its handle with the closed fingers
    def door(self, want_open: bool) -> dict:
        env = self.env
        name = "door_open" if want_open else "door_close"
        q = env.joint_q("door_slide")
        if (want_open and q > DOOR_OPEN_THRESHOLD) or (not want_open and q < DOOR_CLOSED_THRESHOLD):
            return {"skill": name, "succeeded": True, "detail": "already so"}
        if self.pip.pipette_held():
            return {"skill": name, "succeeded": False, "detail": "precondition: the gripper holds the pipette"}
        h = env.data.site("door_handle").xpos.copy()
        side = -1.0 if want_open else 1.0        # push from the handle's -y side to open, +y to close
        end_q = DOOR_OPEN if want_open else 0.0
        start_y = h[1] + side * (DOOR_PUSH_CONTACT + 0.015)
        end_y = h[1] - q + end_q + side * (DOOR_PUSH_CONTACT - 0.003)
        plan = self.start_plan([h[0], start_y], CLOSED)
        plan.to([h[0], start_y, SAFE_Z], R_DOWN, CLOSED, 1.0).to([h[0], start_y, h[2]], secs=1.0)
        plan.to([h[0], end_y, h[2]], secs=2.5).to(secs=0.3)
        plan.to([h[0], end_y + side * 0.03, h[2]], secs=0.6).to([h[0], end_y + side * 0.03, SAFE_Z], secs=0.8)
        pushed = {"min": np.inf, "max": -np.inf}

        def watch():
            if env.contacts_of("incubator_door") & env.gripper_geoms:
                d = env.joint_q("door_slide")
                pushed["min"], pushed["max"] = min(pushed["min"], d), max(pushed["max"], d)

        self.follow(plan, watch)
        self.park()

        def done(env):
            d = env.joint_q("door_slide")
            there = d > DOOR_OPEN_THRESHOLD if want_open else d < DOOR_CLOSED_THRESHOLD
            return bool(there and abs(env.joint_v("door_slide")) < AT_REST_SPEED
                        and not (env.contacts_of("incubator_door") & env.gripper_geoms))

        carried = pushed["max"] > DOOR_OPEN_THRESHOLD - 0.03 if want_open else pushed["min"] < 0.03
        ok = self.settled(done) and carried
        out = {"skill": name, "succeeded": bool(ok), "door_m": round(env.joint_q("door_slide"), 3)}
        if not ok:
            out["detail"] = ("the gripper did not push the door's handle all the way" if not carried
                             else f"the door is not {'open' if want_open else 'closed'} and at rest")
        return out

    # -- pipetting steps (see pipetting.py)
    def run_liquid(self, ops) -> list[dict]:
        pip = self.pip
        results = [pip.pick()]
        if not results[-1]["succeeded"]:
            return results
        for op, c, ml in ops:
            r = pip.tip_into(c)
            results.append(r)
            if not r["succeeded"]:
                return results
            free = PIPETTE_CAPACITY_ML - pip.held_ml
            if op == "aspirate":
                amount = ml if ml is not None else min(pip.volumes[c], free)
                if amount <= 0:
                    r = {"skill": "aspirate", "succeeded": False, "detail": f"the {CONTAINER_NAMES[c]} holds no liquid"}
                else:
                    r = pip.plunger(c, amount, draw=True)
            elif op == "dispense":
                amount = ml if ml is not None else pip.held_ml
                if amount <= 0:
                    r = {"skill": "dispense", "succeeded": False, "detail": "the pipette holds no liquid"}
                else:
                    r = pip.plunger(c, amount, draw=False)
            else:
                stroke = round(min(pip.volumes[c], free) / 2, 6)
                r = {"skill": "resuspend", "succeeded": stroke > 0, "cycles": 0, "ml_per_stroke": stroke}
                if stroke <= 0:
                    r["detail"] = f"the {CONTAINER_NAMES[c]} holds no liquid to resuspend"
                for _ in range(RESUSPENSION_CYCLES if stroke > 0 else 0):
                    for draw in (True, False):
                        stroke_r = pip.plunger(c, stroke, draw=draw)
                        if not stroke_r["succeeded"]:
                            r.update(succeeded=False, detail=stroke_r["detail"])
                            break
                    if not r["succeeded"]:
                        break
                    r["cycles"] += 1
            if ml is None and op != "resuspend":
                r["amount"] = "not stated in the program: all the container held (at most the pipette's free capacity)" \
                    if op == "aspirate" else "not stated in the program: all the pipette held"
            results.append(r)
            if not r["succeeded"]:
                return results
            pip.rise()
        return results

    # -- one skill by name
    def run_skill(self, name: str) -> dict | None:
        env = self.env
        if name == "lid_open?":
            if _lid(env) > LID_OPEN_THRESHOLD:
                return None  # already open
            name = "lid_open"
        if name in ("lid_open", "lid_close"):
            if (name == "lid_open") == (_lid(env) > LID_OPEN_THRESHOLD):
                return {"skill": name, "succeeded": True, "detail": "already so"}
            if self.devices["centrifuge"]["running"]:
                return {"skill": name, "succeeded": False, "detail": "the centrifuge is running"}
            return self.run_task(name)
        if name == "door_open?" and env.joint_q("door_slide") > DOOR_OPEN_THRESHOLD:
            return None  # already open
        if name in ("door_open?", "door_open", "door_close"):
            return self.door(name.startswith("door_open"))
        door_closed = env.joint_q("door_slide") < DOOR_OPEN_THRESHOLD
        on_bench = env.data.body("dish").xpos[2] < 0.05
        if name in ("dish_to_bench", "dish_takeout", "dish_place") and door_closed and not (name == "dish_to_bench" and on_bench):
            return {"skill": name, "succeeded": False, "detail": "precondition: the incubator door is closed"}
        if name == "dish_to_bench":
            dish = env.data.body("dish").xpos
            if dish[0] < env.data.body("incubator").xpos[0] - 0.12 and dish[2] < 0.05:
                return {"skill": name, "succeeded": True, "detail": "the dish is already on the bench"}
            name = "dish_takeout"
        if name == "dish_takeout":
            if env.data.body("dish").xpos[0] < env.data.body("incubator").xpos[0] - 0.12:
                return {"skill": name, "succeeded": False, "detail": "precondition: the dish is not in the incubator"}
            return self.run_task(name)
        if name == "dish_place":
            dish = env.data.body("dish").xpos
            if dish[0] > env.data.body("incubator").xpos[0] - 0.12 or dish[2] > 0.05:
                return {"skill": name, "succeeded": False, "detail": "precondition: the dish is not on the bench"}
            return self.run_task(name)
        if name in ("tube_to_rotor", "tube_to_rack"):
            where = name.split("_")[-1]
            if (where == "rotor" and tube_in_rotor(env)) or (where == "rack" and tube_in_rack(env)):
                return {"skill": name, "succeeded": True, "detail": f"the tube is already in the {where}"}
            if (where == "rotor" or tube_in_rotor(env)) and _lid(env) < LID_OPEN_THRESHOLD:
                return {"skill": name, "succeeded": False, "detail": "precondition: the centrifuge lid is closed"}
            if not (tube_in_rack(env) or tube_in_rotor(env)):
                return {"skill": name, "succeeded": False, "detail": "precondition: the tube is neither in the rack "
                                                                      "nor in the rotor"}
            return self.tube_to(where)
        if name in ("shake_tube", "shake_dish"):
            return self.shake(name.split("_")[1])
        if name.startswith("press_"):
            return self.press_button(name[len("press_"):-len("_button")])
        raise ProgramError(f"unknown skill {name!r}")


def expand_repeats(items: list[tuple[int, int, dict]]) -> list[tuple[int, int, dict, dict | None]]:
    """`repeat` replaced by the steps it replays: from the most recent earlier step whose action is
    `back` up to the step before the repeat, `count` more times (each replayed step carries
    `repeat`: the repeat's stage/index and the pass). A repeat whose `back` names no earlier step,
    or whose count is not a whole number, stays as one unsupported step."""
    out: list[tuple[int, int, dict, dict | None]] = []
    for k, (si, ti, sub) in enumerate(items):
        if sub["action"] != "repeat":
            out.append((si, ti, sub, None))
            continue
        back = sub.get("back")
        start = next((j for j in range(k - 1, -1, -1) if items[j][2]["action"] == back), None)
        try:
            count = int(str(sub.get("count", "")).strip())
        except ValueError:
            count = -1
        if start is None or count < 0:
            why = (f"repeat: no earlier {back!r} step to go back to" if start is None
                   else f"repeat: count {sub.get('count')!r} is not a whole number")
            out.append((si, ti, sub, {"unsupported": why}))
            continue
        replay = [it for it in items[start:k] if it[2]["action"] != "repeat"]
        for p in range(1, count + 1):
            out.extend((rsi, rti, rsub, {"stage": si, "index": ti, "pass": p}) for rsi, rti, rsub in replay)
    return out


def execute_program(program, seed: int = 0, video: Path | None = None, image_size: int = 128,
                    policy=None) -> dict:
    """Runs every step in order and reports each; `policy` (reset/infer, e.g. a PolicyClient)
    plays the five benchmark tasks instead of the scripted expert."""
    items = validate_program(program)
    expanded = expand_repeats(items)
    frames = [] if video else None
    scene = Scene(seed, policy, frames, image_size)
    steps = []
    plans = [StepPlan("unsupported", [], rep["unsupported"]) if rep and "unsupported" in rep else plan_step(sub)
             for _, _, sub, rep in expanded]
    try:
        for k, ((si, ti, sub, rep), sp) in enumerate(zip(expanded, plans, strict=True)):
            entry = {"stage": si, "index": ti, "action": sub["action"], "object": sub.get("object"),
                     "mode": sp.mode, "skills": [s.rstrip("?") for s in sp.skills]}
            if rep and "pass" in rep:
                entry["repeat"] = rep
            if sp.substitution:
                entry["substitution"] = sp.substitution
            if sp.substitutions:
                entry["substitutions"] = sp.substitutions
            if sp.place:
                entry["place"] = sp.place
            if sp.mode == "symbolic":
                scene.devices[sp.device]["settings"].update(sp.settings or {})
                entry.update(status="succeeded", detail=sp.detail, device=sp.device, settings=sp.settings)
            elif sp.mode == "unsupported":
                entry.update(status="unsupported", detail=sp.detail)
            else:
                results = []
                if sp.liquid is not None:
                    results = scene.run_liquid(sp.liquid)
                    nxt = plans[k + 1] if k + 1 < len(plans) else None
                    if (nxt is None or nxt.liquid is None) and scene.pip.pipette_held():
                        results.append(scene.pip.put_back())  # the last of a run of liquid steps
                    entry["volumes_ml"] = dict(scene.pip.volumes, pipette=scene.pip.held_ml)
                else:
                    for skill in sp.skills:
                        r = scene.run_skill(skill)
                        if r is None:
                            continue
                        results.append(r)
                        if not r["succeeded"]:
                            break  # the rest of this step depends on it
                entry["results"] = results
                entry["status"] = "succeeded" if results and all(r["succeeded"] for r in results) else "failed"
                failed = [r.get("detail") for r in results if not r["succeeded"] and r.get("detail")]
                if failed:
                    entry["detail"] = failed[0]
                if sp.device:
                    entry["device"] = sp.device
            steps.append(entry)
    finally:
        if frames:
            from .runner import write_video

            write_video(frames, Path(video).with_suffix(""), fps=10)
        scene.close()
    n = len(steps)
    count = {m: sum(s["mode"] == m for s in steps) for m in ("physical", "symbolic", "unsupported")}
    return {
        "steps": steps,
        "total": n,
        "program_steps": len(items),
        "replayed_by_repeat": sum("repeat" in s for s in steps),
        **count,
        "physical_succeeded": sum(s["mode"] == "physical" and s["status"] == "succeeded" for s in steps),
        "physical_failed": sum(s["mode"] == "physical" and s["status"] == "failed" for s in steps),
        "substitutions": sum("substitution" in s for s in steps),
        "physical_fraction": count["physical"] / n if n else 0.0,
        "unsupported_primitives": sorted({s["action"] for s in steps if s["mode"] == "unsupported"}),
        "played_by": "policy" if policy else "scripted expert",
    }
