"""`protoact-sim` command line: demo, train, serve, eval, runner, program."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Annotated

import typer

app = typer.Typer(add_completion=False, no_args_is_help=True, help="ProtoAct sim_runner")


def _fail(msg: str) -> None:
    typer.echo(f"error: {msg}", err=True)
    raise typer.Exit(2)


def _guard(fn):
    from .errors import SimError

    try:
        return fn()
    except SimError as exc:
        _fail(str(exc))
    except FileExistsError as exc:
        _fail(f"output exists: {exc}")


@app.command()
def demo(task: Annotated[str, typer.Option(help="task name or 'all'")],
         out: Annotated[Path, typer.Option(help="dataset folder (must not exist)")],
         episodes: Annotated[int, typer.Option(min=1)] = 30,
         repo_id: str = "protoact/sim_demos",
         seed: int = 0,
         augment: Annotated[bool, typer.Option(help="odd episodes get lighting + execution-speed augmentation")] = True,
         image_size: int = 96,
         cameras: Annotated[bool, typer.Option(help="record the two cameras (--no-cameras: state-only "
                                                "datasets, several times faster to record)")] = True):
    """Collect scripted demonstrations as a LeRobot dataset."""
    from .dataset import collect_demos

    if out.exists():
        _fail(f"{out} already exists; choose a new dataset folder")
    rep = _guard(lambda: collect_demos(task, episodes, out, repo_id, seed, augment, image_size, cameras=cameras))
    typer.echo(json.dumps({"dataset": str(out), "repo_id": repo_id, "kept": rep.kept,
                           "dropped_augmented": rep.dropped_augmented, "dropped_plain": rep.dropped_plain,
                           "frames": rep.frames}, indent=2))


@app.command()
def train(dataset: Annotated[Path, typer.Option()], out: Annotated[Path, typer.Option()],
          policy: Annotated[str, typer.Option(help="act | diffusion")] = "act",
          steps: Annotated[int, typer.Option(min=1)] = 2000,
          batch_size: int = 8, num_workers: int = 2, device: str | None = None,
          lr: float | None = None,
          inputs: Annotated[str, typer.Option(help="cameras: the two cameras + joint state (no object poses); "
                                              "state: joint + environment state; all: everything")] = "all",
          instruction: Annotated[bool, typer.Option(help="condition on the instruction text's MiniLM embedding "
                                                    "(multi-task datasets)")] = False,
          min_state_std: Annotated[float, typer.Option(help="floor for the normalisation std of the state "
                                                       "features (0: as recorded)")] = 0.01):
    """Train with LeRobot's own training code (CUDA when present unless --device says otherwise)."""
    from .settings import get_settings
    from .train import train as run_train

    dev = device or get_settings().resolve_device()
    ckpt = _guard(lambda: run_train(dataset, policy, steps, out, dev, batch_size, num_workers, lr=lr, inputs=inputs,
                                        min_state_std=min_state_std or None, instruction=instruction))
    typer.echo(f"checkpoint: {ckpt} (device {dev})")


@app.command()
def serve(policy: Annotated[str, typer.Option(help="checkpoint folder, folder of per-task checkpoints, or 'scripted'")],
          host: str = "127.0.0.1", port: int = 8100, device: str | None = None):
    """Start the policy server."""
    from .server import serve as run

    _guard(lambda: run(policy, host, port, device))


@app.command("eval")
def eval_cmd(server: Annotated[str, typer.Option(help="policy server URL, e.g. http://127.0.0.1:8100")],
             task: str = "all", episodes: Annotated[int, typer.Option(min=1)] = 100, seed: int = 0,
             out: Annotated[Path, typer.Option(help="results folder (table, results.json, videos)")] = Path("sim_eval"),
             videos: Annotated[int, typer.Option(help="videos per task")] = 1, fmt: str = "msgpack"):
    """Run the simulator client against a policy server and write a per-task success table."""
    from . import wire
    from .client import PolicyClient
    from .runner import evaluate, format_table
    from .settings import get_settings
    from .tasks import resolve_tasks

    def go():
        resolve_tasks(task)
        client = PolicyClient(server, get_settings().http_timeout_s, wire.JSON if fmt == "json" else wire.MSGPACK)
        md = client.metadata()
        res = evaluate(client, task, episodes, seed, out, videos, progress=True,
                       image_size=_image_size(md), spec=md["observation"])
        typer.echo(format_table(res["table"]))
        typer.echo(f"results: {out / 'results.json'}; videos: {', '.join(res['videos']) or 'none'}")

    _guard(go)


def _image_size(md: dict) -> int:
    for k, v in md["observation"].items():
        if k.startswith("observation.images."):
            return int(v["shape"][0])
    from .settings import get_settings

    return get_settings().image_size


@app.command()
def runner(host: str = "127.0.0.1", port: int = 8200):
    """Start the evaluation job service used by the main API/worker."""
    import uvicorn

    from .jobs import create_app

    uvicorn.run(create_app(), host=host, port=port, log_level="warning")


@app.command()
def program(file: Annotated[Path, typer.Argument(help="action program JSON")], seed: int = 0,
            video: Path | None = None,
            policy_server: Annotated[str | None, typer.Option(help="policy server that plays the five benchmark "
                                                              "tasks (default: the scripted expert)")] = None):
    """Execute a parsed action program in the scene and print the step report."""
    from .program import execute_program

    def go():
        try:
            prog = json.loads(file.read_text())
        except (OSError, ValueError) as exc:
            _fail(f"{file}: cannot read action program: {exc}")
        policy = None
        if policy_server:
            from .client import PolicyClient

            policy = PolicyClient(policy_server)
            policy.health()
        rep = execute_program(prog, seed=seed, video=video, policy=policy)
        typer.echo(json.dumps(rep, indent=2))

    _guard(go)


def main() -> None:
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    os.environ.setdefault("MUJOCO_GL", "egl")
    app()


if __name__ == "__main__":
    sys.exit(main())
