"""Execute a parsed ProtoAct action program in one scene.

Primitives with a sim task run in order with the scripted expert, in one continuous scene:
  pick_and_place of a tube        -> tube_pickup (then the tube is put back in the rack)
  put_into_centrifuge / take_out_centrifuge -> lid_open, then lid_close (the rotor step itself has
                                     no sim task and is reported as such)
  take_out_incubator of a dish    -> dish_takeout
  put_into_incubator of a dish    -> dish_place
Every other primitive is reported as having no sim task yet."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .controller import R_DOWN
from .errors import ProgramError
from .expert import CLOSED, OPEN, Plan, ScriptedPolicy
from .tasks import DISH_HALF_HEIGHT, TASKS, WetLabEnv

DISH_WORDS = ("dish", "petri", "plate")
TUBE_WORDS = ("tube", "falcon", "conical")


def _mentions(text: str | None, words) -> bool:
    t = (text or "").lower()
    return any(w in t for w in words)


def plan_steps(sub: dict) -> tuple[list[str], str | None]:
    """(sim tasks to run, note) for one subtask; no tasks means no sim task yet."""
    act = sub.get("action")
    obj = sub.get("object") or sub.get("source") or ""
    if act == "pick_and_place":
        if _mentions(obj, TUBE_WORDS):
            return ["tube_pickup"], "placing at the destination is not simulated; the tube is returned to the rack"
        return [], f"pick_and_place of {obj!r}: only tubes have a sim task"
    if act in ("put_into_centrifuge", "take_out_centrifuge"):
        return ["lid_open", "lid_close"], "the rotor step itself has no sim task; the lid is opened and closed"
    if act == "take_out_incubator":
        if _mentions(obj, DISH_WORDS):
            return ["dish_takeout"], None
        return [], f"take_out_incubator of {obj!r}: only petri dishes have a sim task"
    if act == "put_into_incubator":
        if _mentions(obj, DISH_WORDS):
            return ["dish_place"], None
        return [], f"put_into_incubator of {obj!r}: only petri dishes have a sim task"
    return [], f"primitive {act!r} has no sim task yet"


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


def _run_expert(env: WetLabEnv, expert: ScriptedPolicy, task: str, frames: list | None) -> tuple[bool, bool]:
    """Runs the whole expert plan for `task` from the current scene state.
    Returns (predicate true at some point, predicate true at the end)."""
    env.set_task(task)
    env.t = 0
    expert.reset(task)
    obs = env.observation()
    ever = False
    steps = 0
    while True:
        chunk = expert.infer(obs)
        for a in chunk:
            obs = env.step(a)
            steps += 1
            ever |= env.success()
            if frames is not None and steps % 2 == 0:
                frames.append(env.render("front"))
        if steps >= expert.plan_length + 10 or env.timed_out():
            break
    return ever, env.success()


def _return_tube(env: WetLabEnv, expert: ScriptedPolicy, frames: list | None) -> None:
    rack = env.data.body("tube_rack").xpos.copy()
    q = env.state()[:6].astype(float)
    p0, m0 = expert.ik.fk(q)
    slot = np.array([rack[0], rack[1], 0.05 + 0.04 + 0.004])
    plan = Plan(p0, m0, CLOSED).to(slot + [0, 0, 0.15], R_DOWN, CLOSED, 1.2).to(slot, secs=1.2)
    plan.to(grip=OPEN, secs=0.5).to(slot + [0, 0, 0.14], secs=0.8)
    qi = q
    for i, (pos, mat, grip) in enumerate(plan.steps()):
        qi, _ = expert.ik.solve(qi, pos, mat, iters=15)
        env.step(np.concatenate([qi, [grip]]))
        if frames is not None and i % 2 == 0:
            frames.append(env.render("front"))


def execute_program(program, seed: int = 0, video: Path | None = None, image_size: int = 128) -> dict:
    items = validate_program(program)
    env = WetLabEnv("tube_pickup", image_size=image_size, render=False)
    expert = ScriptedPolicy(model=env.model)
    env.reset(seed=seed)  # tube in rack, lid closed, dish on the incubator shelf
    rng = np.random.default_rng(seed)
    frames = [] if video else None
    steps, unsupported = [], set()
    try:
        for si, ti, sub in items:
            tasks, note = plan_steps(sub)
            entry = {"stage": si, "index": ti, "action": sub["action"], "object": sub.get("object"),
                     "place": sub.get("place"), "sim_tasks": tasks}
            if not tasks:
                entry.update(status="no_sim_task", detail=note)
                unsupported.add(sub["action"])
                steps.append(entry)
                continue
            results = []
            for t in tasks:
                if t == "dish_takeout":
                    env.goal = np.array([rng.uniform(0.30, 0.36), rng.uniform(-0.03, 0.07), DISH_HALF_HEIGHT + 0.0005])
                elif t == "dish_place":
                    inc = env.data.body("incubator").xpos
                    env.goal = np.array([inc[0] - 0.02, inc[1], 0.09 + DISH_HALF_HEIGHT + 0.0005])
                elif t == "tube_pickup":
                    env.goal = env.data.body("tube_rack").xpos + np.array([0.0, 0.0, 0.2])
                pre_ok = _precondition(env, t)
                if not pre_ok:
                    results.append({"task": t, "succeeded": False, "detail": "precondition not met in the scene"})
                    continue
                ever, end = _run_expert(env, expert, t, frames)
                ok = ever if t == "tube_pickup" else end
                if t == "tube_pickup":
                    _return_tube(env, expert, frames)
                results.append({"task": t, "succeeded": bool(ok), "instruction": TASKS[t].instruction})
            entry["results"] = results
            entry["status"] = "succeeded" if all(r["succeeded"] for r in results) else "failed"
            if note:
                entry["detail"] = note
            steps.append(entry)
    finally:
        if frames:
            from .runner import write_video

            write_video(frames, Path(video).with_suffix(""), fps=10)
        env.close()
    return {
        "steps": steps,
        "succeeded": sum(s["status"] == "succeeded" for s in steps),
        "failed": sum(s["status"] == "failed" for s in steps),
        "no_sim_task": sum(s["status"] == "no_sim_task" for s in steps),
        "primitives_without_sim_task": sorted(unsupported),
    }


def _precondition(env: WetLabEnv, task: str) -> bool:
    lid = env.joint_q("lid_hinge")
    dish = env.data.body("dish").xpos
    inc_front = env.data.body("incubator").xpos[0] - 0.12
    if task == "lid_open":
        return lid < 0.3
    if task == "lid_close":
        return lid > 0.3
    if task == "dish_takeout":
        return dish[0] > inc_front
    if task == "dish_place":
        return dish[0] < inc_front and dish[2] < 0.05
    if task == "tube_pickup":
        return env.data.body("tube").xpos[2] < 0.08
    return True
