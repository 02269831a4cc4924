"""Benchmark of `protoact annotate` (the entity tagger) on WLP dev.

Runs the real command on `wlp/dev` into a temporary folder (whole-process wall time), scores its
`.ann` files against the gold ones (exact and partial span match, per type and micro P/R/F1, over
the 11 main types and over every WLP type), scores the relations of `analysis.relations`, and
measures in process: model load time (import + load), protocols/s and tokens/s, beside a fixed
pure-Python loop so that figures from a busy machine can be compared. Says which model it scored,
what that model was trained and tuned on.

By default it scores the model trained on wlp/train alone (`models/wlp-crf-train`), whose wlp/dev
score is a held-out figure; the shipped model (`models/wlp-crf`, what `protoact annotate` uses by
default) is the same recipe trained on wlp/train + wlp/dev, so its wlp/dev score is not one.
`--model DIR` scores another model folder. A model is not scored on a folder it was trained on, nor
on protocols whose texts it was all trained on (its meta.json records the training folders and a
digest of every training text): the script refuses, unless `--allow-trained-on`, and then every
table says that the figure is not a held-out one. When only some scored texts were trained on (WLP
repeats a few protocols between its splits), it says how many and adds the figure without them.

    .venv/bin/python benchmarks/bench_annotate.py [--data ../shared/wlp/dev] [--model DIR] [--repeat 1]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from protoact.config import get_settings
from protoact.errors import InputError
from protoact.nlp import SHIPPED_MODEL_DIR, TRAIN_ONLY_MODEL_DIR
from protoact.nlp.brat import read_ann
from protoact.nlp.corpus import read_folder
from protoact.nlp.scoring import EntityScores, format_table, score_entities, score_relations
from protoact.nlp.train import MAIN_TYPES, training_overlap

# load, then tag one short line: the MiniLM encoder of the optional head loads on first use
LOAD_SNIPPET = ("import sys, time; t = time.perf_counter(); from protoact.nlp import get_tagger; get_tagger(sys.argv[1])"
                ".analyse('Mix gently.'); print(time.perf_counter() - t, 'torch' in sys.modules)")


def micro(docs, predicted, types, partial: bool) -> float:
    scores = EntityScores()
    for d in docs:
        scores.add(score_entities(d.entities, predicted[d.name], partial=partial, types=types))
    return scores.micro.f1


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=get_settings().data_root / "wlp" / "dev")
    parser.add_argument("--repeat", type=int, default=1,
                        help="Warm passes over the data for the throughput figure (0: the cold pass only)")
    parser.add_argument("--model", type=Path, default=TRAIN_ONLY_MODEL_DIR,
                        help="Model folder to score (default: the one trained on wlp/train only)")
    parser.add_argument("--allow-trained-on", action="store_true",
                        help="Score even a model trained on these protocols (every table then says so)")
    args = parser.parse_args()
    if not args.data.is_dir():
        sys.exit(f"error: {args.data}: WLP folder not found (set PROTOACT_DATA_ROOT)")
    protoact = Path(sys.executable).with_name("protoact")
    docs = read_folder(args.data)

    from protoact.nlp import get_tagger

    try:
        tagger = get_tagger(args.model)
    except InputError as exc:
        sys.exit(f"error: {args.model}: {exc}")
    meta = tagger.meta
    print(f"model scored: {tagger.model_dir}")
    print(f"  trained on: {meta.get('trained_on')}")
    print(f"  features and hyper-parameters tuned on: {meta.get('tuned_on')}")
    for label, s in {**(meta.get("scores") or {}), **(meta.get("held_out_scores") or {})}.items():
        print(f"  recorded at training time on {label}: exact {s['exact_micro_f1']:.3f}, partial {s['partial_micro_f1']:.3f}")
    if tagger.model_dir != SHIPPED_MODEL_DIR.resolve() and (SHIPPED_MODEL_DIR / "meta.json").is_file():
        shipped = json.loads((SHIPPED_MODEL_DIR / "meta.json").read_text(encoding="utf-8"))
        print(f"the shipped model ({SHIPPED_MODEL_DIR}, used by `protoact annotate` by default) is another one, trained on: "
              f"{shipped.get('trained_on')}" + ("; it has seen this folder, so its score here is not a held-out figure"
                                                 if any(training_overlap(shipped, args.data, docs)) else ""))

    if "training_data" not in meta:
        print("WARNING: this model's meta.json records no training folders or texts: cannot tell whether it was "
              "trained on these protocols")
    is_training_folder, seen = training_overlap(meta, args.data, docs)
    not_held_out = is_training_folder or len(seen) == len(docs)
    if not_held_out and not args.allow_trained_on:
        sys.exit(f"error: {args.model} was trained on {args.data} ("
                 + ("one of its training folders" if is_training_folder else "all its protocols' texts")
                 + f"; {len(seen)} of {len(docs)} texts): its score there would not be a held-out figure. Score "
                 f"{TRAIN_ONLY_MODEL_DIR} (the default) instead, or pass --allow-trained-on to print it labelled")
    banner = ""
    if not_held_out:
        what = f"{len(seen)} of these {len(docs)} protocols" if seen else "this folder"
        banner = f" [NOT HELD OUT: the model was trained on {what}]"
        print(f"WARNING:{banner}")
    elif seen:
        print(f"note: {len(seen)} of the {len(docs)} protocols here have the same text as a protocol the model was "
              f"trained on ({', '.join(seen)}); the figures below include them, the line after the tables leaves "
              "them out")

    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        env = {**os.environ, "PROTOACT_TAGGER_MODEL_DIR": str(tagger.model_dir)}
        run = subprocess.run([str(protoact), "annotate", str(args.data), "--out", tmp, "--no-progress"],
                             capture_output=True, text=True, env=env)
        annotate_wall = time.perf_counter() - started
        if run.returncode:
            sys.exit(f"annotate failed ({run.returncode}): {run.stderr.strip()}")
        predicted = {d.name: read_ann(Path(tmp) / f"{d.name}.ann", d.text) for d in docs}
        one = subprocess.run([str(protoact), "annotate", str(args.data / f"{docs[0].name}.txt"), "--out", tmp],
                             capture_output=True, text=True, env=env)
        started = time.perf_counter()
        subprocess.run([str(protoact), "annotate", str(args.data / f"{docs[0].name}.txt"), "--out", tmp],
                       capture_output=True, text=True, check=one.returncode == 0, env=env)
        wall_one = time.perf_counter() - started

    for types, label in ((MAIN_TYPES, f"{len(MAIN_TYPES)} main types"), (None, "all WLP types")):
        exact, partial = EntityScores(), EntityScores()
        for d in docs:
            exact.add(score_entities(d.entities, predicted[d.name], types=types))
            partial.add(score_entities(d.entities, predicted[d.name], partial=True, types=types))
        print(format_table(exact, f"\n`protoact annotate` with {tagger.model_dir.name} on {args.data} ({len(docs)} "
                                  f"protocols), {label}: exact span match{banner}"))
        print(format_table(partial, f"\n{label}: partial span match (overlap, same type){banner}"))
    if seen and not not_held_out:
        unseen = [d for d in docs if d.name not in set(seen)]
        print(f"\nwithout the {len(seen)} protocols whose text was trained on ({len(unseen)} protocols), "
              f"{len(MAIN_TYPES)} main types: micro F1 exact {micro(unseen, predicted, MAIN_TYPES, False):.4f}, "
              f"partial {micro(unseen, predicted, MAIN_TYPES, True):.4f}")

    texts = [d.text for d in docs]
    fresh = type(tagger)(tagger.model_dir)  # empty feature caches: the first pass pays for them
    wall, cpu = time.perf_counter(), time.process_time()
    analyses = [fresh.analyse(t) for t in texts]
    cold_wall, cold_cpu = time.perf_counter() - wall, time.process_time() - cpu
    n_tokens = sum(len(a.tokens) for a in analyses)
    if tagger.linker is not None:
        from protoact.nlp.corpus import relation_examples

        end_to_end, on_gold = EntityScores(), EntityScores()
        for d, analysis in zip(docs, analyses, strict=True):
            end_to_end.add(score_relations(d.relations, analysis.relations))
            for entities, tokens, links in relation_examples(d):
                on_gold.add(score_relations(links, tagger.linker.link(entities, tokens)))
        print(format_table(end_to_end, f"\nrelations (analysis.relations, in process), on the predicted entities{banner}"))
        print(format_table(on_gold, f"\nrelations linking the gold entities (the linker alone){banner}"))

    loads = []
    for _ in range(3):
        out = subprocess.run([sys.executable, "-c", LOAD_SNIPPET, str(tagger.model_dir)], capture_output=True, text=True,
                             check=True)
        seconds, torch_loaded = out.stdout.split()
        loads.append(float(seconds))
    print(f"\nload (import protoact.nlp + model + tagging one short line), fresh process: best {min(loads) * 1000:.0f} ms of 3; "
          f"torch imported: {torch_loaded}")
    started = time.process_time()
    total = 0
    for i in range(10_000_000):
        total += i
    print(f"machine reference: a 10M-step Python loop takes {time.process_time() - started:.2f} s of CPU here "
          "(about 0.4 s on an idle modern core)")
    wall, cpu = time.perf_counter(), time.process_time()
    for _ in range(args.repeat):
        for t in texts:
            fresh.analyse(t)
    warm_wall, warm_cpu = (time.perf_counter() - wall) / max(args.repeat, 1), (time.process_time() - cpu) / max(args.repeat, 1)
    print(f"{n_tokens / len(texts):.0f} tokens per protocol on average")
    passes = [("first pass (cold caches)", cold_wall, cold_cpu)]
    if args.repeat:
        passes.append((f"warm ({args.repeat} passes)", warm_wall, warm_cpu))
    for label, w, c in passes:
        print(f"throughput, {label}: {len(texts) / w:.0f} protocols/s, {n_tokens / w:.0f} tokens/s wall "
              f"({w / len(texts) * 1000:.1f} ms each); CPU time {c / len(texts) * 1000:.1f} ms each "
              f"({len(texts) / c:.0f} protocols/s of CPU)")
    print(f"`protoact annotate` whole process: {annotate_wall:.2f} s for {len(docs)} protocols; {wall_one:.2f} s for one")


if __name__ == "__main__":
    main()
