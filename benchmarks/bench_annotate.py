"""Benchmark of `protoact annotate` (the entity tagger) on WLP dev.

Runs the real command on `wlp/dev` into a temporary folder (whole-process wall time), scores its
`.ann` files against the gold ones (exact and partial span match, per type and micro P/R/F1, over
the 11 main types and over every WLP type), scores the relations of `analysis.relations`, and
measures in process: model load time (import + load), protocols/s and tokens/s, beside a fixed
pure-Python loop so that figures from a busy machine can be compared. Says what the shipped model
was trained and tuned on.

    .venv/bin/python benchmarks/bench_annotate.py [--data ../shared/wlp/dev] [--repeat 1]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from protoact.config import get_settings
from protoact.nlp.brat import read_ann
from protoact.nlp.corpus import read_folder
from protoact.nlp.scoring import EntityScores, format_table, score_entities, score_relations
from protoact.nlp.train import MAIN_TYPES

# load, then tag one short line: the MiniLM encoder of the optional head loads on first use
LOAD_SNIPPET = ("import time; t = time.perf_counter(); from protoact.nlp import get_tagger; get_tagger()"
                ".analyse('Mix gently.'); import sys; print(time.perf_counter() - t, 'torch' in sys.modules)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=get_settings().data_root / "wlp" / "dev")
    parser.add_argument("--repeat", type=int, default=1,
                        help="Warm passes over the data for the throughput figure (0: the cold pass only)")
    args = parser.parse_args()
    if not args.data.is_dir():
        sys.exit(f"error: {args.data}: WLP folder not found (set PROTOACT_DATA_ROOT)")
    protoact = Path(sys.executable).with_name("protoact")
    docs = read_folder(args.data)

    from protoact.nlp import get_tagger

    tagger = get_tagger()
    meta = tagger.meta
    print(f"model: {tagger.model_dir}")
    print(f"trained on: {meta.get('trained_on')}; features and hyper-parameters tuned on: {meta.get('tuned_on')}")
    for label, s in {**(meta.get("scores") or {}), **(meta.get("held_out_scores") or {})}.items():
        print(f"  recorded at training time on {label}: exact {s['exact_micro_f1']:.3f}, partial {s['partial_micro_f1']:.3f}")

    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        run = subprocess.run([str(protoact), "annotate", str(args.data), "--out", tmp, "--no-progress"],
                             capture_output=True, text=True, env=os.environ.copy())
        annotate_wall = time.perf_counter() - started
        if run.returncode:
            sys.exit(f"annotate failed ({run.returncode}): {run.stderr.strip()}")
        predicted = {d.name: read_ann(Path(tmp) / f"{d.name}.ann", d.text) for d in docs}
        one = subprocess.run([str(protoact), "annotate", str(args.data / f"{docs[0].name}.txt"), "--out", tmp],
                             capture_output=True, text=True)
        started = time.perf_counter()
        subprocess.run([str(protoact), "annotate", str(args.data / f"{docs[0].name}.txt"), "--out", tmp],
                       capture_output=True, text=True, check=one.returncode == 0)
        wall_one = time.perf_counter() - started

    for types, label in ((MAIN_TYPES, f"{len(MAIN_TYPES)} main types"), (None, "all WLP types")):
        exact, partial = EntityScores(), EntityScores()
        for d in docs:
            exact.add(score_entities(d.entities, predicted[d.name], types=types))
            partial.add(score_entities(d.entities, predicted[d.name], partial=True, types=types))
        print(format_table(exact, f"\n`protoact annotate` on {args.data} ({len(docs)} protocols), {label}: exact span match"))
        print(format_table(partial, f"\n{label}: partial span match (overlap, same type)"))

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
        print(format_table(end_to_end, "\nrelations (analysis.relations, in process), on the predicted entities"))
        print(format_table(on_gold, "\nrelations linking the gold entities (the linker alone)"))

    loads = []
    for _ in range(3):
        out = subprocess.run([sys.executable, "-c", LOAD_SNIPPET], capture_output=True, text=True, check=True)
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
