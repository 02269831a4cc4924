"""How much of the annotated action programs runs physically in the scene: every program under
examples/ (or --programs DIR) executed step by step, counting physical / symbolic / unsupported
steps, physical steps that succeeded, and substitutions. The five benchmark tasks are played by
the scripted expert, or by a policy server (--policy-server URL, e.g. per-task checkpoints).

    MUJOCO_GL=egl .venv-sim/bin/python benchmarks/sim/programs.py [--programs examples] [--policy-server URL] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    from protoact_sim.program import execute_program

    ap = argparse.ArgumentParser()
    ap.add_argument("--programs", default=str(ROOT / "examples"))
    ap.add_argument("--policy-server", default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    policy = None
    if a.policy_server:
        from protoact_sim.client import PolicyClient

        policy = PolicyClient(a.policy_server)
    files = sorted(Path(a.programs).glob("*/action_function_annotation.json"))
    totals = {"total": 0, "program_steps": 0, "replayed_by_repeat": 0, "physical": 0, "symbolic": 0,
              "unsupported": 0, "physical_succeeded": 0, "substitutions": 0, "physical_without_substitution": 0}
    rows, unsupported, failed, physical_by = [], {}, {}, {}
    t0 = time.perf_counter()
    print("| program | steps | physical | succeeded | symbolic | unsupported | substitutions |")
    print("|---|---|---|---|---|---|---|")
    for f in files:
        rep = execute_program(json.loads(f.read_text()), seed=a.seed, policy=policy)
        plain = sum(s["mode"] == "physical" and "substitution" not in s for s in rep["steps"])
        for k in totals:
            totals[k] += plain if k == "physical_without_substitution" else rep[k]
        for s in rep["steps"]:
            if s["mode"] == "unsupported":
                unsupported[s["action"]] = unsupported.get(s["action"], 0) + 1
            if s["mode"] == "physical":
                ok = physical_by.setdefault(s["action"], [0, 0])
                ok[0] += s["status"] == "succeeded"
                ok[1] += 1
            if s["mode"] == "physical" and s["status"] == "failed":
                why = s.get("detail") or "failed"
                failed[why] = failed.get(why, 0) + 1
        rows.append({"program": f.parent.name, **{k: rep[k] for k in totals if k in rep},
                     "physical_without_substitution": plain, "steps": rep["steps"]})
        print(f"| {f.parent.name} | {rep['total']} | {rep['physical']} | {rep['physical_succeeded']} | "
              f"{rep['symbolic']} | {rep['unsupported']} | {rep['substitutions']} |", flush=True)
    n = max(1, totals["total"])
    print(f"\nall {len(files)} programs: {totals['total']} steps run ({totals['program_steps']} in the programs; "
          f"each expanded repeat is replaced by the {totals['replayed_by_repeat']} steps it replays); physical {totals['physical']} "
          f"({100 * totals['physical'] / n:.0f}%; target >= 50%), of which succeeded {totals['physical_succeeded']} "
          f"and {totals['physical_without_substitution']} without a substitution; symbolic {totals['symbolic']}; "
          f"unsupported {totals['unsupported']}; played by {'the policy' if policy else 'the scripted expert'}; "
          f"wall {time.perf_counter() - t0:.0f}s")
    print("unsupported steps by primitive:", dict(sorted(unsupported.items(), key=lambda kv: -kv[1])))
    print("physical steps by primitive (succeeded/attempted):",
          {k: f"{v[0]}/{v[1]}" for k, v in sorted(physical_by.items(), key=lambda kv: -kv[1][1])})
    print("failed physical steps by reason:", dict(sorted(failed.items(), key=lambda kv: -kv[1])))
    if a.json:
        Path(a.json).write_text(json.dumps({"totals": totals, "programs": rows}, indent=1))


if __name__ == "__main__":
    main()
