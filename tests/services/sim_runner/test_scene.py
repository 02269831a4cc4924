"""Every scene compiles, steps without MuJoCo warnings, and renders both cameras."""

import mujoco
import numpy as np
import pytest
from protoact_sim.scene import CAMERAS, SCENE_XML, list_scenes, load_model


@pytest.fixture
def captured_warnings():
    msgs = []
    mujoco.set_mju_user_warning(lambda m: msgs.append(m))
    yield msgs
    mujoco.set_mju_user_warning(None)


def test_scene_files_follow_menagerie_layout():
    text = SCENE_XML.read_text()
    assert '<include file="arm.xml"/>' in text and '<include file="lab.xml"/>' in text
    names = {p.name for p in list_scenes()}
    assert {"scene.xml", "scene_arm.xml"} <= names


@pytest.mark.parametrize("path", list_scenes(), ids=lambda p: p.name)
def test_every_scene_compiles_and_steps_without_warnings(path, captured_warnings):
    model = load_model(path)
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    for _ in range(2000):
        mujoco.mj_step(model, data)
    counts = {mujoco.mjtWarning(i).name: data.warning[i].number for i in range(len(data.warning))}
    assert not any(counts.values()), counts
    assert not captured_warnings, captured_warnings
    assert np.all(np.isfinite(data.qpos))


def test_scene_has_the_required_parts():
    m = load_model()
    for body in ("bench", "tube_rack", "tube", "centrifuge", "centrifuge_lid", "incubator", "incubator_door", "dish"):
        m.body(body)
    lid, door = m.joint("lid_hinge"), m.joint("door_slide")
    assert lid.limited and 1.5 < lid.range[1] < 1.9 and door.limited and door.type == mujoco.mjtJoint.mjJNT_SLIDE
    for body in ("pipette", "pipette_stand", "waste", "reservoir"):
        m.body(body)
    for site in ("pipette_tip", "pipette_slot", "waste_opening", "reservoir_opening", "door_handle"):
        m.site(site)
    m.geom("lid_handle")
    m.geom("incubator_shelf")
    # 6 arm joints + 2 fingers, then the centrifuge rotor's motor
    assert m.nu == 9 and all(m.actuator(i).gaintype == mujoco.mjtGain.mjGAIN_FIXED for i in range(m.nu))
    assert m.actuator(8).name == "rotor_motor" and m.joint("rotor").type == mujoco.mjtJoint.mjJNT_HINGE
    for geom in ("centrifuge_button", "centrifuge_light", "incubator_button", "incubator_light", "rotor_hub"):
        m.geom(geom)
    m.site("rotor_slot")
    arm_joints = [m.joint(f"j{i}") for i in range(1, 7)]
    assert all(j.type == mujoco.mjtJoint.mjJNT_HINGE for j in arm_joints)
    m.site("tcp")
    for cam in CAMERAS:
        m.camera(cam)
    assert m.vis.quality.shadowsize == 0


def test_both_cameras_render():
    from protoact_sim.tasks import WetLabEnv

    env = WetLabEnv("tube_pickup", image_size=64)
    obs = env.reset(seed=0)
    for cam in CAMERAS:
        img = obs[f"observation.images.{cam}"]
        assert img.shape == (64, 64, 3) and img.dtype == np.uint8
        assert img.std() > 5  # not a blank frame
    env.close()
