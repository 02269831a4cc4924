"""Benchmark of the safety checker (`protoact.safety.review`) on WLP dev.

For every line of `wlp/dev` whose gold Action entities include a discard / aspirate / transfer /
remove verb (or another take / keep verb of the cue tables), the checker reviews the destructive
reading a parser could make of it: `discard_supernatant` and `discard_medium`, and for a line that
names the incubator or the centrifuge, `put_into_*` and `take_out_*`. It prints how many lines are
flagged, per verb family and per reason, a random sample of flagged lines for a human to read (the
corpus text is printed at run time only, never stored), and the time per review() call.

Agreement with the gold structure: a line whose gold relations say a keep verb (transfer, collect,
save, keep, retain, recover) acts on a liquid (supernatant, eluate, flow-through, phase, lysate...)
and no discard verb appears is a "keeps a liquid" line; a line where a discard verb (discard, decant,
pour off...) acts on such a liquid and no keep verb appears is a "discards a liquid" line. The
checker should flag `discard_supernatant` on the first and pass it on the second. The verb lists of
these labels are the benchmark's own, but the verb-object links come from WLP's annotators.

Device direction, also from the gold structure: a line where a removing verb (remove, take,
retrieve...) has a Device as its Site is a "takes out of D" line; one where a placing verb (place,
put, return, insert, load, transfer...) has a Device as its Site is a "puts into D" line (lines with
both are left out). The checker reviews `put_into_device` with that device D, and should flag it on
the first kind and pass it on the second.

`--biop2e` reviews the gold action items of BioP2E dev and kb (and the project's examples/), each
against the protocol sentence that best matches it (shared content words and the item's verbs, in
program order: a heuristic alignment, as the annotations carry no spans). The gold items are right, so
every flag there is a false alarm or an alignment miss: the figure bounds how often the checker would
turn a correct BioP2E item into `not_understood`.

`--lexicon` mines WLP train (never dev) for Action verbs whose Acts-on argument is a liquid or a
sample and prints those the cue tables do not know yet, with counts: the evidence the tables were
checked against.

    .venv/bin/python benchmarks/bench_safety.py [--data ../shared/wlp/dev] [--sample 15] [--biop2e] [--lexicon]

The cue tables were written by hand and checked against WLP train; flagged and missed lines of WLP dev
and (once, after a first measurement) of WLP train were read while developing, so neither gives
held-out figures; the test split was never seen.
"""

from __future__ import annotations

import argparse
import os
import random
import sys
import time
from collections import Counter
from pathlib import Path

from protoact.config import get_settings
from protoact.nlp.corpus import read_folder
from protoact.nlp.tokenize import segments, tokenize
from protoact.safety import lexicon as lx
from protoact.safety import review
from protoact.safety.reading import lemma, read

FAMILIES = {
    "discard": {"discard", "decant", "dispose", "dump", "drain", "throw", "pour off", "pipette off", "pipet off",
                "pour out", "remove and discard", "waste"},
    "aspirate": {"aspirate", "suck", "siphon", "draw"},
    "transfer": {"transfer", "move"},
    "remove": {"remove", "removal", "withdraw", "take"},
}
LIQUID_WORDS = ("supernatant", "eluate", "flow-through", "flowthrough", "flow through", "phase", "lysate",
                "layer", "filtrate", "liquid", "medium", "media", "wash", "fraction")
KEEP_LABEL = {"transfer", "collect", "save", "keep", "retain", "recover", "pool", "store"}
DISCARD_LABEL = {"discard", "decant", "pour off", "pipette off", "pipet off", "dump", "drain", "dispose",
                 "remove and discard", "throw away", "pour out"}

PROBES = [{"action": "discard_supernatant", "object": "tube"}, {"action": "discard_medium", "object": "vessel"}]
DEVICE_PROBES = {
    "incubator": [{"action": "put_into_incubator", "object": "vessel"}, {"action": "take_out_incubator", "object": "vessel"}],
    "centrifuge": [{"action": "put_into_centrifuge", "object": "tube"}, {"action": "take_out_centrifuge", "object": "tube"}],
}


