"""Faithfulness of the `rules` backend's parse records on the WLP corpus (protocols.io protocols).

For every protocol of the chosen WLP splits (`$PROTOACT_DATA_ROOT/wlp/<split>/NAME.txt` with brat
gold `NAME.ann`), runs the pipeline (no retrieval, no notes) with `--conventions none` (default) and
prints, per split:

- measured values (volume, time, temperature, force, speed, ...) in the programs, and how many have
  no origin (must be 0), how many have a text origin whose span does not contain an equivalent
  quantity (must be 0), and how many come from a convention (0 with `none`);
- name values (objects, reagents, places) whose words the text does not contain (reported, no target);
- the containers, liquids and devices of subtasks (unnamed roles and the robot's own places aside) that
  are written as no phrase of the text, e.g. a planner's "new centrifuge tube" (reported, no target);
- malformed values (`protoact.quantities.malformed_reason`; must be 0);
- non-blank lines with no sentence record (`protoact.provenance.uncovered_lines`; must be 0);
- recall of the gold Amount / Time / Temperature / Speed entities that lie in sentences whose record
  is `mapped`: an entity counts as reached when the text span of a measured value (volume, duration,
  temperature, force, speed, ...) overlaps it; a symbolic placeholder ("appropriate volume", whose
  origin is the whole sentence) and a name (object, reagent) do not count (target >= 0.90). The
  looser figure of earlier versions (any text-origin span) is printed beside it;
- a miss breakdown: every gold entity of a mapped sentence that no value reaches, classified
  (`classify_miss`, `MISS_CAUSES`: not read by the quantity reader, a kind no field takes, a symbolic
  value or a range no item carries, no item of the sentence with a field of its kind, the field
  holding another value of the sentence, ...), per gold type, with the most frequent spans;
- sentence status counts.

The rules were tuned on BioP2E dev, kb and the project's examples/; the stated-settings mechanism
(`faithful.attach_stated_values`), the ranges and symbols of the action space and the reader's
additions of the value-recall round were developed looking at the misses of WLP train only: WLP
dev is unseen. No assertion on numbers: this script prints figures.

    PROTOACT_DATA_ROOT=/work/shared .venv/bin/python benchmarks/bench_faithfulness.py [--splits dev train] [--limit N]
"""

from __future__ import annotations

import argparse
import re
import time
from collections import Counter
from pathlib import Path

from protoact.action_space.spec import load_action_space
from protoact.config import get_settings
from protoact.nlp.brat import read_ann
from protoact.pipeline import run_pipeline
from protoact.pipeline.record import build_record
from protoact.pipeline.rules import RulesBackend
from protoact.pipeline.rules.faithful import MEASURED, _kind_of, value_problems
from protoact.provenance import uncovered_lines
from protoact.quantities import Kind, find_quantities, malformed_reason

GOLD_TYPES = ("Amount", "Time", "Temperature", "Speed")

# the action-space value kind a quantity kind would fill (None: no field of any primitive takes it)
_FIELD_KIND = {Kind.VOLUME: "volume", Kind.DURATION: "duration", Kind.TEMPERATURE: "temperature", Kind.SPEED: "speed",
               Kind.FORCE: "force", Kind.PERCENT: "percentage", Kind.DENSITY: "density", Kind.WAVELENGTH: "wavelength",
               Kind.SIZE: "size"}
MISS_CAUSES = {
    "not_read": "the quantity reader read no quantity there",
    "no_kind": "read, but no primitive of the action space has a field of its kind (mass, concentration, ...)",
    "container_size": "read as the size of a container ('a 1.5 mL tube'), which no amount field takes",
    "symbolic": "a symbolic value (room temperature, overnight, on ice) no item of the sentence carries",
    "range_or_bound": "a range or bound the action space cannot spell for that kind",
    "no_field": "read, but no item of the sentence has a field of its kind (e.g. a wait's temperature)",
    "field_other_value": "an item of the sentence has a field of its kind, holding another value of the sentence "
                         "(a second operation or a second value of the sentence not mapped to its own item)",
    "alternative_unit": "the run carries the same setting stated the other way (rpm beside x g): one field takes one",
    "origin_elsewhere": "an item holds the same value, but its origin points to another sentence",
    "symbolic_placeholder": "the field holds a symbolic placeholder ('appropriate volume') though the sentence states it",
    "other": "other",
}


