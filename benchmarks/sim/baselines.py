"""Can a task be passed without doing it? Success of non-expert baselines beside the scripted
expert, per task over N seeded resets (default 100): do-nothing, uniform random actions, a random
walk, the expert with its gripper never closing, and experts aimed at offset object poses.
Targets: every non-expert baseline at most 2%, the expert at least 95%.

    MUJOCO_GL=egl .venv-sim/bin/python benchmarks/sim/baselines.py [--episodes 100] [--tasks all] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

NO_CAMERAS = {"observation.state": {}, "observation.environment_state": {}}


def run_one(name: str, task: str, episodes: int, seed: int) -> tuple[str, str, dict, float]:
    from protoact_sim.baselines import baseline_policies
    from protoact_sim.expert import ScriptedPolicy
    from protoact_sim.runner import evaluate

    policies = {p.name: p for p in baseline_policies(seed, task=task)}
    policies["expert"] = ScriptedPolicy()
    t0 = time.perf_counter()
    res = evaluate(policies[name], [task], episodes, seed, progress=False, spec=NO_CAMERAS)
    return name, task, res["table"][task], time.perf_counter() - t0


def main() -> None:
    from protoact_sim.baselines import baseline_policies
    from protoact_sim.tasks import resolve_tasks

    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--tasks", default="all")
    ap.add_argument("--policies", default="all", help="comma-separated baseline names (default: all + expert)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=2, help="worker processes")
    ap.add_argument("--json", default=None, help="results file; rows already in it are not run again")
    a = ap.parse_args()
    tasks = resolve_tasks(a.tasks)
    # the offset experts differ by task (protoact_sim.baselines.TASK_OFFSETS): a row per name, "-"
    # where a task has no such baseline
    per_task = {t: ["expert", *(p.name for p in baseline_policies(a.seed, task=t))] for t in tasks}
    names = list(dict.fromkeys(n for t in tasks for n in per_task[t]))
    if a.policies != "all":
        names = [n for n in names if n in a.policies.split(",")]
    t0 = time.perf_counter()
    done = {}
    if a.json and Path(a.json).is_file():
        prev = json.loads(Path(a.json).read_text())
        if prev.get("episodes") == a.episodes and prev.get("seed") == a.seed:
            done = {(r["policy"], r["task"]): r for r in prev["rows"]}
    units = [(n, t) for n in names for t in tasks if n in per_task[t] and (n, t) not in done]
    with ProcessPoolExecutor(a.jobs) as pool:
        futures = [pool.submit(run_one, n, t, a.episodes, a.seed) for n, t in units]
        for fut in futures:
            name, task, row, wall = fut.result()
            done[(name, task)] = {"policy": name, "task": task, **row, "wall_s": round(wall, 1)}
            print(f"  {name} / {task}: {row['success']}/{row['episodes']} ({wall:.0f}s)", flush=True)
            if a.json:
                Path(a.json).write_text(json.dumps({"episodes": a.episodes, "seed": a.seed,
                                                    "rows": list(done.values())}, indent=1))
    print(f"\nsuccess rate over {a.episodes} seeded resets per task (seed {a.seed}); "
          f"targets: expert >= 95%, every other row <= 2%\n")
    print("| policy | " + " | ".join(tasks) + " | meets target |")
    print("|---|" + "---|" * (len(tasks) + 1))
    ok_all = True
    for name in names:
        rates = [done[(name, t)]["success_rate"] if (name, t) in done and name in per_task[t] else None for t in tasks]
        given = [r for r in rates if r is not None]
        ok = all(r >= 0.95 for r in given) if name == "expert" else all(r <= 0.02 for r in given)
        ok_all &= ok
        print(f"| {name} | " + " | ".join("-" if r is None else f"{100 * r:.0f}%" for r in rates) + f" | {'yes' if ok else 'NO'} |")
    errors = {n: sum(done[(n, t)]["error"] for t in tasks if (n, t) in done and n in per_task[t]) for n in names}
    print(f"\nerrored episodes: {errors}")
    print(f"all targets met: {ok_all}; wall time {time.perf_counter() - t0:.0f}s")


if __name__ == "__main__":
    main()
