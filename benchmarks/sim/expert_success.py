"""Scripted-expert success over N seeded resets per task (default 100).

    .venv-sim/bin/python benchmarks/sim/expert_success.py [--episodes 100] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import time

from protoact_sim.expert import ScriptedPolicy
from protoact_sim.runner import evaluate, format_table


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--tasks", default="all")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    t0 = time.perf_counter()
    # in-process expert, no cameras (the predicate is computed from simulator state)
    spec = {"observation.state": {}, "observation.environment_state": {}}
    res = evaluate(ScriptedPolicy(), a.tasks, a.episodes, a.seed, progress=True, spec=spec)
    dt = time.perf_counter() - t0
    print(format_table(res["table"]))
    worst = min(r["success_rate"] for r in res["table"].values())
    print(f"episodes per task: {a.episodes}; lowest task success rate {100 * worst:.1f}% "
          f"(target >= 95%); wall time {dt:.1f}s")
    fails = [e for e in res["episodes"] if e["status"] != "success"]
    for e in fails[:20]:
        print("  not successful:", e)
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"table": res["table"], "episodes": a.episodes, "wall_s": dt}, f, indent=2)


if __name__ == "__main__":
    main()