def _overlaps(a: tuple[int, int], b: tuple[int, int]) -> bool:
    return a[0] < b[1] and b[0] < a[1]


def _field_kinds(body: dict) -> set[str]:
    """The value kinds the fields of an item's primitive take (set_device: its known extra keys too)."""
    space = load_action_space()
    item_kind = "monitor" if "type" in body and "action" not in body else "action"
    spec = space.primitive(item_kind, str(body.get("type" if item_kind == "monitor" else "action")))
    if spec is None:
        return set()
    kinds = {space.value_kinds[p.kind].name for p in spec.parameters.values()}
    return kinds | (set(spec.extra.known_kinds.values()) if spec.extra.allowed else set())


def classify_miss(text: str, span: tuple[int, int], sentence: tuple[int, int], items: list[tuple[dict, dict]]) -> str:
    """Why the gold quantity at `span` (in the mapped `sentence`) is reached by no trace value; `items`
    are the (body, trace values) of the program items planned from that sentence."""
    read = [q for q in find_quantities(text[sentence[0]:sentence[1]])
            if _overlaps(span, (sentence[0] + q.span[0], sentence[0] + q.span[1]))]
    if not read:
        return "not_read"
    q = read[0]
    if q.attributive:
        return "container_size"
    kind = _FIELD_KIND.get(q.kind)
    if kind is None:
        return "no_kind"
    holders = [(b, v, k) for b, v in items for k in b if k not in ("action", "type") and _kind_of(b, k)[0] == kind]
    if q.symbolic:
        return "symbolic"
    if q.canonical() is None or q.bound:
        return "range_or_bound"
    if kind in ("speed", "force"):
        other = "force" if kind == "speed" else "speed"
        if any(_kind_of(b, k)[0] == other and (o := v.get(k)) and o["origin"] == "text" and _overlaps(tuple(o["span"]), sentence)
               for b, v in items for k in b if k not in ("action", "type")):
            return "alternative_unit"
    if not any(kind in _field_kinds(b) for b, _v in items):
        return "no_field"
    for b, vals, k in holders:
        o = vals.get(k)
        if str(b[k]).startswith("appropriate"):
            return "symbolic_placeholder"
        if o and o["origin"] == "text" and not _overlaps(tuple(o["span"]), sentence) and q.canonical() == str(b[k]):
            return "origin_elsewhere"
    if any(o and o["origin"] == "text" and _overlaps(tuple(o["span"]), sentence)
           for b, vals, k in holders for o in [vals.get(k)]):
        return "field_other_value"
    return "other"