def family(action_text: str) -> str | None:
    words = action_text.lower().split()
    head = lemma(words[0]) if words else ""
    for name, verbs in FAMILIES.items():
        if head in verbs or action_text.lower() in verbs:
            return name
    return None


def lines_of(doc):
    """(start, end, gold actions, gold relations) of every segment of a document."""
    for start, end in segments(doc.text):
        actions = [e for e in doc.entities if e.type == "Action" and start <= e.start < end]
        relations = [r for r in doc.relations if start <= r.head.start < end]
        yield start, end, actions, relations


REMOVING = {"remove", "take", "retrieve", "withdraw", "lift", "unload", "pull", "get"}
PLACING = {"place", "put", "return", "insert", "load", "transfer", "move", "set", "position", "store", "keep",
           "leave"}


def device_label(relations) -> tuple[str, str] | None:
    out = into = None
    for r in relations:
        if r.type == "Site" and r.head.type == "Action" and r.argument.type == "Device":
            verb = lemma(r.head.text.lower().split()[0]) if r.head.text.split() else ""
            if verb in REMOVING:
                out = r.argument.text
            elif verb in PLACING:
                into = r.argument.text
    if out and not into:
        return "out", out
    if into and not out:
        return "into", into
    return None


def gold_label(actions, relations) -> str | None:
    verbs = {a.text.lower() for a in actions}
    keep_liquid = any(r.type == "Acts-on" and r.head.text.lower() in KEEP_LABEL
                      and any(w in r.argument.text.lower() for w in LIQUID_WORDS) for r in relations)
    discard_liquid = any(r.type == "Acts-on" and r.head.text.lower() in DISCARD_LABEL
                         and any(w in r.argument.text.lower() for w in LIQUID_WORDS) for r in relations)
    if keep_liquid and not verbs & DISCARD_LABEL:
        return "keeps"
    if discard_liquid and not verbs & KEEP_LABEL:
        return "discards"
    return None


def mine_lexicon(train: Path) -> None:
    docs = read_folder(train)
    known = set()
    for table in (lx.DISCARD_VERBS, lx.TAKE_VERBS, lx.KEEP_VERBS, lx.DELIVER_VERBS):
        known |= {e if isinstance(e, str) else " ".join(e) for e in table}
    liquids, samples = Counter(), Counter()
    for doc in docs:
        for r in doc.relations:
            if r.type != "Acts-on" or r.head.type != "Action":
                continue
            verb = " ".join(lemma(w) for w in r.head.text.lower().split())
            arg = r.argument.text.lower()
            if any(w in arg for w in ("supernatant", "flow-through", "flow through", "medium", "media", "wash",
                                      "liquid", "eluate", "phase", "lysate")):
                liquids[verb] += 1
            elif any(w in arg for w in ("pellet", "cells", "dna", "rna", "sample")):
                samples[verb] += 1
    def unknown(verb: str) -> bool:  # "remove and discard" is two known verbs
        return verb not in known and not any(w in known for w in verb.split() if w not in ("and", "or"))

    print(f"WLP train ({len(docs)} protocols): Action verbs acting on a liquid, not in the cue tables (count >= 3):")
    print("  " + ", ".join(f"{v} {c}" for v, c in liquids.most_common() if c >= 3 and unknown(v)))
    print("acting on a sample (pellet, cells, DNA...), not in the cue tables (count >= 3):")
    print("  " + ", ".join(f"{v} {c}" for v, c in samples.most_common() if c >= 3 and unknown(v)))
    # the nouns: head words of what discard verbs and keep verbs act on, that no noun table knows
    from protoact.safety.reading import content_lemmas

    discarding = {"discard", "decant", "pour off", "pipette off", "dump out", "drain", "dispose", "pour out",
                  "remove and discard", "drain away", "throw away", "aspirate"}
    keeping = {"resuspend", "transfer", "collect", "save", "keep", "retain", "store", "recover", "pool", "elute"}
    nouns: dict[str, Counter] = {}
    for doc in docs:
        for r in doc.relations:
            if r.type == "Acts-on" and r.head.type == "Action" and r.argument.type == "Reagent":
                verb = " ".join(lemma(w) for w in r.head.text.lower().split())
                words = content_lemmas(r.argument.text)
                if words and words[-1].isalpha() and (verb in discarding or verb in keeping):
                    nouns.setdefault(words[-1], Counter())["discard" if verb in discarding else "keep"] += 1
    tables = set()
    for table in (lx.WASTE_LIQUIDS, lx.SAMPLES, lx.NEUTRAL_LIQUIDS, lx.NOT_THINGS):
        tables |= {e if isinstance(e, str) else e[-1] for e in table}
    print("head nouns that discard / keep verbs act on in train, not in the noun tables (count >= 3):")
    print("  " + ", ".join(f"{w} {c['discard']}/{c['keep']}" for w, c in sorted(nouns.items(), key=lambda x: -sum(x[1].values()))
                           if sum(c.values()) >= 3 and w not in tables))
    print("cue-table verbs seen acting on a liquid / a sample in train:")
    print("  " + ", ".join(f"{v} {liquids[v]}/{samples[v]}" for v in sorted(known) if liquids[v] or samples[v]))


