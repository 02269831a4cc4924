"""Train the entity tagger: `python -m protoact.nlp.train --train DIR --out MODEL_DIR` (see scripts/train_tagger.sh).

Steps: read the annotated protocols (`NAME.txt` + brat `NAME.ann`), train the CRF and the relation
linker, and optionally score the result on other annotated folders (`--eval`). Word clusters
(`--build-clusters` from the offline MiniLM encoder, or `--clusters TABLE`) and a jackknifed
gazetteer (`--gazetteer-folds 5`) are options; in the runs made (which also lent fewer neighbour
features) neither improved wlp/dev (0.764 and 0.767 exact against 0.773 without them), so the
shipped model uses neither. `--holdout-every N` leaves every N-th
training protocol (sorted by name) out of training and scores on it, which gives a figure on data
that played no part in choosing anything.

`--head` also trains the neural head (`protoact.nlp.head`) on frozen MiniLM contextual token
vectors (`protoact.nlp.contextual`, layers 0-6 concatenated) and ships it beside the CRF: at
tagging time its log-probabilities, times `--head-weight`, are added to the CRF's state scores.
`--head-only` keeps the CRF already in `--out` and trains the head alone. The head's layers, size,
epochs and weight were chosen on the held-out fifth of wlp/train (`--holdout-every 5`, CRF and head
trained on the other four fifths): CRF alone 0.782 exact there. First round (convolution head, peak
learning rate 1e-3, 8 epochs): head alone 0.648 (last layer) / 0.736 (layers 2, 4, 6) / 0.751
(layers 0-6), CRF + head 0.807 / 0.811 / 0.812 / 0.810 / 0.804 at weights 0.5 / 1 / 1.5 / 2 / 3.
Second round (layers 0-6, hidden 256; exact F1 of the head alone, then of CRF + head at the best
weight of 1, 1.5, 2, 2.5): convolution at 3e-3, 8 epochs 0.769 / 0.812; BiLSTM at 1e-3, 8 epochs
0.733 / 0.814; BiLSTM at 3e-3, 8 epochs 0.772 / 0.817; BiLSTM at 3e-3, 12 epochs 0.786 / 0.818
(weight 2; the shipped default); that BiLSTM with the 3e-3 convolution as a second member
0.790 / 0.819 (weight 1.5), not worth twice the training time.

`--finetune-top K` then fine-tunes the top K MiniLM blocks together with the lstm head
(`protoact.nlp.finetune`: the frozen blocks' outputs computed once, each epoch runs only the top K
blocks and the head; blocks stored as float16 differences in `encoder_top.npz`, read by NumPy at
annotate time). Tried on the same held-out fifth, against the frozen-vector BiLSTM above (head alone
0.786, CRF + head 0.818 at weight 2); exact F1 of the head alone, then of CRF + head at the best
weight of 1, 1.5, 2, 2.5, 3 (peak learning rates: blocks / head; "from the head": starting from
that trained head): K=1, 3 epochs, 1e-4 / 5e-4, from the head: 0.786 / 0.818 (weight 2); K=2,
3 epochs, 5e-4 / 1e-3, from the head: 0.789 / 0.818 (2); K=2, 4 epochs, 1e-3 / 1e-3, from the
head: 0.788 / 0.818 (1; training loss down from 0.31 to 0.25, so it fits the four fifths better
but not the fifth left out); the last averaged with the frozen-vector head: 0.819 (2); K=1,
6 epochs, 3e-4 / 3e-3, a new head trained with the block: 0.780 / 0.8195 (1.5). On wlp/dev (all
trained on the four fifths, CRF the same): frozen-vector head 0.799 (weight 2 and 1.5), K=1 new
head 0.798 (1.5), K=2 3 epochs 0.799 (2). No setting beat the frozen vectors by more than a
tenth of a point on the held-out fifth, none on wlp/dev: the shipped model does not use it.
Cost, one thread on this busy 2-core machine: the frozen blocks' outputs of wlp/train 200 s once,
then 120-190 s an epoch for K=1 and about 165 s for K=2 on the four fifths.

Learning curve (does more data help?), the shipped recipe unchanged (CRF + lstm head, weight 2),
trained on every 4th / every 2nd protocol of wlp/train by name (`--subset-every 4` / `2`) and on all
of it, scored on wlp/dev (exact / partial micro F1, 11 types): 93 protocols 0.771 / 0.847;
185: 0.796 / 0.866; 370: 0.806 / 0.874 (the model in `models/wlp-crf-train`, trained on
2026-12-16 and 2026-12-20), and 0.804 / 0.872 for the same 370 retrained with today's code
(`bash scripts/train_tagger.sh --train-only`: its CRF weights are not those of the stored model,
about 6% of the kept features differ, so retraining moves the score by about 0.002). Two dev
protocols have the same text as a wlp/train protocol (WLP repeats a few); without them (120
protocols, seen by none of these models): 0.770 / 0.847, 0.795 / 0.865, 0.804 / 0.873, and
0.803 / 0.872 retrained (`benchmarks/bench_annotate.py` prints that line too). The gain per
doubling of the data falls from 0.025 exact (93 -> 185) to 0.008-0.010 (185 -> 370). Train + dev
is 492 protocols, 0.41 of a doubling more than train: log-linear from the last step, about +0.004
exact (to about 0.81); if the gain per doubling keeps shrinking as it did, about +0.002; the
straight line through all three points (an upper bound: the curve bends down) +0.007. These are
single runs of one seed, and retraining alone moved the score by 0.002, so the expected gain is a
few tenths of a point, of the size of that noise, which no data left here can measure; data alone
does not reach the 0.82 target. As a likely gain at no cost at tagging time, it was taken (a
decision made on this curve, that is on wlp/dev scores; no setting changed): the shipped model
(`models/wlp-crf`, `bash scripts/train_tagger.sh`) is the same recipe trained on wlp/train +
wlp/dev (`--train` twice). It has seen wlp/dev, so its score there is not a held-out figure: the
recipe's held-out figure stays that of `models/wlp-crf-train`, which `benchmarks/bench_annotate.py`
scores by default; it refuses a model on protocols it was trained on (by the text digests in
meta.json). Wall time (one thread, nice 10, this busy 2-core machine; the first three include
scoring wlp/dev, about 75 s): 93 protocols 265 s, 185 protocols 612 s, 370 protocols 765 s,
492 protocols 1026 s (CRF 244 s, MiniLM token vectors 354 s, head 382 s, relation linker 44 s).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from protoact.nlp.corpus import Document, folder_label, read_folder, text_digest
from protoact.nlp.scoring import EntityScores, format_table, score_entities, score_relations

# what the feature set, the word clusters and the CRF's settings were chosen on
HEAD_TUNED_ON = ("the head (kind, layers, size, epochs, learning rate, weight) on the held-out fifth of wlp/train "
                 "(every 5th protocol by name; CRF and head trained on the rest), never on wlp/dev")
TUNED_ON = ("the CRF: its feature set chosen, and word clusters and gazetteer left out, by scores on wlp/dev "
            "(c1, c2 and iterations set once, not searched)")
FINETUNE_TUNED_ON = ("the fine-tuning (blocks, epochs, learning rates, weight) on the held-out fifth of wlp/train "
                     "(every 5th protocol by name; CRF, head and blocks trained on the rest), never on wlp/dev")
# the types the team's target is stated over (issue 9); the model learns all WLP types
MAIN_TYPES = ("Action", "Reagent", "Amount", "Concentration", "Time", "Temperature", "Speed", "Device",
              "Location", "Method", "Modifier")


def evaluate(model_dir: Path, docs: list[Document], types=MAIN_TYPES) -> dict[str, EntityScores]:
    """Entities (exact, partial) and relations (end to end, and linking the gold entities)."""
    from protoact.nlp import load_tagger
    from protoact.nlp.corpus import relation_examples

    tagger = load_tagger(model_dir)
    out = {"exact": EntityScores(), "partial": EntityScores(), "relations": EntityScores(),
           "relations_on_gold_entities": EntityScores()}
    for doc in docs:
        analysis = tagger.analyse(doc.text)
        out["exact"].add(score_entities(doc.entities, analysis.entities, types=types))
        out["partial"].add(score_entities(doc.entities, analysis.entities, partial=True, types=types))
        if tagger.linker is not None:
            out["relations"].add(score_relations(doc.relations, analysis.relations))
            for entities, tokens, links in relation_examples(doc):
                out["relations_on_gold_entities"].add(score_relations(links, tagger.linker.link(entities, tokens)))
    return out


def describe_training_data(labelled: list[tuple[str, Document]]) -> dict:
    """meta.json's record of the protocols a model is trained on: the folders with their counts, and
    the digest of every text (`corpus.text_digest`), by which bench_annotate.py refuses to score a
    model on protocols it has seen."""
    counts: dict[str, int] = {}
    for folder, _ in labelled:
        counts[folder] = counts.get(folder, 0) + 1
    return {"description": " + ".join(f"{folder} ({n} protocols)" for folder, n in counts.items()),
            "folders": [{"folder": folder, "protocols": n} for folder, n in counts.items()],
            "protocols": len(labelled),
            "text_sha256_16": sorted({text_digest(d.text) for _, d in labelled})}


def training_overlap(meta: dict, folder: Path, docs: list[Document]) -> tuple[bool, list[str]]:
    """Whether `folder` is one of the folders a model (its meta.json) was trained on, and the names of
    the protocols of `docs` whose text it was trained on (by `text_digest`; a model whose meta.json
    records no digests is judged by its folders alone)."""
    data = meta.get("training_data") or {}
    folders = {f["folder"] for f in data.get("folders", [])}
    is_training_folder = folder_label(folder) in folders
    seen = set(data.get("text_sha256_16", []))
    return is_training_folder, [d.name for d in docs if text_digest(d.text) in seen]


HEAD_LAYERS = tuple(range(7))


def train_head_on(docs: list[Document], out_dir: Path, *, trained_on: str = "", weight: float, epochs: int, hidden: int,
                  kinds: tuple[str, ...] = ("conv",), seed: int = 0, lr: float = 1e-3) -> None:
    """Token vectors of every training segment (NumPy MiniLM), then the head (torch, CPU)."""
    from protoact.nlp.contextual import ContextualVectors
    from protoact.nlp.corpus import sentences
    from protoact.nlp.head import HEAD_FILE, train_head

    started = time.perf_counter()
    contextual = ContextualVectors(HEAD_LAYERS)
    vectors, labels = [], []
    for doc in docs:
        sents = sentences(doc)
        vectors += contextual.segments_vectors(doc.text, [s.tokens for s in sents])
        labels += [s.labels for s in sents]
    print(f"token vectors of {len(vectors)} segments in {time.perf_counter() - started:.0f} s", flush=True)
    names = sorted({label for seq in labels for label in seq})
    train_head(vectors, labels, names, Path(out_dir) / HEAD_FILE, layers=HEAD_LAYERS, kinds=kinds, hidden=hidden,
               epochs=epochs, weight=weight, seed=seed, lr=lr, verbose=True)
    meta_path = Path(out_dir) / "meta.json"
    info = json.loads(meta_path.read_text(encoding="utf-8"))
    info["head"] = {"kinds": list(kinds), "layers": list(HEAD_LAYERS), "hidden": hidden, "epochs": epochs,
                    "lr": lr, "seed": seed, "weight": weight,
                    "trained_on": trained_on or f"{len(docs)} protocols", "tuned_on": HEAD_TUNED_ON}
    meta_path.write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")


def finetune_on(docs: list[Document], out_dir: Path, *, k: int, epochs: int, lr_blocks: float, lr_head: float,
                weight: float, seed: int = 0, cache: Path | None = None) -> None:
    """Fine-tune the top `k` MiniLM blocks with the lstm head already in `out_dir` (head.npz, trained by
    `--head`); write head.npz and encoder_top.npz there (`protoact.nlp.finetune`)."""
    from protoact.nlp.corpus import sentences
    from protoact.nlp.finetune import BLOCKS_FILE, EncoderInputs, FineTuner, encoder_inputs
    from protoact.nlp.head import HEAD_FILE, TokenHead

    started = time.perf_counter()
    segs = [(doc, s) for doc in docs for s in sentences(doc)]
    if cache is not None and (cache / "index.json").is_file():
        inputs = EncoderInputs.load(cache)
        if len(inputs.segment_windows) != len(segs):
            raise SystemExit(f"error: {cache}: cached encoder inputs of other protocols ({len(inputs.segment_windows)} "
                             f"segments, not {len(segs)}); remove the folder")
    else:
        inputs = encoder_inputs([(doc.text, s.tokens) for doc, s in segs], 6 - k, verbose=True)
        if cache is not None:
            inputs.save(cache)
    print(f"encoder inputs of {len(segs)} segments in {time.perf_counter() - started:.0f} s", flush=True)
    init = Path(out_dir) / HEAD_FILE
    if not init.is_file():
        raise SystemExit(f"error: {init}: fine-tuning starts from a trained head (run with --head)")
    names = TokenHead(init).labels
    unknown = {label for _, s in segs for label in s.labels} - set(names)
    if unknown:
        raise SystemExit(f"error: {init}: the head has no labels {sorted(unknown)}")
    tuner = FineTuner(inputs, k, names, init_head=init, seed=seed)
    tuner.train(list(range(len(segs))), [s.labels for _, s in segs], epochs=epochs, lr_blocks=lr_blocks,
                lr_head=lr_head, verbose=True)
    info = {"epochs": epochs, "lr_blocks": lr_blocks, "lr_head": lr_head, "seed": seed,
            "trained_on": f"{len(docs)} protocols"}
    tuner.save(out_dir, weight=weight, info=info)
    meta_path = Path(out_dir) / "meta.json"
    meta = json.loads(meta_path.read_text(encoding="utf-8"))
    meta.setdefault("head", {})["weight"] = weight
    meta["fine_tuned"] = {"blocks": list(range(6 - k, 6)), "file": BLOCKS_FILE, **info, "tuned_on": FINETUNE_TUNED_ON}
    meta_path.write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
    print(f"top {k} encoder blocks fine-tuned with the head in {time.perf_counter() - started:.0f} s", flush=True)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--train", type=Path, action="append", required=True,
                        help="Folder of NAME.txt + NAME.ann (wlp/train); repeat it to train on several folders "
                             "(their protocols in the order given, each folder sorted by name)")
    parser.add_argument("--out", type=Path, required=True, help="Model folder to write")
    parser.add_argument("--clusters", type=Path, help="Word-cluster features from this table (clusters.tsv)")
    parser.add_argument("--build-clusters", action="store_true",
                        help="Build a word-cluster table from the offline MiniLM encoder and use it")
    parser.add_argument("--eval", type=Path, action="append", default=[], help="Score on this annotated folder too")
    parser.add_argument("--holdout-every", type=int, default=0, help="Leave every N-th protocol out and score on it")
    parser.add_argument("--c1", type=float, default=0.05)
    parser.add_argument("--c2", type=float, default=0.01)
    parser.add_argument("--iterations", type=int, default=150)
    parser.add_argument("--gazetteer-folds", type=int, default=0,
                        help="Jackknife folds of the gazetteer features (0: no gazetteer)")
    parser.add_argument("--limit", type=int, default=0, help="Train on the first N protocols only (smoke runs)")
    parser.add_argument("--subset-every", type=int, default=0,
                        help="Train on every N-th protocol only (the 1st, N+1-th...; after --holdout-every): "
                             "learning curves")
    parser.add_argument("--no-relations", action="store_true", help="Train the entity tagger only")
    parser.add_argument("--head", action="store_true", help="Also train the neural head on MiniLM token vectors")
    parser.add_argument("--head-only", action="store_true", help="Keep the CRF in --out and train the head only")
    parser.add_argument("--head-weight", type=float, default=2.0, help="Weight of the head's log-probabilities")
    parser.add_argument("--head-epochs", type=int, default=12)
    parser.add_argument("--head-hidden", type=int, default=256)
    parser.add_argument("--head-kinds", default="lstm",
                        help="Comma-separated members of the head, each 'conv' (width-3 convolution over the "
                             "tokens) or 'lstm' (BiLSTM); trained from successive seeds, log-probabilities averaged")
    parser.add_argument("--head-seed", type=int, default=0)
    parser.add_argument("--head-lr", type=float, default=3e-3, help="Peak learning rate of the head (one-cycle)")
    parser.add_argument("--finetune-top", type=int, default=0,
                        help="Then fine-tune the top K MiniLM blocks (1-3) together with the head (from --out's head)")
    parser.add_argument("--finetune-only", action="store_true",
                        help="Keep the CRF and head in --out and run the fine-tuning (--finetune-top) only")
    parser.add_argument("--finetune-epochs", type=int, default=4)
    parser.add_argument("--finetune-lr", type=float, default=1e-4, help="Peak learning rate of the encoder blocks")
    parser.add_argument("--finetune-head-lr", type=float, default=5e-4, help="Peak learning rate of the head then")
    parser.add_argument("--finetune-cache", type=Path,
                        help="Folder for the frozen encoder's outputs (reused when it holds those of the same data)")
    parser.add_argument("--relations-only", action="store_true",
                        help="Keep the tagger in --out and train (or retrain) its relation linker only")
    args = parser.parse_args(argv)

    from protoact.nlp.crf import CLUSTERS_FILE, train_crf
    from protoact.nlp.features import WordClusters

    started = time.perf_counter()
    labelled = [(folder_label(folder), doc) for folder in args.train for doc in read_folder(folder)]
    if not labelled:
        parser.error(f"--train: no annotated protocols (NAME.txt + NAME.ann) in {', '.join(map(str, args.train))}")
    held_out: list[Document] = []
    if args.holdout_every:
        held_out = [d for _, d in labelled[args.holdout_every - 1::args.holdout_every]]
        labelled = [item for i, item in enumerate(labelled) if (i + 1) % args.holdout_every]
    if args.subset_every:
        labelled = labelled[::args.subset_every]
    if args.limit:
        labelled = labelled[:args.limit]
    docs = [d for _, d in labelled]
    training_data = describe_training_data(labelled)
    trained_on = (training_data.pop("description")
                  + (f", every {args.holdout_every}th left out" if args.holdout_every else "")
                  + (f", one protocol in {args.subset_every} kept" if args.subset_every else ""))
    if args.finetune_only and not args.finetune_top:
        parser.error("--finetune-only needs --finetune-top K")
    if args.finetune_top and not 1 <= args.finetune_top <= 3:
        parser.error("--finetune-top: 1, 2 or 3 blocks")
    skip_crf = args.relations_only or args.head_only or args.finetune_only
    if not skip_crf:
        content = None
        if args.clusters:
            content = args.clusters.read_text(encoding="utf-8")
        elif args.build_clusters:
            from protoact.nlp.clusters import build_cluster_table, vocabulary

            content = build_cluster_table(vocabulary(d.text for d in docs))
            print(f"cluster table built in {time.perf_counter() - started:.0f} s", flush=True)
        args.out.mkdir(parents=True, exist_ok=True)
        clusters_path = args.out / CLUSTERS_FILE
        if content is not None:
            clusters_path.write_text(content, encoding="utf-8")
        elif clusters_path.exists():
            clusters_path.unlink()
        meta = {"trained_on": trained_on, "training_data": training_data,
                "tuned_on": TUNED_ON + ("; " + HEAD_TUNED_ON if args.head else "")}
        train_crf(docs, args.out, clusters=WordClusters.read(content) if content else None, c1=args.c1, c2=args.c2,
                  max_iterations=args.iterations, gazetteer_folds=args.gazetteer_folds, meta=meta)
        print(f"tagger trained on {len(docs)} protocols in {time.perf_counter() - started:.0f} s -> {args.out}",
              flush=True)
    if (args.head or args.head_only) and not args.finetune_only:
        train_head_on(docs, args.out, trained_on=trained_on, weight=args.head_weight, epochs=args.head_epochs, hidden=args.head_hidden,
                      kinds=tuple(args.head_kinds.split(",")), seed=args.head_seed, lr=args.head_lr)
        print(f"head trained ({time.perf_counter() - started:.0f} s in all)", flush=True)
    if args.finetune_top:
        finetune_on(docs, args.out, k=args.finetune_top, epochs=args.finetune_epochs, lr_blocks=args.finetune_lr,
                    lr_head=args.finetune_head_lr, weight=args.head_weight, seed=args.head_seed,
                    cache=args.finetune_cache)
        print(f"fine-tuning done ({time.perf_counter() - started:.0f} s in all)", flush=True)
    if not args.no_relations and not skip_crf:
        from protoact.nlp.corpus import relation_examples
        from protoact.nlp.relations import RELATIONS_FILE, train_linker

        train_linker([x for d in docs for x in relation_examples(d)], args.out / RELATIONS_FILE)
        print(f"relation linker trained ({time.perf_counter() - started:.0f} s in all)", flush=True)
    results = {}
    train_names = " + ".join(folder_label(f) for f in args.train)
    sets = [(f"held-out part of {train_names} ({len(held_out)} protocols)", held_out)] if held_out else []
    seen = set(training_data["text_sha256_16"])
    for folder in args.eval:
        eval_docs = read_folder(folder)
        overlap = sum(text_digest(d.text) in seen for d in eval_docs)
        label = f"{folder.name} ({folder})"
        if overlap == len(eval_docs) or folder_label(folder) in {f["folder"] for f in training_data["folders"]}:
            label += f" [NOT HELD OUT: trained on {overlap} of its {len(eval_docs)} protocols]"
        elif overlap:
            label += f" [{overlap} of its {len(eval_docs)} protocols have a trained text]"
        if overlap:
            print(f"warning: --eval {folder}: {overlap} of its {len(eval_docs)} protocols have the text of a training "
                  "protocol", flush=True)
        sets.append((label, eval_docs))
    for label, eval_docs in sets:
        scores = evaluate(args.out, eval_docs)
        print(format_table(scores["exact"], f"\n{label}: exact span match, {len(MAIN_TYPES)} types"))
        print(format_table(scores["partial"], f"\n{label}: partial span match, {len(MAIN_TYPES)} types"))
        results[label] = {"exact_micro_f1": scores["exact"].micro.f1, "partial_micro_f1": scores["partial"].micro.f1}
        if scores["relations"].per_type:
            print(format_table(scores["relations"], f"\n{label}: relations, predicted entities"))
            print(format_table(scores["relations_on_gold_entities"], f"\n{label}: relations linking the gold entities"))
            results[label]["relations_micro_f1"] = scores["relations"].micro.f1
            results[label]["relations_on_gold_entities_micro_f1"] = scores["relations_on_gold_entities"].micro.f1
    if results:
        meta_path = args.out / "meta.json"
        info = json.loads(meta_path.read_text(encoding="utf-8"))
        info["scores"] = results
        meta_path.write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
