"""Success that cannot be faked: joint limits, the settling window, and small versions of the
baselines of benchmarks/sim/baselines.py (a few seeds; 100 there)."""

import numpy as np
import pytest
from protoact_sim.baselines import DoNothing, GripperNeverCloses, OffsetExpert, RandomWalk, UniformRandom, offsets_for
from protoact_sim.expert import ScriptedPolicy
from protoact_sim.runner import run_episode, settle
from protoact_sim.tasks import CONTROL_DT, JOINT_ACC_LIMIT, JOINT_VEL_LIMIT, TASKS, JointLimiter, WetLabEnv


@pytest.fixture(scope="module")
def env():
    e = WetLabEnv("tube_pickup", render=False)
    yield e
    e.close()


def test_limiter_caps_velocity_and_acceleration_and_reaches_the_target():
    lim = JointLimiter()
    lim.reset(np.zeros(6))
    rng = np.random.default_rng(0)
    prev_v = np.zeros(6)
    for _ in range(200):  # random far targets every step: the worst case for a position interface
        q, _ = lim.step(rng.uniform(-3, 3, 6), rng.uniform(0, 1))
        assert np.all(np.abs(lim.v) <= JOINT_VEL_LIMIT + 1e-9)
        assert np.all(np.abs(lim.v - prev_v) <= JOINT_ACC_LIMIT * CONTROL_DT + 1e-9)
        prev_v = lim.v.copy()
    target = np.array([0.5, -0.4, 0.3, 1.0, -1.0, 0.2])
    for _ in range(100):
        q, g = lim.step(target, 1.0)
    np.testing.assert_allclose(q, target, atol=1e-6)
    assert g == pytest.approx(1.0) and np.allclose(lim.v, 0.0, atol=1e-6)


def test_the_simulated_arm_obeys_the_limits_under_random_actions(env):
    env.set_task("lid_open")
    env.reset(seed=4)
    pol = UniformRandom(seed=4, model=env.model)
    pol.reset("lid_open")
    dofs = [env.model.joint(j).dofadr[0] for j in ("j1", "j2", "j3", "j4", "j5", "j6")]
    peak = np.zeros(6)
    for _ in range(60):
        env.step(pol.infer(env.observation())[0])
        peak = np.maximum(peak, np.abs(env.data.qvel[dofs]))
    # the servo tracks the limited target; allow its small overshoot
    assert np.all(peak <= 1.3 * JOINT_VEL_LIMIT), peak


def test_a_transient_success_is_not_counted(env):
    """The lid held open by the gripper, then let go: it falls shut. Success must hold with the
    arm still over the settling window at the end, not at the first step the check is true."""
    env.set_task("lid_open")
    env.reset(seed=0)
    env.set_joint("lid_hinge", 1.5)
    env.progress["pinched_max"] = 1.5
    env.data.qvel[env.model.joint("lid_hinge").dofadr[0]] = -0.02  # at rest for the predicate this instant
    assert env.success()
    assert not settle(env), "a lid falling shut during the settling window is not open"


@pytest.mark.parametrize("task", list(TASKS))
def test_expert_success_survives_holding_still_for_two_seconds(env, task):
    res = run_episode(env, ScriptedPolicy(model=env.model), task, seed=21)
    assert res.status == "success", res
    for _ in range(40):
        env.hold_step()
    assert env.success(), f"{task}: the expert's success did not last with the arm still"


@pytest.mark.parametrize("task", list(TASKS))
def test_non_expert_baselines_fail(env, task):
    policies = [DoNothing(), UniformRandom(seed=1, model=env.model), RandomWalk(seed=1, model=env.model),
                GripperNeverCloses(model=env.model), OffsetExpert((0.0, 0.0, 0.06), model=env.model)]
    for pol in policies:
        for seed in (31,):
            res = run_episode(env, pol, task, seed)
            assert res.status == "failure", (pol.name, seed, res)


@pytest.mark.parametrize("task", list(TASKS))
def test_every_offset_expert_of_a_task_misses(env, task):
    """The per-task offsets (aimed where the object is not, across the hand's approach) all fail; the
    benchmark runs them over 100 resets."""
    for offset in offsets_for(task):
        res = run_episode(env, OffsetExpert(offset, model=env.model), task, seed=32)
        assert res.status == "failure", (task, offset, res)


def test_lid_open_offsets_leave_out_the_approach_axis():
    assert (0.04, 0.0, 0.0) not in offsets_for("lid_open")  # beyond the bar is still a grasp
