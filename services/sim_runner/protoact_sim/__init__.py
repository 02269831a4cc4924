"""ProtoAct sim_runner: MuJoCo wet-lab scene, five manipulation tasks, scripted experts,
LeRobot demonstrations/training, a policy server and the simulator client that drives it.

Importing the package registers the five tasks as Gymnasium environments
(`protoact_sim/TubePickup-v0`, ...; see `protoact_sim.gym_env`), as gym-aloha does."""

__version__ = "0.2.0"


def _register_gym_envs() -> None:
    try:
        import gymnasium  # noqa: F401
    except ImportError:  # gymnasium is optional for everything else
        return
    from .gym_env import register_envs

    register_envs()


_register_gym_envs()
