"""Training with LeRobot's own training code (`lerobot.scripts.lerobot_train`, LeRobot 0.4.4).

No hub downloads: pretrained vision backbones are disabled, HF_HUB_OFFLINE=1."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

from .errors import SimError
from .policies import FEATURES_FILE
from .spec import ENV_KEY

POLICY_ARGS = {
    # Small enough to train on CPU; the vision backbone is a ResNet18 trained from scratch.
    "act": ["--policy.type=act", "--policy.pretrained_backbone_weights=null", "--policy.chunk_size=20",
            "--policy.n_action_steps=10", "--policy.dim_model=256", "--policy.dim_feedforward=1024",
            "--policy.n_encoder_layers=2", "--policy.kl_weight=10",
            # LeRobot's ACT defaults (1e-5) assume a pretrained backbone and long runs
            "--policy.optimizer_lr=1e-4", "--policy.optimizer_lr_backbone=1e-4"],
    "diffusion": ["--policy.type=diffusion", "--policy.pretrained_backbone_weights=null", "--policy.horizon=16",
                  "--policy.n_action_steps=8",
                  # one observation per chunk: the client sends an observation each time it asks for
                  # a chunk, so a 2-frame history would be n_action_steps apart at inference but one
                  # control step apart in training
                  "--policy.n_obs_steps=1", "--policy.down_dims=[128,256,512]",
                  "--policy.noise_scheduler_type=DDIM", "--policy.num_inference_steps=10",
                  ],  # crop_shape is set from the dataset's image size (7/8 of it)
}


# Without cameras the inputs are a few state tokens: a smaller transformer and no VAE (the
# scripted demonstrations are unimodal) train several times faster on CPU.
STATE_ONLY_ARGS = {
    "act": ["--policy.dim_model=128", "--policy.dim_feedforward=512", "--policy.use_vae=false"],
    "diffusion": [],
}


# LeRobot's ACT and Diffusion configs normalise VISUAL, STATE and ACTION features only, which
# leaves `observation.environment_state` (FeatureType.ENV) raw: object positions that vary by a
# few centimetres around 0.4 m then look constant to the network, and the policy replays the mean
# trajectory whatever the object pose. Normalise ENV like STATE.
NORMALIZATION_ARG = ('--policy.normalization_mapping={"VISUAL": "MEAN_STD", "STATE": "MEAN_STD", '
                     '"ENV": "MEAN_STD", "ACTION": "MEAN_STD"}')


def _merge(args: list[str], overrides: list[str]) -> list[str]:
    keys = {o.split("=", 1)[0] for o in overrides}
    return [a for a in args if a.split("=", 1)[0] not in keys] + overrides


def dataset_repo_id(root: Path) -> str:
    info = root / "meta" / "info.json"
    if not info.is_file():
        raise SimError(f"{root} is not a LeRobot dataset (no meta/info.json)")
    return "protoact/" + root.resolve().name


def train_command(dataset: Path, policy: str, steps: int, out: Path, device: str, batch_size: int = 8,
                  num_workers: int = 2, extra: list[str] | None = None, lr: float | None = None,
                  state_only: bool = False) -> list[str]:
    if policy not in POLICY_ARGS:
        raise SimError(f"unknown policy {policy!r}; choose one of: {', '.join(POLICY_ARGS)}")
    dataset = Path(dataset)
    args = [*POLICY_ARGS[policy], NORMALIZATION_ARG]
    if policy == "diffusion":
        info = json.loads((dataset / "meta" / "info.json").read_text())
        sizes = [f["shape"][0] for k, f in info["features"].items() if k.startswith("observation.images.")]
        if sizes:
            c = int(min(sizes) * 7 // 8)
            args.append(f"--policy.crop_shape=[{c},{c}]")
    cmd = [sys.executable, "-m", "lerobot.scripts.lerobot_train",
           f"--dataset.repo_id={dataset_repo_id(dataset)}", f"--dataset.root={dataset}",
           *_merge(args, STATE_ONLY_ARGS[policy] if state_only else []), f"--policy.device={device}", "--policy.push_to_hub=false",
           f"--output_dir={out}", f"--steps={steps}", f"--batch_size={batch_size}",
           f"--num_workers={num_workers}", f"--save_freq={max(1, steps)}", f"--log_freq={max(1, min(100, steps))}",
           "--wandb.enable=false", "--eval_freq=0", "--seed=1000"]
    if lr is not None:
        cmd.append(f"--policy.optimizer_lr={lr}")
        if policy == "act":
            cmd.append(f"--policy.optimizer_lr_backbone={lr}")
    return cmd + list(extra or [])


def derived_dataset(dataset: Path, dest: Path, inputs: str, instruction: bool = False) -> Path:
    """A copy of `dataset` holding only what the policy may see, made with LeRobot's own dataset
    tools (`lerobot.datasets.dataset_tools`):
    - "state": joint state + environment state (object poses), no cameras;
    - "cameras": the two cameras + joint state, no object poses (what a real robot has);
    - "all": everything recorded.
    With `instruction`, `observation.environment_state` becomes the MiniLM embedding of each
    frame's instruction text (a multi-task policy's conditioning; see `instruction.py`)."""
    import shutil

    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    from lerobot.datasets.dataset_tools import add_features, remove_feature
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    src = LeRobotDataset(dataset_repo_id(dataset), root=dataset)
    cams = [k for k in src.meta.features if k.startswith("observation.images.")]
    drop = {"state": cams, "cameras": [ENV_KEY], "all": []}[inputs]
    # with an instruction, the object poses the policy may read stay in front of the embedding
    keep_env = instruction and ENV_KEY in src.meta.features and ENV_KEY not in drop
    if instruction and ENV_KEY not in drop:
        drop = [*drop, ENV_KEY]
    drop = [k for k in drop if k in src.meta.features]
    if not drop and not instruction:
        return dataset
    if dest.exists():
        shutil.rmtree(dest)
    if not instruction:
        remove_feature(src, drop, output_dir=dest, repo_id="protoact/" + dest.name)
        return dest
    stage = dest.parent / f"{dest.name}_without"
    if stage.exists():
        shutil.rmtree(stage)
    without = remove_feature(src, drop, output_dir=stage, repo_id="protoact/" + stage.name)
    import numpy as np

    from .instruction import EMBEDDING_DIM, embed_instruction, embedding_names

    tasks = without.meta.tasks  # DataFrame: task text (index) -> task_index
    by_index = {int(row.task_index): embed_instruction(str(text)) for text, row in tasks.iterrows()}
    env_names = list(src.meta.features[ENV_KEY]["names"]) if keep_env else []
    poses = _feature_column(src, ENV_KEY) if keep_env else None
    task_index = _feature_column(src, "task_index")

    def conditioned(row, _episode, _frame):
        emb = by_index[int(row["task_index"])]
        return np.concatenate([poses[int(row["index"])], emb]).astype(np.float32) if keep_env else emb

    info = {"dtype": "float32", "shape": [len(env_names) + EMBEDDING_DIM], "names": env_names + embedding_names()}
    add_features(without, {ENV_KEY: (conditioned, info)}, output_dir=dest, repo_id="protoact/" + dest.name)
    shutil.rmtree(stage)
    # LeRobot does not compute stats for added features; the embedding's are those of the
    # frames' instructions, weighted by how many frames each instruction has.
    stats_path = dest / "meta" / "stats.json"
    stats = json.loads(stats_path.read_text())
    embs = np.stack([by_index[int(i)] for i in task_index]).astype(np.float64)
    rows = np.concatenate([poses.astype(np.float64), embs], axis=1) if keep_env else embs
    stats[ENV_KEY] = {"mean": rows.mean(0).tolist(), "std": rows.std(0).tolist(), "min": rows.min(0).tolist(),
                      "max": rows.max(0).tolist(), "count": [len(rows)]}
    stats_path.write_text(json.dumps(stats, indent=4))
    return dest


def _feature_column(ds, key: str):
    """One feature of every frame of a LeRobot dataset, in global frame-index order."""
    import numpy as np
    import pandas as pd

    parts = [pd.read_parquet(f, columns=["index", key]) for f in sorted((ds.root / "data").glob("*/*.parquet"))]
    df = pd.concat(parts).sort_values("index")
    if not (df["index"].to_numpy() == np.arange(len(df))).all():
        raise SimError(f"{ds.root}: frame indices are not 0..N-1")
    return np.stack(df[key].to_numpy()) if df[key].dtype == object else df[key].to_numpy()


def write_feature_names(dataset: Path, ckpt: Path) -> None:
    """The dataset's feature names beside the checkpoint, for the server's /metadata."""
    info = json.loads((Path(dataset) / "meta" / "info.json").read_text())
    feats = {k: {"shape": v.get("shape"), "names": v.get("names")} for k, v in info["features"].items()
             if k.startswith("observation.") or k == "action"}
    (Path(ckpt) / FEATURES_FILE).write_text(json.dumps(feats, indent=1))


# Features that barely move across the demonstrations (a resting tube's height, the centrifuge
# hinge, a closed lid's angle) have stds of 1e-5..1e-4; mean/std normalisation blows their
# simulator noise up to O(1) values that differ per episode, so a policy can memorise each
# demonstration by that fingerprint instead of reading the object poses, and then replays some
# other episode's trajectory at evaluation. A floor of 1 cm / 0.01 rad keeps them near zero.
MIN_STATE_STD = 0.01
FLOORED_FEATURES = ("observation.state", "observation.environment_state")


def floor_state_std(stats_path: Path, floor: float = MIN_STATE_STD) -> dict[str, int]:
    """Raises the std of the state features in a LeRobot stats.json to at least `floor`;
    returns how many dimensions were raised per feature."""
    stats = json.loads(stats_path.read_text())
    raised = {}
    for key in FLOORED_FEATURES:
        if key in stats and "std" in stats[key]:
            std = stats[key]["std"]
            raised[key] = sum(1 for v in std if v < floor)
            stats[key]["std"] = [max(float(v), floor) for v in std]
    stats_path.write_text(json.dumps(stats, indent=4))
    return raised


def dataset_with_std_floor(dataset: Path, dest: Path, floor: float = MIN_STATE_STD) -> Path:
    """A view of `dataset` for training: its own copy of `meta/` (with floored stds), the data
    and image folders linked, so the user's dataset is left as recorded."""
    import shutil

    dataset, dest = Path(dataset).resolve(), Path(dest)
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    for entry in dataset.iterdir():
        if entry.name == "meta":
            shutil.copytree(entry, dest / "meta")
        else:
            (dest / entry.name).symlink_to(entry, target_is_directory=entry.is_dir())
    floor_state_std(dest / "meta" / "stats.json", floor)
    return dest


