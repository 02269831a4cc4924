# ruff: noqa: RUF005  (point + [dx, dy, dz] adds to numpy arrays, as in expert.py and program.py)
"""Pipetting in the scene: the pipette on its stand, the containers it can reach, liquid volumes.

The pipette is a free body the gripper picks from its stand by friction (as it picks the tube).
Its tip is visual only; which container it is in is read from the tip site's position in the
simulator against each container's opening (a tube's bore below its top, a dish inside its rim,
the waste or the reservoir below their rims). A plunger move (aspirate, dispense) is a state
change of the pipette that happens only while the tip is inside a container, read at that moment
from the simulator; the volumes are the program runner's state and are checked: a pipette draws
no more than the container holds or than its own free capacity, and a container takes no more
than its capacity.

Volumes are scene settings (no protocol states them): the pipette is a 25 mL serological
pipette; the 15 mL tube holds at most 15 mL and the 60 mm dish 15 mL; both start with 5 mL (cells
in medium, so that a program's first removal has something to remove); the second 15 mL tube
(its own rack, pipetting only) holds 15 mL and starts empty; the reagent reservoir
starts with 500 mL and plays every reagent a program names (reported as a substitution); the
waste takes 1000 mL.
"""

from __future__ import annotations

import re

import numpy as np

from .controller import R_DOWN
from .expert import CLOSED, OPEN, Plan
from .tasks import AT_REST_SPEED, DISH_HALF_HEIGHT, DOOR_OPEN_THRESHOLD, PADS, TUBE_BOTTOM_OFFSET

PIPETTE_CAPACITY_ML = 25.0
CAPACITY_ML = {"tube": 15.0, "tube_b": 15.0, "dish": 15.0, "reservoir": 500.0, "waste": 1000.0}
START_ML = {"tube": 5.0, "tube_b": 0.0, "dish": 5.0, "reservoir": 500.0, "waste": 0.0}
CONTAINER_NAMES = {"tube": "15 mL conical tube", "tube_b": "second 15 mL conical tube", "dish": "60 mm petri dish",
                   "reservoir": "reagent reservoir", "waste": "waste container"}
TUBE_SLOTS = {"tube": "rack_slot", "tube_b": "rack_b_slot"}
TUBE_TOP = 0.061            # tube top above the tube body's origin
TUBE_BORE_R = 0.0065        # the tip must be this close to the tube's axis
DISH_INNER_R = 0.027
BOX_INNER_HALF = 0.03       # waste and reservoir: inner half width; rim height
BOX_RIM = 0.065
GRASP_DZ = 0.005            # TCP above the pipette body's origin when held
TIP_BELOW_ORIGIN = 0.108    # tip site below the pipette body's origin
COLLAR_BELOW_ORIGIN = 0.033
TRAVEL_Z = 0.30             # TCP height for moves with the pipette (tip 0.19 m above the bench)
INCUBATOR_Z = 0.25          # TCP height inside the incubator
SAFE_X = 0.28
PLUNGER_STEPS = 10          # 0.5 s per plunger stroke, the tip held still in the liquid
RESUSPENSION_CYCLES = 3     # up-down strokes of a resuspension (a scene setting)

_VOL = re.compile(r"^\s*([0-9]+(?:\.[0-9]+)?)\s?(mL|ml|μL|µL|uL|L|nL)\s*$")
_FACTOR = {"ml": 1.0, "μl": 1e-3, "µl": 1e-3, "ul": 1e-3, "l": 1e3, "nl": 1e-6}


def volume_ml(text) -> float | None:
    """A volume in mL from the program's text ('5mL', '100μL'); None when it is not a measured
    volume (symbolic amounts, absent)."""
    m = _VOL.match(str(text or ""))
    if not m:
        return None
    return float(m.group(1)) * _FACTOR[m.group(2).lower()]


