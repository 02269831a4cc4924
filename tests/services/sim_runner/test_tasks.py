"""Task resets, instructions, success predicates from simulator state, bad input."""

import numpy as np
import pytest
from protoact_sim.errors import ActionError, UnknownTaskError
from protoact_sim.tasks import LID_OPEN_LIMIT, TASKS, WetLabEnv, get_task, resolve_tasks


@pytest.fixture(scope="module")
def env():
    e = WetLabEnv("tube_pickup", render=False)
    yield e
    e.close()


def settle(env, steps=20):
    a = np.concatenate([env.state()[:6], [env.state()[6]]])
    for _ in range(steps):
        env.step(a)


def test_five_tasks_with_instructions_and_limits():
    assert list(TASKS) == ["tube_pickup", "lid_open", "lid_close", "dish_takeout", "dish_place"]
    for t in TASKS.values():
        assert len(t.instruction) > 10 and t.max_steps > 0


@pytest.mark.parametrize("task", list(TASKS))
def test_reset_is_randomised_and_not_already_successful(env, task):
    env.set_task(task)
    a = env.reset(seed=1)["observation.environment_state"]
    b = env.reset(seed=2)["observation.environment_state"]
    assert not np.allclose(a, b)
    again = env.reset(seed=1)["observation.environment_state"]
    np.testing.assert_allclose(a, again, atol=1e-6)
    assert not env.success()
    settle(env)
    assert not env.success(), "doing nothing must not solve the task"


def test_reset_ranges(env):
    env.set_task("tube_pickup")
    for s in range(10):
        env.reset(seed=s)
        rack = env.data.body("tube_rack").xpos
        assert 0.37 <= rack[0] <= 0.43 and 0.28 <= rack[1] <= 0.32
        tube = env.data.body("tube").xpos
        assert np.linalg.norm(tube[:2] - rack[:2]) < 0.01
    env.set_task("lid_close")
    env.reset(seed=0)
    assert env.joint_q("lid_hinge") == pytest.approx(LID_OPEN_LIMIT, abs=0.02)


def test_lighting_is_randomised(env):
    env.set_task("lid_open")
    env.reset(seed=1)
    l1 = env.model.light_diffuse.copy()
    env.reset(seed=2, augment=True)
    assert not np.allclose(l1, env.model.light_diffuse)


def test_lid_predicates_need_the_handle_pinched_angle_and_rest(env):
    env.set_task("lid_open")
    env.reset(seed=0)
    env.set_joint("lid_hinge", LID_OPEN_LIMIT)
    settle(env, 30)
    assert not env.success(), "a lid that opened without the gripper pinching its handle is not opened"
    env.progress["pinched_max"] = LID_OPEN_LIMIT  # as if the handle had been carried up
    env.data.qvel[env.model.joint("lid_hinge").dofadr[0]] = 2.0
    assert not env.success(), "moving lid is not at rest"
    settle(env, 30)
    assert env.success()
    env.set_task("lid_close")
    assert not env.success()


def test_dish_predicates_need_the_dish_carried(env):
    env.set_task("dish_takeout")
    env.reset(seed=0)
    assert not env.success()  # dish on the shelf
    env.set_task("dish_place")
    settle(env, 5)
    assert not env.success(), "a dish that is on the shelf but was never carried there is not placed"
    env.progress["carried"] = True
    assert env.success()


def test_tube_not_held_when_lifted_without_fingers(env):
    env.set_task("tube_pickup")
    env.reset(seed=0)
    env.set_free("tube", [0.4, 0.3, 0.2])
    env.step(np.concatenate([env.state()[:6], [0.0]]))
    assert not env.success(), "a tube in the air that no finger touches is not held"


def test_unknown_task_and_bad_actions(env):
    with pytest.raises(UnknownTaskError, match="unknown task 'nope'"):
        get_task("nope")
    with pytest.raises(UnknownTaskError):
        resolve_tasks(["lid_open", "nope"])
    assert resolve_tasks("all") == list(TASKS)
    env.set_task("lid_open")
    env.reset(seed=0)
    with pytest.raises(ActionError, match="NaN"):
        env.step([np.nan] * 7)
    with pytest.raises(ActionError, match="7 values"):
        env.step([0.0] * 6)
