#!/usr/bin/env bash
# Retrain the entity tagger and relation linker: the shipped model on WLP train + dev, or the same
# recipe on WLP train alone.
#
#   bash scripts/train_tagger.sh [--train-only] [OUT_DIR] [options of python -m protoact.nlp.train]
#
# Without --train-only: the shipped model, shared/protoact/nlp/models/wlp-crf, trained on wlp/train
# and wlp/dev (492 protocols); it is not scored on wlp/dev (it has seen it). With --train-only:
# shared/protoact/nlp/models/wlp-crf-train, trained on wlp/train alone (370) and scored on wlp/dev at
# the end: the held-out figure of the recipe (benchmarks/bench_annotate.py scores this one by
# default). Retraining it replaces the stored files, which today's code does not reproduce bit for
# bit (retrained on 2026-12-21: 0.804 / 0.872 exact / partial on wlp/dev, against 0.806 / 0.874
# for the stored model; pass an OUT_DIR to keep them). The learning curve in protoact/nlp/train.py
# was made with `bash scripts/train_tagger.sh --train-only /tmp/half --subset-every 2` (and
# `--subset-every 4`).
#
# L-BFGS CRF and fixed seeds (two runs of today's code were not compared; see above for the stored
# model). CPU only, one thread, nice 10. Wall time on this shared 2-core machine on 2026-12-21:
# wlp/train (370 protocols) 765 s (CRF 123 s, MiniLM token vectors 218 s, head 323 s, relation
# linker 27 s, then scoring wlp/dev); train + dev (492) 1026 s (CRF 244 s, vectors 354 s, head
# 382 s, linker 44 s); earlier, busier runs took up to 60 minutes for the CRF alone. Reads the
# team's data folder (../shared or PROTOACT_DATA_ROOT).
# Options: `--holdout-every 5` leaves every 5th training protocol out and scores on it (a figure on
# data that played no part in any choice); `--subset-every N` trains on every N-th protocol only;
# `--train DIR` (repeatable) adds a training folder; `--build-clusters` / `--clusters TABLE` and
# `--gazetteer-folds 5` add the optional word-cluster and gazetteer features (not used by the
# shipped model: they did not help on wlp/dev).
# `--head` (passed by default) also trains the neural head (a BiLSTM; `--head-kinds conv` for the
# earlier convolution, `--head-kinds lstm,conv` for two averaged members) on frozen MiniLM token
# vectors; `--head-only` keeps the CRF already in OUT_DIR and trains the head alone.
# `--finetune-top K` (not used by the shipped model: it did not beat the frozen vectors on the
# held-out fifth, see protoact/nlp/train.py) then fine-tunes the top K MiniLM blocks with that head
# (`--finetune-epochs`, `--finetune-lr`, `--finetune-head-lr`; `--finetune-only` keeps the CRF and
# head in OUT_DIR; `--finetune-cache DIR` keeps the frozen blocks' outputs, about 1.5 GB for
# wlp/train): 2-3 minutes an epoch on wlp/train's four fifths for K = 1-2, one thread.
set -euo pipefail
cd "$(dirname "$0")/.."
DATA_ROOT="${PROTOACT_DATA_ROOT:-../shared}"
OUT=shared/protoact/nlp/models/wlp-crf
DATA=(--train "$DATA_ROOT/wlp/train" --train "$DATA_ROOT/wlp/dev")
if [[ "${1:-}" == "--train-only" ]]; then
  shift
  OUT=shared/protoact/nlp/models/wlp-crf-train
  DATA=(--train "$DATA_ROOT/wlp/train" --eval "$DATA_ROOT/wlp/dev")
fi
if [[ $# -gt 0 && "$1" != --* ]]; then OUT="$1"; shift; fi
PYTHONHASHSEED=0 OMP_NUM_THREADS=1 nice -n 10 .venv/bin/python -W ignore::UserWarning -m protoact.nlp.train \
  "${DATA[@]}" --out "$OUT" --head "$@"
