#!/usr/bin/env bash
# Long run (not CI): scripted demos -> one LeRobot policy per task -> evaluation over HTTP.
#   WORK=/tmp/sim_work STEPS=1500 DEMOS=30 EPISODES=100 POLICY=act INPUTS=state bash benchmarks/sim/train_eval.sh [task ...]
# Policies that see (no object poses), the issue-12 benchmark:
#   WORK=/tmp/sim_cam INPUTS=cameras IMAGE=64 STEPS=3000 BATCH=16 bash benchmarks/sim/train_eval.sh tube_pickup lid_open
# Training uses the DEVICE setting (PROTOACT_SIM_DEVICE, default auto: CUDA when present, else CPU);
# each checkpoint's protoact_train.json records the device and the training time, printed at the end.
# INPUTS: state (joint state + object poses; CPU-feasible), cameras (two cameras + joint state),
# all (everything). With cameras on 2 shared CPU cores a step takes seconds: that is GPU work.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BIN="${SIM_VENV:-$ROOT/.venv-sim}/bin"
WORK="${WORK:-/tmp/sim_work}"; STEPS="${STEPS:-1500}"; DEMOS="${DEMOS:-30}"; EPISODES="${EPISODES:-100}"
POLICY="${POLICY:-act}"; BATCH="${BATCH:-32}"; INPUTS="${INPUTS:-state}"; IMAGE="${IMAGE:-96}"
TASKS=("$@"); [ ${#TASKS[@]} -eq 0 ] && TASKS=(tube_pickup lid_open lid_close dish_takeout dish_place)
export MUJOCO_GL="${MUJOCO_GL:-egl}" HF_HUB_OFFLINE=1
CAMS=--cameras; [ "$INPUTS" = state ] && CAMS=--no-cameras
CKPTS="$WORK/ckpt_${POLICY}_${INPUTS}"
mkdir -p "$WORK/demos" "$CKPTS"
for t in "${TASKS[@]}"; do
  D="$WORK/demos/${t}_${INPUTS/all/cameras}_${IMAGE}"
  [ "$INPUTS" = state ] && D="$WORK/demos/${t}_state"
  [ -d "$D" ] || "$BIN/protoact-sim" demo --task "$t" --episodes "$DEMOS" --out "$D" --repo-id "protoact/$t" \
      --seed 1 --image-size "$IMAGE" "$CAMS"
  [ -d "$CKPTS/$t" ] || "$BIN/protoact-sim" train --dataset "$D" --policy "$POLICY" \
      --steps "$STEPS" --batch-size "$BATCH" --num-workers 0 --inputs "$INPUTS" --out "$CKPTS/$t"
done
PORT="${PORT:-8177}"
"$BIN/protoact-sim" serve --policy "$CKPTS" --port "$PORT" & SRV=$!
trap 'kill $SRV 2>/dev/null || true' EXIT
for i in $(seq 120); do curl -sf "http://127.0.0.1:$PORT/healthz" >/dev/null && break; sleep 1; done
"$BIN/protoact-sim" eval --server "http://127.0.0.1:$PORT" --task "$(IFS=,; echo "${TASKS[*]}")" \
    --episodes "$EPISODES" --out "$WORK/eval_${POLICY}_${INPUTS}" --videos 2
for t in "${TASKS[@]}"; do
  "$BIN/python" -c "import json,sys; d=json.load(open(sys.argv[1])); print(sys.argv[2], 'trained on', d['device'], 'in', d['train_seconds'], 's,', d['steps'], 'steps')" \
      "$CKPTS/$t/protoact_train.json" "$t"
done