def run_split(folder: Path, conventions: str, limit: int | None) -> dict:
    backend = RulesBackend(conventions)
    load_action_space()
    misses: Counter = Counter()
    miss_examples: dict[str, list[str]] = {}
    c: Counter = Counter()
    statuses: Counter = Counter()
    examples: dict[str, list[str]] = {"no_origin": [], "bad_span": [], "malformed": [], "uncovered": [], "errors": [], "things_no_phrase": []}
    files = sorted(folder.glob("*.txt"))[: limit or None]
    started = time.perf_counter()
    for path in files:
        text = path.read_text(encoding="utf-8")
        try:
            result = run_pipeline(text, None, backend=backend, retriever=None, use_rag=False)
        except Exception as exc:  # a crash is a finding: count it and go on
            c["errors"] += 1
            examples["errors"].append(f"{path.name}: {type(exc).__name__}: {exc}"[:200])
            continue
        rec = build_record(result)
        c["protocols"] += 1
        program, trace, sentences = rec["program"], rec["trace"], rec["sentences"]
        folded = _fold(text)

        def body_of(p: str, program: dict = program) -> dict:
            parts = p.strip("/").split("/")
            return program["stages"][int(parts[1])][parts[2]][int(parts[3])]
        by_path = {t["path"]: t for t in trace}
        for s, stage in enumerate(program["stages"]):
            for field_ in ("monitor", "subtasks"):
                for i, body in enumerate(stage[field_]):
                    entry = by_path.get(f"/stages/{s}/{field_}/{i}", {"values": {}})
                    for key, value in body.items():
                        if key in ("action", "type"):
                            continue
                        kind, _ = _kind_of(body, key)
                        if malformed_reason(kind, str(value)):
                            c["malformed"] += 1
                            examples["malformed"].append(f"{path.name}: {key}={value!r}")
                        origin = entry["values"].get(key)
                        group = "measured" if kind in MEASURED else "name"
                        c[f"{group}_values"] += 1
                        if field_ == "subtasks" and key in _THING_KEYS and isinstance(value, str) and not _placeholder(value):
                            c["things"] += 1
                            if not _is_phrase_of(value, folded):
                                c["things_no_phrase"] += 1
                                examples["things_no_phrase"].append(f"{path.name}: {body.get('action')}.{key}={value!r}")
                        if origin is None:
                            c[f"{group}_no_origin"] += 1
                            if group == "measured":
                                examples["no_origin"].append(f"{path.name}: {body.get('action') or body.get('type')}.{key}={value!r}")
                        elif origin["origin"] == "convention":
                            c[f"{group}_convention"] += 1
                        elif group == "measured" and origin["origin"] == "text" and not any(
                                a <= origin["span"][0] and origin["span"][1] <= b for a, b in entry.get("source", [])):
                            c["measured_carried"] += 1  # stated in an earlier sentence the item's sentence refers back to
        bad = value_problems(text, trace, program)
        c["bad_span"] += len(bad)
        examples["bad_span"].extend(f"{path.name}: {b}" for b in bad)
        missing = uncovered_lines(text, [tuple(x["span"]) for x in sentences])
        c["uncovered_lines"] += len(missing)
        examples["uncovered"].extend(f"{path.name}: {text[a:b][:60]!r}" for a, b in missing)
        c["lines"] += sum(1 for ln in text.splitlines() if ln.strip())
        statuses.update(x["status"] for x in sentences)
        c["partly_unread"] += sum(1 for x in sentences if x["status"] == "mapped" and x.get("unread"))
        left_out = [tuple(v["span"]) for x in sentences if x["status"] == "mapped" for v in x.get("values_left_out", ())]
        c["with_left_out"] += sum(1 for x in sentences if x["status"] == "mapped" and x.get("values_left_out"))
        c["left_out"] += len(left_out)
        mapped = [tuple(x["span"]) for x in sentences if x["status"] == "mapped"]
        # a value reaches a gold entity when its text span overlaps it; a symbolic placeholder ("appropriate
        # volume", whose origin is the whole sentence asking for an unstated amount) states no quantity and a
        # name (an object, a reagent) is no setting: neither counts
        value_spans = [tuple(o["span"]) for t in trace for key, o in t["values"].items() if o["origin"] == "text"
                       and _kind_of(body_of(t["path"]), key)[0] in MEASURED
                       and not str(body_of(t["path"])[key]).startswith("appropriate ")]
        any_spans = [tuple(o["span"]) for t in trace for o in t["values"].values() if o["origin"] == "text"]
        ann = path.with_suffix(".ann")
        if ann.is_file():
            for e in read_ann(ann, text):
                if e.type not in GOLD_TYPES:
                    continue
                span = (e.start, e.end)
                c["gold"] += 1
                if any(_overlaps(span, m) for m in mapped):
                    c["gold_in_mapped"] += 1
                    if any(_overlaps(span, v) for v in any_spans):
                        c["gold_reached_any"] += 1
                    if any(_overlaps(span, v) for v in value_spans):
                        c["gold_reached"] += 1
                        continue
                    sentence = next(m for m in mapped if _overlaps(span, m))
                    items = [(body_of(t["path"]), t["values"]) for t in trace
                             if any(_overlaps(tuple(x), sentence) for x in t["source"])]
                    cause = classify_miss(text, span, sentence, items)
                    c["missed_listed"] += any(_overlaps(span, v) for v in left_out)
                    misses[(e.type, cause)] += 1
                    misses[("all", cause)] += 1
                    miss_examples.setdefault(cause, []).append(text[span[0]:span[1]][:30])
    c["seconds"] = time.perf_counter() - started
    return {"counts": c, "statuses": statuses, "examples": examples, "misses": misses, "miss_examples": miss_examples}


