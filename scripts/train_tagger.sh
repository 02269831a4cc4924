#!/usr/bin/env bash
# Retrain the shipped entity tagger and relation linker (shared/protoact/nlp/models/wlp-crf) on WLP train.
#
#   bash scripts/train_tagger.sh [OUT_DIR] [options of python -m protoact.nlp.train]
#
# Deterministic (L-BFGS CRF, fixed seeds). CPU only; the CRF needs about 6-7 minutes of one core's
# time (on this shared 2-core machine, busy, that was 15-60 minutes of wall time), the relation
# linker about one more. Reads the team's data folder (../shared or PROTOACT_DATA_ROOT) and scores
# the new model on wlp/dev at the end. Options: `--holdout-every 5` leaves every 5th training
# protocol out and scores on it (a figure on data that played no part in any choice);
# `--build-clusters` / `--clusters TABLE` and `--gazetteer-folds 5` add the optional word-cluster and
# gazetteer features (not used by the shipped model: they did not help on wlp/dev).
# `--head` (passed by default) also trains the neural head (a BiLSTM; `--head-kinds conv` for the
# earlier convolution, `--head-kinds lstm,conv` for two averaged members) on frozen MiniLM token
# vectors: about 5 minutes for the vectors of wlp/train and 7-8 for the head (torch, CPU, one
# thread), measured on this busy machine; `--head-only` keeps the CRF already in OUT_DIR and trains
# the head alone. `--finetune-top K` (not used by the shipped model: it did not beat the frozen
# vectors on the held-out fifth, see protoact/nlp/train.py) then fine-tunes the top K MiniLM blocks
# with that head (`--finetune-epochs`, `--finetune-lr`, `--finetune-head-lr`; `--finetune-only` keeps
# the CRF and head in OUT_DIR; `--finetune-cache DIR` keeps the frozen blocks' outputs, about 1.5 GB
# for wlp/train): 2-3 minutes an epoch on wlp/train's four fifths for K = 1-2, one thread.
set -euo pipefail
cd "$(dirname "$0")/.."
DATA_ROOT="${PROTOACT_DATA_ROOT:-../shared}"
OUT=shared/protoact/nlp/models/wlp-crf
if [[ $# -gt 0 && "$1" != --* ]]; then OUT="$1"; shift; fi
PYTHONHASHSEED=0 OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python -W ignore::UserWarning -m protoact.nlp.train \
  --train "$DATA_ROOT/wlp/train" --eval "$DATA_ROOT/wlp/dev" --out "$OUT" --head "$@"
