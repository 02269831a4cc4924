"""Observation and action specs, and validation of incoming observations against them."""

from __future__ import annotations

import numpy as np

from .errors import ObservationError
from .scene import CAMERAS
from .tasks import ACTION_NAMES, ENV_STATE_NAMES, FPS, STATE_NAMES

STATE_KEY = "observation.state"
ENV_KEY = "observation.environment_state"


def image_key(cam: str) -> str:
    return f"observation.images.{cam}"


def default_observation_spec(image_size: int = 96, images: bool = True, env_state: bool = True,
                             required_images: bool = True) -> dict:
    spec = {STATE_KEY: {"dtype": "float32", "shape": [len(STATE_NAMES)], "names": STATE_NAMES, "required": True}}
    if env_state:
        spec[ENV_KEY] = {"dtype": "float32", "shape": [len(ENV_STATE_NAMES)], "names": ENV_STATE_NAMES,
                         "required": True}
    if images:
        for cam in CAMERAS:
            spec[image_key(cam)] = {"dtype": "uint8", "shape": [image_size, image_size, 3],
                                    "names": ["height", "width", "channel"], "required": required_images}
    spec["task"] = {"dtype": "string", "shape": [], "required": False}
    return spec


def known_feature_names(key: str, size: int) -> list[str]:
    """Names for this scene's features when a checkpoint did not record them."""
    if key == STATE_KEY and size == len(STATE_NAMES):
        return list(STATE_NAMES)
    if key == ENV_KEY and size == len(ENV_STATE_NAMES):
        return list(ENV_STATE_NAMES)
    return [f"{key.rsplit('.', 1)[-1]}_{i}" for i in range(size)]


ACTION_SPEC = {"dtype": "float32", "shape": [len(ACTION_NAMES)], "names": ACTION_NAMES}


def validate_observation(obs, spec: dict) -> dict:
    """Returns the observation with arrays of exactly the spec's dtype and shape; raises
    ObservationError naming the first problem."""
    if not isinstance(obs, dict):
        raise ObservationError("observation must be an object mapping feature names to values")
    out = {}
    for key, feat in spec.items():
        if key not in obs:
            if feat.get("required", True):
                raise ObservationError(f"missing observation feature {key!r}")
            continue
        val = obs[key]
        if feat["dtype"] == "string":
            if not isinstance(val, str):
                raise ObservationError(f"{key!r} must be a string")
            out[key] = val
            continue
        if isinstance(val, list):
            try:
                arr = np.asarray(val)
            except Exception:
                raise ObservationError(f"{key!r} is not a rectangular array") from None
            if arr.dtype == object:
                raise ObservationError(f"{key!r} is not a rectangular numeric array")
            if feat["dtype"] == "uint8":
                if arr.size and (arr.dtype.kind not in "iu" or arr.min() < 0 or arr.max() > 255):
                    raise ObservationError(f"{key!r} must hold integers 0..255 (dtype uint8)")
            elif arr.dtype.kind not in "iuf":
                raise ObservationError(f"{key!r} must be numeric")
            arr = arr.astype(feat["dtype"])
        elif isinstance(val, np.ndarray):
            arr = val
            if str(arr.dtype) != feat["dtype"]:
                raise ObservationError(f"{key!r} has dtype {arr.dtype}, expected {feat['dtype']}")
        else:
            raise ObservationError(f"{key!r} must be an array")
        if list(arr.shape) != list(feat["shape"]):
            raise ObservationError(f"{key!r} has shape {list(arr.shape)}, expected {feat['shape']}")
        if arr.dtype.kind == "f" and not np.all(np.isfinite(arr)):
            raise ObservationError(f"{key!r} contains NaN or infinite values")
        out[key] = arr
    unknown = set(obs) - set(spec)
    for k in unknown:  # extra features are passed through untouched only if they are strings
        if isinstance(obs[k], str):
            out[k] = obs[k]
    return out


def metadata(policy_type: str, chunk_size: int, observation_spec: dict, extra: dict | None = None) -> dict:
    md = {"policy_type": policy_type, "chunk_size": chunk_size, "fps": FPS,
          "observation": observation_spec, "action": ACTION_SPEC}
    md.update(extra or {})
    return md