def report(name: str, r: dict) -> None:
    c, st = r["counts"], r["statuses"]
    print(f"\n== WLP {name}: {c['protocols']} protocols parsed, {c['errors']} crashed, {c['seconds']:.1f} s")
    print(f"  measured values: {c['measured_values']}; no origin: {c['measured_no_origin']} (target 0); "
          f"text origin whose span lacks the value: {c['bad_span']} (target 0); from a convention: {c['measured_convention']}; "
          f"stated in an earlier sentence that the item's sentence refers back to, or that sets the same device: {c['measured_carried']}")
    print(f"  name values: {c['name_values']}; words not found in the text: {c['name_no_origin']}; from a convention: {c['name_convention']}")
    print(f"  containers, liquids and devices of subtasks (unnamed roles and the robot's places aside): {c['things']}; "
          f"written as no phrase of the text (a 'supernatant in X' as X): {c['things_no_phrase']}"
          + (f" ({c['things_no_phrase'] / c['things']:.1%})" if c["things"] else ""))
    print(f"  malformed values: {c['malformed']} (target 0)")
    print(f"  non-blank lines: {c['lines']}; without a sentence record: {c['uncovered_lines']} (target 0)")
    recall = c["gold_reached"] / c["gold_in_mapped"] if c["gold_in_mapped"] else float("nan")
    print(f"  gold {'/'.join(GOLD_TYPES)} entities: {c['gold']}; in mapped sentences: {c['gold_in_mapped']}; "
          f"reached by a measured program value: {c['gold_reached']}; recall {recall:.3f} (target >= 0.90)")
    loose = c["gold_reached_any"] / c["gold_in_mapped"] if c["gold_in_mapped"] else float("nan")
    print(f"  (counting any text-origin value span, placeholders and names included, as before: {loose:.3f})")
    total = sum(st.values()) or 1
    print("  sentence statuses: " + ", ".join(f"{k} {v} ({v / total:.0%})" for k, v in st.most_common()))
    print(f"  mapped sentences with a part no operation was read from (listed in the record's `unread`): {c['partly_unread']}")
    print(f"  mapped sentences stating a volume/time/temperature/force/speed no program value carries (listed in the "
          f"record's `values_left_out`): {c['with_left_out']}, {c['left_out']} values")
    misses, total_missed = r["misses"], sum(v for (t, _c), v in r["misses"].items() if t == "all")
    if total_missed:
        print(f"  misses (gold entities in mapped sentences reached by no value): {total_missed}; listed in the record's "
              f"`values_left_out`: {c['missed_listed']}")
        print("    " + f"{'cause':<22}" + "".join(f"{t:>12}" for t in (*GOLD_TYPES, "all")) + "  e.g.")
        for cause in MISS_CAUSES:
            if not misses[("all", cause)]:
                continue
            eg = Counter(r["miss_examples"][cause]).most_common(4)
            print("    " + f"{cause:<22}" + "".join(f"{misses[(t, cause)]:>12}" for t in (*GOLD_TYPES, "all"))
                  + "  " + ", ".join(repr(x) for x, _n in eg))
        print("    causes: " + "; ".join(f"{k}: {v}" for k, v in MISS_CAUSES.items()))
    for key, items in r["examples"].items():
        if items:
            print(f"  e.g. {key}: " + " | ".join(items[:4]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--splits", nargs="+", default=["dev", "train"])
    ap.add_argument("--conventions", default="none", choices=["none", "biop2e"])
    ap.add_argument("--limit", type=int, default=None, help="only the first N protocols of each split")
    args = ap.parse_args()
    root = Path(get_settings().data_root) / "wlp"
    print(f"rules backend, --conventions {args.conventions}, no retrieval, no notes. The rules were tuned on BioP2E "
          "dev/kb and examples/; the value-recall mechanisms on the misses of WLP train and on protocols the sessions "
          "wrote; WLP dev was not tuned on (its sentences were read in record diffs of all files, and one rule, 'a "
          "50-µL aliquot of X', was prompted by a dev sentence so read).")
    for split in args.splits:
        report(split, run_split(root / split, args.conventions, args.limit))


_THING_KEYS = ("object", "place", "source", "target", "container", "plate", "reagent", "diluent", "device", "filter_tool")
_ROBOT_PLACES = ("workspace", "microscopic observation area", "waste container", "centrifuge", "incubator")


def _fold(text: str) -> str:
    return re.sub(r"\s+", " ", text.lower())


def _placeholder(value: str) -> bool:
    return value.startswith("unnamed ") or value in _ROBOT_PLACES


def _is_phrase_of(value: str, folded_text: str) -> bool:
    """Does the text write this name as it stands (the planner's "new centrifuge tube" is no phrase of a text
    that says "centrifuge for 5 min" and "the tube")?"""
    return re.sub(r"^supernatant in ", "", _fold(value)) in folded_text


if __name__ == "__main__":
    main()
