#!/usr/bin/env bash
# Retrain the shipped entity tagger (shared/protoact/nlp/models/wlp-crf) on WLP train.
#
#   bash scripts/train_tagger.sh [OUT_DIR] [extra options of python -m protoact.nlp.train]
#
# Deterministic (fixed k-means seed, L-BFGS CRF); about 10-20 minutes on 2 busy CPU cores. Reads the
# team's data folder (../shared or PROTOACT_DATA_ROOT) and scores the new model on wlp/dev at the end.
# `--holdout-every 5` instead leaves a fifth of train out and scores on it (a figure on data that
# played no part in tuning).
set -euo pipefail
cd "$(dirname "$0")/.."
DATA_ROOT="${PROTOACT_DATA_ROOT:-../shared}"
OUT="${1:-shared/protoact/nlp/models/wlp-crf}"
shift || true
PYTHONHASHSEED=0 OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python -m protoact.nlp.train \
  --train "$DATA_ROOT/wlp/train" --eval "$DATA_ROOT/wlp/dev" --out "$OUT" "$@"
