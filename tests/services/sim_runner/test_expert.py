"""The scripted experts solve every task (here on a few seeds; 100 seeds in benchmarks/sim)."""

import pytest
from protoact_sim.expert import ScriptedPolicy
from protoact_sim.runner import run_episode
from protoact_sim.tasks import TASKS, WetLabEnv


@pytest.fixture(scope="module")
def env():
    e = WetLabEnv("tube_pickup", render=False)
    yield e
    e.close()


@pytest.mark.parametrize("task", list(TASKS))
def test_expert_succeeds(env, task):
    expert = ScriptedPolicy(model=env.model)
    results = [run_episode(env, expert, task, seed) for seed in (11, 12, 13)]
    assert [r.status for r in results] == ["success"] * 3, results


def test_expert_needs_a_task(env):
    from protoact_sim.errors import ObservationError

    expert = ScriptedPolicy(model=env.model)
    env.set_task("lid_open")
    obs = env.reset(seed=0)
    with pytest.raises(ObservationError, match="task"):
        expert.infer(obs)