class Pipetting:
    """Liquid state and pipetting skills for a program Scene (uses its env, expert and follow)."""

    def __init__(self, scene):
        self.scene = scene
        self.volumes = dict(START_ML)
        self.held_ml = 0.0

    # -- simulator state
    @property
    def env(self):
        return self.scene.env

    def tip(self) -> np.ndarray:
        return self.env.data.site("pipette_tip").xpos.copy()

    def pipette_held(self) -> bool:
        touching = self.env.contacts_of("pipette")
        return touching >= PADS and not (touching - self.env.gripper_geoms)

    def pipette_in_stand(self) -> bool:
        env = self.env
        slot = env.data.site("pipette_slot").xpos
        p = env.data.body("pipette").xpos
        upright = float(env.data.body("pipette").xmat.reshape(3, 3)[2, 2]) > 0.95
        seated = abs(p[2] - COLLAR_BELOW_ORIGIN - slot[2]) < 0.004
        still = np.linalg.norm(env.data.joint("pipette").qvel[:3]) < AT_REST_SPEED
        return bool(np.linalg.norm(p[:2] - slot[:2]) < 0.006 and seated and upright and still
                    and not (env.contacts_of("pipette") & env.gripper_geoms))

    def opening(self, container: str) -> np.ndarray:
        """The centre of the container's opening (world)."""
        d = self.env.data
        if container in TUBE_SLOTS:
            return d.body(container).xpos + [0, 0, TUBE_TOP]
        if container == "dish":
            return d.body("dish").xpos + [0, 0, DISH_HALF_HEIGHT]
        return d.site(f"{container}_opening").xpos.copy()

    def tip_inside(self, container: str) -> bool:
        t, o = self.tip(), self.opening(container)
        if container in TUBE_SLOTS:
            bottom = self.env.data.body(container).xpos[2] - TUBE_BOTTOM_OFFSET
            return bool(np.linalg.norm(t[:2] - o[:2]) < TUBE_BORE_R and bottom + 0.003 < t[2] < o[2])
        if container == "dish":
            return bool(np.linalg.norm(t[:2] - o[:2]) < DISH_INNER_R and o[2] - 2 * DISH_HALF_HEIGHT < t[2] < o[2])
        return bool(np.all(np.abs(t[:2] - o[:2]) < BOX_INNER_HALF) and o[2] - BOX_RIM + 0.005 < t[2] < o[2])

    def tip_container(self) -> str | None:
        return next((c for c in CAPACITY_ML if self.tip_inside(c)), None)

    def reachable(self, container: str) -> str | None:
        """Why the tip cannot go into `container` now (None: it can)."""
        env = self.env
        if container in TUBE_SLOTS:
            from .program import in_slot  # program imports this module

            if not in_slot(env, container, TUBE_SLOTS[container]):
                which = "the tube" if container == "tube" else "the second tube"
                return f"precondition: {which} is not standing in its rack (pipetting needs it there)"
        if container == "dish":
            p = env.data.body("dish").xpos
            upright = float(env.data.body("dish").xmat.reshape(3, 3)[2, 2]) > 0.95
            on_bench = p[2] < DISH_HALF_HEIGHT + 0.004
            on_shelf = abs(p[2] - (0.09 + DISH_HALF_HEIGHT)) < 0.004
            if not (upright and (on_bench or on_shelf)):
                return "precondition: the dish is neither on the bench nor on the incubator shelf"
            if on_shelf and env.joint_q("door_slide") < DOOR_OPEN_THRESHOLD:
                return "precondition: the incubator door is closed"
        return None

    def _in_incubator(self, container: str) -> bool:
        return container == "dish" and self.env.data.body("dish").xpos[0] > self.env.data.body("incubator").xpos[0] - 0.12

    # -- skills
    def pick(self) -> dict:
        if self.pipette_held():
            return {"skill": "pipette_pick", "succeeded": True, "detail": "already held"}
        if not self.pipette_in_stand():
            return {"skill": "pipette_pick", "succeeded": False, "detail": "precondition: the pipette is not in its stand"}
        grasp = self.env.data.body("pipette").xpos + [0, 0, GRASP_DZ]
        plan = self.scene.start_plan(grasp)
        plan.to([grasp[0], grasp[1], TRAVEL_Z], R_DOWN, OPEN, 1.0).to(grasp, secs=1.2).to(grip=CLOSED, secs=0.6)
        plan.to([grasp[0], grasp[1], TRAVEL_Z], secs=1.2)
        self.scene.follow(plan)
        ok = self.scene.settled(lambda env: self.pipette_held() and self.tip()[2] > 0.15)
        return {"skill": "pipette_pick", "succeeded": ok,
                **({} if ok else {"detail": "the pipette is not held between both pads"})}

    def put_back(self) -> dict:
        if self.pipette_in_stand():
            return {"skill": "pipette_return", "succeeded": True, "detail": "already in its stand"}
        if not self.pipette_held():
            return {"skill": "pipette_return", "succeeded": False, "detail": "precondition: the pipette is not held"}
        self._lift_out()
        slot = self.env.data.site("pipette_slot").xpos
        drop = np.array([slot[0], slot[1], slot[2] + COLLAR_BELOW_ORIGIN + GRASP_DZ + 0.003])
        p0, m0 = self.scene.tcp()
        plan = Plan(p0, m0, CLOSED)
        plan.to([drop[0], drop[1], TRAVEL_Z], R_DOWN, CLOSED, 1.4).to(drop, secs=1.2).to(grip=OPEN, secs=0.5)
        plan.to([drop[0], drop[1], TRAVEL_Z], secs=1.0)
        self.scene.follow(plan)
        ok = self.scene.settled(lambda env: self.pipette_in_stand())
        self.scene.park()
        return {"skill": "pipette_return", "succeeded": ok,
                **({} if ok else {"detail": "the pipette is not standing in its stand"})}

    def _lift_out(self) -> None:
        """From wherever the held pipette is, up to the travel height (out of the incubator
        first when it is in there)."""
        p0, m0 = self.scene.tcp()
        if p0[2] > TRAVEL_Z - 0.01:
            return
        plan = Plan(p0, m0, CLOSED)
        if p0[0] > self.env.data.body("incubator").xpos[0] - 0.13:
            plan.to([p0[0], p0[1], INCUBATOR_Z], R_DOWN, CLOSED, 0.6).to([SAFE_X, p0[1], INCUBATOR_Z], secs=1.2)
            plan.to([SAFE_X, p0[1], TRAVEL_Z], secs=0.6)
        else:
            plan.to([p0[0], p0[1], TRAVEL_Z], R_DOWN, CLOSED, 1.0)
        self.scene.follow(plan)

    def tip_into(self, container: str) -> dict:
        """Moves the held pipette's tip into the container's opening; succeeded = the simulator
        has the tip inside it."""
        name = f"tip_into_{container}"
        if not self.pipette_held():
            return {"skill": name, "succeeded": False, "detail": "precondition: the pipette is not held"}
        why = self.reachable(container)
        if why:
            return {"skill": name, "succeeded": False, "detail": why}
        if self.tip_inside(container):
            return {"skill": name, "succeeded": True, "detail": "the tip is already in it"}
        self._lift_out()
        o = self.opening(container)
        if container in TUBE_SLOTS:
            depth = o[2] - 0.03
        elif container == "dish":
            depth = o[2] - DISH_HALF_HEIGHT
        else:
            depth = o[2] - BOX_RIM + 0.02
        tcp_in = np.array([o[0], o[1], depth + TIP_BELOW_ORIGIN + GRASP_DZ])
        p0, m0 = self.scene.tcp()
        plan = Plan(p0, m0, CLOSED)
        if self._in_incubator(container):
            plan.to([SAFE_X, o[1], TRAVEL_Z], R_DOWN, CLOSED, 1.2).to([SAFE_X, o[1], INCUBATOR_Z], secs=0.6)
            plan.to([o[0], o[1], INCUBATOR_Z], secs=1.2)
        else:
            plan.to([o[0], o[1], TRAVEL_Z], R_DOWN, CLOSED, 1.4)
        plan.to(tcp_in + [0, 0, 0.03], secs=0.8).to(tcp_in, secs=0.6).to(secs=0.2)
        self.scene.follow(plan)
        ok = self.tip_inside(container) and self.pipette_held()
        out = {"skill": name, "succeeded": bool(ok), "tip": [round(float(v), 4) for v in self.tip()]}
        if not ok:
            out["detail"] = (f"the tip did not reach the inside of the {CONTAINER_NAMES[container]}"
                             if self.pipette_held() else "the pipette slipped out of the gripper")
        return out

    def plunger(self, container: str, ml: float, draw: bool) -> dict:
        """One plunger stroke (draw or expel `ml`) with the tip held still; succeeded only when the
        tip is inside `container` all the while and the volumes allow it."""
        name = "aspirate" if draw else "dispense"
        ml = float(ml)
        if draw:
            free = PIPETTE_CAPACITY_ML - self.held_ml
            if ml > self.volumes[container] + 1e-9:
                return {"skill": name, "succeeded": False, "detail": f"the {CONTAINER_NAMES[container]} holds "
                        f"{self.volumes[container]:g} mL, less than the {ml:g} mL to draw"}
            if ml > free + 1e-9:
                return {"skill": name, "succeeded": False, "detail": f"the pipette ({PIPETTE_CAPACITY_ML:g} mL) has "
                        f"{free:g} mL free, less than the {ml:g} mL to draw"}
        else:
            room = CAPACITY_ML[container] - self.volumes[container]
            if ml > self.held_ml + 1e-9:
                return {"skill": name, "succeeded": False,
                        "detail": f"the pipette holds {self.held_ml:g} mL, less than the {ml:g} mL to expel"}
            if ml > room + 1e-9:
                return {"skill": name, "succeeded": False, "detail": f"the {CONTAINER_NAMES[container]} has room for "
                        f"{room:g} mL, less than the {ml:g} mL to expel"}
        inside = self.tip_inside(container)
        for _ in range(PLUNGER_STEPS):
            self.scene.hold(1)
            inside = inside and self.tip_inside(container) and self.pipette_held()
        if not inside:
            return {"skill": name, "succeeded": False,
                    "detail": f"the tip was not inside the {CONTAINER_NAMES[container]} while the plunger moved"}
        sign = 1.0 if draw else -1.0
        self.held_ml = round(self.held_ml + sign * ml, 6)
        self.volumes[container] = round(self.volumes[container] - sign * ml, 6)
        return {"skill": name, "succeeded": True, "container": container, "ml": ml}

    def rise(self) -> None:
        self._lift_out()
