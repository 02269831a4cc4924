"""Scene files (Menagerie layout) and model loading."""

from __future__ import annotations

import os
from pathlib import Path

ASSETS = Path(__file__).parent / "assets"
SCENE_DIR = ASSETS / "wetlab"
SCENE_XML = SCENE_DIR / "scene.xml"

ARM_JOINTS = ("j1", "j2", "j3", "j4", "j5", "j6")
FINGER_JOINTS = ("finger_left", "finger_right")
FINGER_MAX = 0.045
CAMERAS = ("front", "wrist")


def ensure_gl() -> None:
    """Pick a headless GL backend before mujoco's renderer is first used."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    if os.environ["MUJOCO_GL"] == "osmesa":
        os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")


def list_scenes() -> list[Path]:
    """Every top-level scene file (scene*.xml) shipped with the service."""
    return sorted(ASSETS.glob("*/scene*.xml"))


def load_model(path: Path | str = SCENE_XML):
    import mujoco

    return mujoco.MjModel.from_xml_path(str(path))
