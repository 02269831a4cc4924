"""Policies behind the server: a LeRobot `PreTrainedPolicy` loaded from a local checkpoint
(ACT, Diffusion; SmolVLA/pi0 from a checkpoint the user provides), a folder of per-task
checkpoints, or the scripted expert. All expose `spec`, `chunk_size`, `policy_type` and
`session()`: a fresh per-client state (task, plan, observation queues) with `reset(task)`,
`infer(obs)` and `done`, sharing the loaded weights. The server keeps one session per client, so
two evaluations at once cannot interfere. `reset(task)`/`infer(obs)` on the policy itself use a
default session (in-process use)."""

from __future__ import annotations

import json
import threading
from pathlib import Path

import numpy as np

from .errors import ObservationError, PolicyLoadError
from .expert import ScriptedPolicy
from .instruction import INSTRUCTION_FEATURE_PREFIX
from .spec import ENV_KEY, STATE_KEY, default_observation_spec, known_feature_names
from .tasks import TASKS, task_for

FEATURES_FILE = "protoact_features.json"  # the dataset's feature names, written beside the checkpoint by train


class DefaultSession:
    """`reset`/`infer`/`done` on a policy object itself go to one default session."""

    _default = None

    def _session(self):
        if self._default is None:
            self._default = self.session()
        return self._default

    def reset(self, task: str | None = None) -> None:
        self._session().reset(task)

    def infer(self, obs: dict) -> np.ndarray:
        return self._session().infer(obs)

    @property
    def done(self) -> bool:
        return bool(getattr(self._session(), "done", False))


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


class LeRobotPolicy(DefaultSession):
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
        self.lock = threading.Lock()  # one forward pass at a time; sessions only hold state
        names = _recorded_names(self.path)
        spec = {}
        for key, feat in cfg.input_features.items():
            if feat.type == FeatureType.VISUAL:
                c, h, w = feat.shape
                spec[key] = {"dtype": "uint8", "shape": [h, w, c], "names": ["height", "width", "channel"],
                             "required": True}
            else:
                spec[key] = {"dtype": "float32", "shape": list(feat.shape),
                             "names": names.get(key) or known_feature_names(key, feat.shape[0]),
                             "required": True}
        # A multi-task checkpoint has the instruction's embedding as (the tail of) the environment
        # state; the server computes it from the `task` text, so clients send the text (and the
        # object poses, if the policy reads them), never the vector.
        self.instruction_embedding = _instruction_embedding_feature(names)
        self.env_names_sent = None
        if self.instruction_embedding:
            sent = [n for n in names[ENV_KEY] if not str(n).startswith(INSTRUCTION_FEATURE_PREFIX)]
            if sent:
                spec[ENV_KEY] = {**spec[ENV_KEY], "shape": [len(sent)], "names": sent}
                self.env_names_sent = sent
            else:
                spec.pop(ENV_KEY, None)
        spec["task"] = {"dtype": "string", "shape": [], "required": bool(self.instruction_embedding)}
        self.spec = spec

    def session(self) -> _LeRobotSession:
        return _LeRobotSession(self)

    def forward(self, obs: dict, queues):
        """One action chunk for `obs`; `queues` is the session's observation history (Diffusion)."""
        import torch

        batch = {}
        for key, feat in self.spec.items():
            if key == "task":
                continue
            t = torch.from_numpy(np.array(obs[key], copy=True))
            if feat["dtype"] == "uint8":
                t = t.permute(2, 0, 1).float() / 255.0
            batch[key] = t.unsqueeze(0)
        text = obs.get("task", "")
        if self.instruction_embedding:
            from .instruction import embed_instruction

            emb = torch.from_numpy(embed_instruction(text)).unsqueeze(0)
            batch[ENV_KEY] = torch.cat([batch[ENV_KEY], emb], dim=1) if self.env_names_sent else emb
        batch["task"] = [text]
        with self.lock, torch.inference_mode():
            batch = self.pre(batch)
            if self.policy_type == "diffusion":
                from lerobot.policies.utils import populate_queues
                from lerobot.utils.constants import OBS_IMAGES

                b = {k: v for k, v in batch.items() if k.startswith("observation.") and v is not None}
                if self.policy.config.image_features:
                    b[OBS_IMAGES] = torch.stack([b[k] for k in self.policy.config.image_features], dim=-4)
                self.policy._queues = populate_queues(queues, b)
                queues = self.policy._queues
                actions = self.policy.predict_action_chunk(b)
            else:
                actions = self.policy.predict_action_chunk(batch)[:, : self.chunk_size]
            actions = self.post(actions)
        out = actions.detach().to("cpu").float().numpy().reshape(-1, actions.shape[-1])
        return out.astype(np.float32), queues

    def fresh_queues(self):
        with self.lock:
            self.policy.reset()
            return getattr(self.policy, "_queues", None)


