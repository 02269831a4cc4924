#!/usr/bin/env bash
# Retrain the shipped entity tagger and relation linker (shared/protoact/nlp/models/wlp-crf) on WLP train.
#
#   bash scripts/train_tagger.sh [OUT_DIR] [--rebuild-clusters] [options of python -m protoact.nlp.train]
#
# Deterministic (fixed seeds, L-BFGS CRF). By default it reuses the shipped word-cluster table (built
# from the offline MiniLM encoder); --rebuild-clusters builds it again first (torch, a few minutes
# more). The CRF takes about 5 minutes on an idle core (20-30 on this busy 2-core machine). Reads the
# team's data folder (../shared or PROTOACT_DATA_ROOT) and scores the new model on wlp/dev at the
# end. `--holdout-every 5` leaves every 5th training protocol out and scores on it instead (a figure
# on data that played no part in choosing the features).
set -euo pipefail
cd "$(dirname "$0")/.."
DATA_ROOT="${PROTOACT_DATA_ROOT:-../shared}"
SHIPPED=shared/protoact/nlp/models/wlp-crf
OUT="$SHIPPED"
if [[ $# -gt 0 && "$1" != --* ]]; then OUT="$1"; shift; fi
CLUSTERS=(--clusters "$SHIPPED/clusters.tsv")
ARGS=()
for arg in "$@"; do
  if [[ "$arg" == --rebuild-clusters ]]; then CLUSTERS=(); else ARGS+=("$arg"); fi
done
if [[ ${#CLUSTERS[@]} -gt 0 && "$OUT" -ef "$SHIPPED" ]]; then
  # the table is read before the model folder is rewritten; keep a copy in case training is interrupted
  cp "$SHIPPED/clusters.tsv" "${TMPDIR:-/tmp}/protoact-clusters.tsv"
  CLUSTERS=(--clusters "${TMPDIR:-/tmp}/protoact-clusters.tsv")
fi
PYTHONHASHSEED=0 OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python -m protoact.nlp.train \
  --train "$DATA_ROOT/wlp/train" --eval "$DATA_ROOT/wlp/dev" --out "$OUT" "${CLUSTERS[@]}" "${ARGS[@]}"
