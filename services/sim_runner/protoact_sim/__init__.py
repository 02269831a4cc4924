"""ProtoAct sim_runner: MuJoCo wet-lab scene, five manipulation tasks, scripted experts,
LeRobot demonstrations/training, a policy server and the simulator client that drives it."""

__version__ = "0.1.0"