INPUTS = ("all", "state", "cameras")


def train(dataset: Path, policy: str, steps: int, out: Path, device: str, batch_size: int = 8,
          num_workers: int = 2, extra: list[str] | None = None, lr: float | None = None,
          inputs: str = "all", min_state_std: float | None = MIN_STATE_STD, instruction: bool = False) -> Path:
    """`inputs`: "all" (cameras + joint state + environment state), "state" (no cameras) or
    "cameras" (cameras + joint state, no object poses). `instruction`: condition on the
    instruction text's embedding (multi-task). `min_state_std`: floor for the normalisation std
    of the state features (None: as recorded)."""
    out = Path(out)
    if inputs not in INPUTS:
        raise SimError(f"inputs must be one of {', '.join(INPUTS)}, not {inputs!r}")
    if out.exists() and any(out.iterdir()):
        raise SimError(f"output folder {out} exists and is not empty")
    if out.exists():
        out.rmdir()
    dataset = Path(dataset)
    dataset_repo_id(dataset)
    derived = out.parent / f"{out.name}_{inputs}{'_instruction' if instruction else ''}_dataset"
    dataset = derived_dataset(dataset, derived, inputs, instruction)
    if min_state_std:
        if dataset == derived:  # already our own copy
            floor_state_std(derived / "meta" / "stats.json", min_state_std)
        else:
            dataset = dataset_with_std_floor(dataset, out.parent / f"{out.name}_train_dataset", min_state_std)
    cmd = train_command(dataset, policy, steps, out, device, batch_size, num_workers, extra, lr,
                        state_only=inputs == "state")
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "WANDB_MODE": "disabled", "TOKENIZERS_PARALLELISM": "false"}
    if device == "cpu":
        # On a small, shared CPU one intra-op thread was 5-6x faster than two for these models
        # (thread oversubscription); PROTOACT_SIM_TRAIN_THREADS overrides.
        env["OMP_NUM_THREADS"] = os.environ.get("PROTOACT_SIM_TRAIN_THREADS", "1")
    t0 = time.time()
    proc = subprocess.run(cmd, env=env)
    if proc.returncode != 0:
        raise SimError(f"LeRobot training failed (exit {proc.returncode}); command: {' '.join(cmd)}")
    ckpt = out / "checkpoints" / "last" / "pretrained_model"
    if not (ckpt / "config.json").is_file():
        raise SimError(f"training finished but no checkpoint at {ckpt}")
    write_feature_names(dataset, ckpt)
    (out / "protoact_train.json").write_text(json.dumps({
        "command": cmd, "checkpoint": str(ckpt), "device": device, "inputs": inputs, "instruction": instruction,
        "steps": steps, "batch_size": batch_size, "train_seconds": round(time.time() - t0, 1)}, indent=2))
    return ckpt
