"""Train the entity tagger: `python -m protoact.nlp.train --train DIR --out MODEL_DIR` (see scripts/train_tagger.sh).

Steps: read the annotated protocols (`NAME.txt` + brat `NAME.ann`), build the word-cluster table
from the offline MiniLM encoder (or reuse one with `--clusters`), train the CRF, and optionally
score the result on other annotated folders (`--eval`). `--holdout-every N` leaves every N-th
training protocol (sorted by name) out of training and scores on it, which gives a figure on data
that played no part in choosing anything.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from protoact.nlp.corpus import Document, read_folder
from protoact.nlp.scoring import EntityScores, format_table, score_entities

# the types the team's target is stated over (issue 9); the model learns all WLP types
MAIN_TYPES = ("Action", "Reagent", "Amount", "Concentration", "Time", "Temperature", "Speed", "Device",
              "Location", "Method", "Modifier")


def evaluate(model_dir: Path, docs: list[Document], types=MAIN_TYPES) -> tuple[EntityScores, EntityScores]:
    from protoact.nlp import load_tagger

    tagger = load_tagger(model_dir)
    exact, partial = EntityScores(), EntityScores()
    for doc in docs:
        predicted = tagger.analyse(doc.text).entities
        exact.add(score_entities(doc.entities, predicted, types=types))
        partial.add(score_entities(doc.entities, predicted, partial=True, types=types))
    return exact, partial


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--train", type=Path, required=True, help="Folder of NAME.txt + NAME.ann (wlp/train)")
    parser.add_argument("--out", type=Path, required=True, help="Model folder to write")
    parser.add_argument("--clusters", type=Path, help="Reuse this cluster table instead of building one")
    parser.add_argument("--eval", type=Path, action="append", default=[], help="Score on this annotated folder too")
    parser.add_argument("--holdout-every", type=int, default=0, help="Leave every N-th protocol out and score on it")
    parser.add_argument("--c1", type=float, default=0.05)
    parser.add_argument("--c2", type=float, default=0.01)
    parser.add_argument("--iterations", type=int, default=200)
    parser.add_argument("--limit", type=int, default=0, help="Train on the first N protocols only (smoke runs)")
    args = parser.parse_args(argv)

    from protoact.nlp.crf import CLUSTERS_FILE, train_crf
    from protoact.nlp.features import WordClusters

    started = time.perf_counter()
    docs = read_folder(args.train)
    held_out: list[Document] = []
    if args.holdout_every:
        held_out = docs[args.holdout_every - 1::args.holdout_every]
        docs = [d for i, d in enumerate(docs) if (i + 1) % args.holdout_every]
    if args.limit:
        docs = docs[:args.limit]
    if args.clusters:
        content = args.clusters.read_text(encoding="utf-8")
    else:
        from protoact.nlp.clusters import build_cluster_table, vocabulary

        content = build_cluster_table(vocabulary(d.text for d in docs))
        print(f"cluster table built in {time.perf_counter() - started:.0f} s", flush=True)
    (args.out).mkdir(parents=True, exist_ok=True)
    (args.out / CLUSTERS_FILE).write_text(content, encoding="utf-8")
    meta = {"trained_on": f"{args.train.name} ({len(docs)} protocols)"
            + (f", every {args.holdout_every}th left out" if args.holdout_every else "")}
    train_crf(docs, args.out, clusters=WordClusters.read(content), c1=args.c1, c2=args.c2,
              max_iterations=args.iterations, meta=meta)
    print(f"trained on {len(docs)} protocols in {time.perf_counter() - started:.0f} s -> {args.out}", flush=True)
    results = {}
    sets = [(f"held-out part of {args.train.name} ({len(held_out)} protocols)", held_out)] if held_out else []
    sets += [(f"{folder.name} ({folder})", read_folder(folder)) for folder in args.eval]
    for label, eval_docs in sets:
        exact, partial = evaluate(args.out, eval_docs)
        print(format_table(exact, f"\n{label}: exact span match, {len(MAIN_TYPES)} types"))
        print(format_table(partial, f"\n{label}: partial span match, {len(MAIN_TYPES)} types"))
        results[label] = {"exact_micro_f1": exact.micro.f1, "partial_micro_f1": partial.micro.f1}
    if results:
        meta_path = args.out / "meta.json"
        info = json.loads(meta_path.read_text(encoding="utf-8"))
        info["scores"] = results
        meta_path.write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
