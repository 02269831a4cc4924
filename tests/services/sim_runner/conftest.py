"""sim_runner tests run in the sim environment (.venv-sim); they skip cleanly elsewhere."""

from __future__ import annotations

import os
import sys

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("WANDB_MODE", "disabled")

try:
    import mujoco  # noqa: F401
    import protoact_sim  # noqa: F401
except Exception as exc:
    collect_ignore_glob = ["test_*.py"]
    print(f"sim_runner tests skipped: mujoco/protoact_sim not importable here ({exc}); "
          "run them with .venv-sim/bin/python -m pytest tests/services/sim_runner", file=sys.stderr)


from sim_helpers import ThreadServer


@pytest.fixture(scope="session")
def scripted_server():
    from protoact_sim.policies import load_policy
    from protoact_sim.server import create_app

    with ThreadServer(create_app(load_policy("scripted"), name="scripted")) as srv:
        yield srv
