#!/usr/bin/env bash
# Long run (not CI; INPUTS=all trains on the cameras too, ~2 s/step on 2 CPU cores): scripted demos -> one LeRobot policy per task -> evaluation over HTTP beside
# the scripted expert. Usage: WORK=/tmp/sim_work STEPS=2000 DEMOS=30 EPISODES=100 POLICY=act \
#   bash benchmarks/sim/train_eval.sh [task ...]
# Reported in services/sim_runner/STATUS.md: the defaults (30 demos, 1500 steps, state inputs), and
# DEMOS=120 STEPS=4000 for the two dish tasks.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BIN="${SIM_VENV:-$ROOT/.venv-sim}/bin"
WORK="${WORK:-/tmp/sim_work}"; STEPS="${STEPS:-1500}"; DEMOS="${DEMOS:-30}"; EPISODES="${EPISODES:-100}"
POLICY="${POLICY:-act}"; BATCH="${BATCH:-32}"; INPUTS="${INPUTS:-state}"  # state: no cameras (CPU-feasible)
TASKS=("$@"); [ ${#TASKS[@]} -eq 0 ] && TASKS=(tube_pickup lid_open lid_close dish_takeout dish_place)
export MUJOCO_GL="${MUJOCO_GL:-egl}" HF_HUB_OFFLINE=1
mkdir -p "$WORK/demos" "$WORK/ckpt_$POLICY"
for t in "${TASKS[@]}"; do
  [ -d "$WORK/demos/$t" ] || "$BIN/protoact-sim" demo --task "$t" --episodes "$DEMOS" --out "$WORK/demos/$t" --repo-id "protoact/$t" --seed 1
  [ -d "$WORK/ckpt_$POLICY/$t" ] || "$BIN/protoact-sim" train --dataset "$WORK/demos/$t" --policy "$POLICY" \
      --steps "$STEPS" --batch-size "$BATCH" --num-workers 0 --inputs "$INPUTS" --out "$WORK/ckpt_$POLICY/$t"
done
PORT="${PORT:-8177}"
"$BIN/protoact-sim" serve --policy "$WORK/ckpt_$POLICY" --port "$PORT" & SRV=$!
trap 'kill $SRV 2>/dev/null || true' EXIT
for i in $(seq 120); do curl -sf "http://127.0.0.1:$PORT/healthz" >/dev/null && break; sleep 1; done
"$BIN/protoact-sim" eval --server "http://127.0.0.1:$PORT" --task "$(IFS=,; echo "${TASKS[*]}")" \
    --episodes "$EPISODES" --out "$WORK/eval_$POLICY" --videos 2