class _LeRobotSession:
    done = False  # learned policies run to the time limit

    def __init__(self, owner: LeRobotPolicy):
        self.owner = owner
        self.queues = owner.fresh_queues()

    def reset(self, task: str | None = None) -> None:
        if task is not None:
            task_for(task)
        self.queues = self.owner.fresh_queues()

    def infer(self, obs: dict) -> np.ndarray:
        actions, self.queues = self.owner.forward(obs, self.queues)
        return actions


def _recorded_names(ckpt: Path) -> dict:
    for folder in (ckpt, ckpt.parent, ckpt.parent.parent.parent):
        f = folder / FEATURES_FILE
        if f.is_file():
            try:
                return {k: v.get("names") for k, v in json.loads(f.read_text()).items() if isinstance(v, dict)}
            except ValueError:
                return {}
    return {}


def _instruction_embedding_feature(names: dict) -> str | None:
    n = names.get(ENV_KEY) or []
    return ENV_KEY if any(str(x).startswith(INSTRUCTION_FEATURE_PREFIX) for x in n) else None


class TaskRouter(DefaultSession):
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

    def session(self) -> _RouterSession:
        return _RouterSession(self)


class _RouterSession:
    done = False

    def __init__(self, router: TaskRouter):
        self.router = router
        self.task = None
        self.sessions = {}

    def reset(self, task: str | None = None) -> None:
        if task is None:
            raise ObservationError("this server holds one policy per task: reset with a task")
        task = task_for(task)
        if task not in self.router.policies:
            raise PolicyLoadError(f"no checkpoint for task {task!r} (have: {', '.join(self.router.policies)})")
        self.task = task
        if task not in self.sessions:
            self.sessions[task] = self.router.policies[task].session()
        self.sessions[task].reset(task)

    def infer(self, obs: dict) -> np.ndarray:
        if self.task is None:
            raise ObservationError("reset with a task before inferring")
        return self.sessions[self.task].infer(obs)


class ScriptedServerPolicy(DefaultSession):
    policy_type = "scripted"

    def __init__(self, chunk_size: int = 10, image_size: int = 96):
        from .scene import load_model

        self.chunk_size = chunk_size
        self.model = load_model()
        self.spec = default_observation_spec(image_size, images=True, env_state=True, required_images=False)
        self.spec[STATE_KEY]["required"] = True
        self.spec[ENV_KEY]["required"] = True

    def session(self) -> ScriptedPolicy:
        return _ScriptedSession(chunk_size=self.chunk_size, model=self.model)


class _ScriptedSession(ScriptedPolicy):
    def reset(self, task: str | None = None, speed: float | None = None) -> None:
        super().reset(task_for(task) if task is not None else None, speed)


def load_policy(spec: str, device: str = "cpu", chunk_size: int = 10, image_size: int = 96):
    if spec == "scripted":
        return ScriptedServerPolicy(chunk_size=chunk_size, image_size=image_size)
    root = Path(spec)
    if root.is_dir() and any((root / t).is_dir() for t in TASKS) and not (root / "config.json").exists():
        return TaskRouter(root, device)
    return LeRobotPolicy(root, device)