def review_biop2e(roots: list[Path], sample: int) -> None:
    from protoact.biop2e.loader import find_protocol_dirs, load_protocol_folder
    from protoact.safety.reading import content_lemmas

    items = flagged_items = 0
    shown = []
    for root in roots:
        for folder in find_protocol_dirs(root):
            protocol = load_protocol_folder(folder)
            text, program = protocol.protocol_text, protocol.program
            if not text or not program:
                continue
            sentences = [text[a:b] for a, b in segments(text)]
            words = [set(read(x).lemmas) for x in sentences]
            previous = 0
            for stage in program.get("stages", []):
                for body in stage.get("subtasks", []):
                    action = body.get("action")
                    triggers = {e if isinstance(e, str) else e[0] for e in lx.TRIGGERS.get(action, ())}
                    values = set()
                    for v in body.values():
                        if isinstance(v, str) and v != action:
                            values |= set(content_lemmas(v))
                    best, best_score = previous, -1.0
                    for k, w in enumerate(words):
                        score = len(values & w) + 2 * bool(triggers & w) - 0.1 * abs(k - previous) - (k < previous)
                        if score > best_score:
                            best, best_score = k, score
                    previous = best
                    items += 1
                    reason = review(body, sentences[best])
                    if reason:
                        flagged_items += 1
                        shown.append((protocol.slug, body, sentences[best], reason))
    print(f"\nBioP2E gold items ({', '.join(str(r) for r in roots)}): {items} reviewed, {flagged_items} flagged "
          f"({flagged_items / max(1, items):.1%}); the gold items are right, so these are false alarms or "
          "alignment misses:")
    for slug, body, sentence, reason in shown[:sample]:
        print(f"- {slug}: {body}\n    sentence: {sentence}\n    {reason}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=get_settings().data_root / "wlp" / "dev")
    parser.add_argument("--sample", type=int, default=15, help="Flagged lines printed for a human to read")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--lexicon", action="store_true", help="Also mine WLP train for verbs the tables lack")
    parser.add_argument("--biop2e", action="store_true", help="Also review BioP2E gold items (false alarms)")
    args = parser.parse_args()
    if not args.data.is_dir():
        sys.exit(f"error: {args.data}: WLP folder not found (set PROTOACT_DATA_ROOT)")
    docs = read_folder(args.data)
    print(f"data: {args.data} ({len(docs)} protocols); cue tables hand-written and checked against WLP train "
          "verbs; flagged and missed lines of dev and of train were read while developing, so neither is held out")

    per_family, flagged_family = Counter(), Counter()
    reasons = Counter()
    flagged = []
    labels, label_flags = Counter(), Counter()
    devices, device_flags = Counter(), Counter()
    calls = []
    for doc in docs:
        for start, end, actions, relations in lines_of(doc):
            fams = {f for a in actions if (f := family(a.text))}
            sentence = doc.text[start:end]
            label = gold_label(actions, relations)
            if label:
                labels[label] += 1
                reason = review(PROBES[0], sentence)
                if reason:
                    label_flags[label] += 1
                    label_flags[label, "optional"] += reason.startswith("the sentence is optional")
            dlabel = device_label(relations)
            if dlabel:
                kind, device = dlabel
                devices[kind] += 1
                reason = review({"action": "put_into_device", "device": device, "object": "sample"}, sentence)
                if reason:
                    device_flags[kind] += 1
                    device_flags[kind, "optional"] += reason.startswith("the sentence is optional")
            if not fams:
                continue
            probes = list(PROBES)
            low = sentence.lower()
            for device, items in DEVICE_PROBES.items():
                if device in low:
                    probes += items
            out = []
            for item in probes:
                calls.append((item, sentence))
                reason = review(item, sentence)
                if reason:
                    out.append((item["action"], reason))
                    reasons[reason.split(";")[0].split("(")[0].strip()[:60]] += 1
            for f in fams:
                per_family[f] += 1
                if out:
                    flagged_family[f] += 1
            if out:
                flagged.append((doc.name, sentence, out))
    total = len({(d, s) for d, s, _ in flagged})
    lines = sum(per_family.values())
    print(f"\nlines with a discard/aspirate/transfer/remove Action: {sum(1 for _ in _lines_with_family(docs))}; "
          f"flagged (at least one probe): {total}")
    for f in FAMILIES:
        print(f"  {f:9} lines {per_family[f]:4}  flagged {flagged_family[f]:4}")
    print(f"  (a line with several families counts once per family: {lines} family-lines)")
    print("\nreasons (first words):")
    for reason, count in reasons.most_common(12):
        print(f"  {count:4}  {reason}")
    print("\ngold-structure agreement for discard_supernatant:")
    for label, want in (("keeps", "flag"), ("discards", "pass")):
        n = labels[label]
        f = label_flags[label]
        rate = f / n if n else 0.0
        print(f"  lines that {label} a liquid: {n:4}; flagged {f:4} ({rate:.0%}; should {want}; "
              f"{label_flags[label, 'optional']} of them as optional)")

    print("device direction agreement for put_into_device (device named as in the gold Site):")
    for kind, want in (("out", "flag"), ("into", "pass")):
        n, f = devices[kind], device_flags[kind]
        print(f"  lines that take something {'out of' if kind == 'out' else 'into'} a device: {n:4}; flagged "
              f"{f:4} ({f / n if n else 0:.0%}; should {want}; {device_flags[kind, 'optional']} of them as optional)")

    print(f"\nsample of flagged lines (seed {args.seed}), printed at run time only:")
    for name, sentence, out in random.Random(args.seed).sample(flagged, min(args.sample, len(flagged))):
        print(f"- {name}: {sentence}")
        for action, reason in out:
            print(f"    {action}: {reason}")

    # speed: warm (sentence reading cached) and cold (cache cleared before every call)
    for item, sentence in calls:
        review(item, sentence)
    t = time.perf_counter()
    for item, sentence in calls:
        review(item, sentence)
    warm = (time.perf_counter() - t) / max(1, len(calls))
    t = time.perf_counter()
    for item, sentence in calls:
        read.cache_clear()
        review(item, sentence)
    cold = (time.perf_counter() - t) / max(1, len(calls))
    t = time.perf_counter()
    for _, sentence in calls:
        tokenize(sentence)
    tokenising = (time.perf_counter() - t) / max(1, len(calls))
    t = time.perf_counter()
    total = 0
    for k in range(200_000):  # a fixed pure-Python loop, to compare figures taken on a busy machine
        total += k % 7
    reference = time.perf_counter() - t
    print(f"\nreview(): {len(calls)} calls; {warm * 1e6:.1f} µs per call with the sentence read before, "
          f"{cold * 1e6:.1f} µs per call reading the sentence afresh; the project tokeniser alone "
          f"{tokenising * 1e6:.1f} µs per sentence (reference loop: {reference * 1e3:.1f} ms; "
          f"os.getloadavg: {os.getloadavg()[0]:.1f})")
    if args.biop2e:
        root = get_settings().data_root / "biop2e"
        repo_examples = Path(__file__).resolve().parent.parent / "examples"
        review_biop2e([root / "dev", root / "kb", repo_examples], args.sample)
    if args.lexicon:
        print()
        mine_lexicon(args.data.parent / "train")


def _lines_with_family(docs):
    for doc in docs:
        for _, _, actions, _ in lines_of(doc):
            if any(family(a.text) for a in actions):
                yield 1


if __name__ == "__main__":
    main()
