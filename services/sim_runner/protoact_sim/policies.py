"""Policies behind the server: a LeRobot `PreTrainedPolicy` loaded from a local checkpoint
(ACT, Diffusion; SmolVLA/pi0 from a checkpoint the user provides), a folder of per-task
checkpoints, or the scripted expert. All expose `spec`, `chunk_size`, `reset(task)`, `infer(obs)`."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .errors import ObservationError, PolicyLoadError
from .expert import ScriptedPolicy
from .spec import ENV_KEY, STATE_KEY, default_observation_spec
from .tasks import TASKS, get_task


def resolve_checkpoint(path: Path | str) -> Path:
    """A `pretrained_model` folder, or a LeRobot training output folder (uses its last checkpoint)."""
    p = Path(path)
    if not p.exists():
        raise PolicyLoadError(f"checkpoint folder {str(p)!r} does not exist")
    for cand in (p, p / "pretrained_model", p / "checkpoints" / "last" / "pretrained_model"):
        cfg = cand / "config.json"
        if cfg.is_file():
            try:
                data = json.loads(cfg.read_text())
            except ValueError:
                raise PolicyLoadError(f"{cfg} is not valid JSON, so {p} is not a policy checkpoint") from None
            if "type" not in data:
                raise PolicyLoadError(f"{cfg} has no policy 'type', so {p} is not a LeRobot policy checkpoint")
            if not any((cand / f).is_file() for f in ("model.safetensors", "pytorch_model.bin")):
                raise PolicyLoadError(f"{cand} has a config.json but no model.safetensors: not a policy checkpoint")
            return cand
    raise PolicyLoadError(f"{str(p)!r} is not a policy checkpoint: no config.json with a policy type found "
                          "(expected a LeRobot pretrained_model folder or a training output folder)")


class LeRobotPolicy:
    def __init__(self, path: Path | str, device: str = "cpu"):
        import torch  # noqa: F401
        from lerobot.configs.policies import PreTrainedConfig
        from lerobot.configs.types import FeatureType
        from lerobot.policies.factory import get_policy_class, make_pre_post_processors

        self.path = resolve_checkpoint(path)
        try:
            cfg = PreTrainedConfig.from_pretrained(str(self.path))
            cfg.device = device
            cls = get_policy_class(cfg.type)
            self.policy = cls.from_pretrained(str(self.path), config=cfg)
            self.policy.to(device)
            self.policy.eval()
            self.pre, self.post = make_pre_post_processors(
                cfg, pretrained_path=str(self.path),
                preprocessor_overrides={"device_processor": {"device": device}})
        except PolicyLoadError:
            raise
        except Exception as exc:
            raise PolicyLoadError(f"could not load a LeRobot policy from {self.path}: {exc}") from exc
        self.cfg = cfg
        self.device = device
        self.policy_type = cfg.type
        self.chunk_size = int(getattr(cfg, "n_action_steps", 1) or 1)
        spec = {}
        for key, feat in cfg.input_features.items():
            if feat.type == FeatureType.VISUAL:
                c, h, w = feat.shape
                spec[key] = {"dtype": "uint8", "shape": [h, w, c], "names": ["height", "width", "channel"],
                             "required": True}
            else:
                spec[key] = {"dtype": "float32", "shape": list(feat.shape), "required": True}
        spec["task"] = {"dtype": "string", "shape": [], "required": False}
        self.spec = spec

    def reset(self, task: str | None = None) -> None:
        if task is not None:
            get_task(task)
        self.policy.reset()
        for proc in (self.pre, self.post):
            if hasattr(proc, "reset"):
                proc.reset()

    def infer(self, obs: dict) -> np.ndarray:
        import torch

        batch = {}
        for key, feat in self.spec.items():
            if key == "task":
                continue
            arr = obs[key]
            t = torch.from_numpy(np.array(arr, copy=True))
            if feat["dtype"] == "uint8":
                t = t.permute(2, 0, 1).float() / 255.0
            batch[key] = t.unsqueeze(0)
        batch["task"] = [obs.get("task", "")]
        with torch.inference_mode():
            batch = self.pre(batch)
            if self.policy_type == "diffusion":
                from lerobot.policies.utils import populate_queues
                from lerobot.utils.constants import OBS_IMAGES

                b = {k: v for k, v in batch.items() if k.startswith("observation.") and v is not None}
                if self.policy.config.image_features:
                    b[OBS_IMAGES] = torch.stack([b[k] for k in self.policy.config.image_features], dim=-4)
                self.policy._queues = populate_queues(self.policy._queues, b)
                actions = self.policy.predict_action_chunk(b)
            else:
                actions = self.policy.predict_action_chunk(batch)[:, : self.chunk_size]
            actions = self.post(actions)
        out = actions.detach().to("cpu").float().numpy().reshape(-1, actions.shape[-1])
        return out.astype(np.float32)


class TaskRouter:
    """A folder with one checkpoint per task (sub-folders named after the tasks)."""

    policy_type = "per-task"

    def __init__(self, root: Path, device: str = "cpu"):
        self.policies = {}
        for name in TASKS:
            if (root / name).is_dir():
                self.policies[name] = LeRobotPolicy(root / name, device)
        if not self.policies:
            raise PolicyLoadError(f"{root} holds no per-task checkpoints")
        first = next(iter(self.policies.values()))
        self.policy_type = f"per-task:{first.policy_type}"
        self.chunk_size = first.chunk_size
        self.spec = first.spec
        self.task = None

    def reset(self, task: str | None = None) -> None:
        if task is None:
            raise ObservationError("this server holds one policy per task: POST /reset with a task")
        get_task(task)
        if task not in self.policies:
            raise PolicyLoadError(f"no checkpoint for task {task!r} (have: {', '.join(self.policies)})")
        self.task = task
        self.policies[task].reset(task)

    def infer(self, obs: dict) -> np.ndarray:
        if self.task is None:
            raise ObservationError("call /reset with a task before /infer")
        return self.policies[self.task].infer(obs)


class ScriptedServerPolicy(ScriptedPolicy):
    def __init__(self, chunk_size: int = 10, image_size: int = 96):
        super().__init__(chunk_size=chunk_size)
        self.spec = default_observation_spec(image_size, images=True, env_state=True, required_images=False)
        self.spec[STATE_KEY]["required"] = True
        self.spec[ENV_KEY]["required"] = True


def load_policy(spec: str, device: str = "cpu", chunk_size: int = 10, image_size: int = 96):
    if spec == "scripted":
        return ScriptedServerPolicy(chunk_size=chunk_size, image_size=image_size)
    root = Path(spec)
    if root.is_dir() and any((root / t).is_dir() for t in TASKS) and not (root / "config.json").exists():
        return TaskRouter(root, device)
    return LeRobotPolicy(root, device)
