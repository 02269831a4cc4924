"""How much of WLP's annotated measures the quantity reader finds.

For each gold entity of type Amount, Time, Temperature, Speed, Concentration (and Size, pH) in a
WLP split, it counts whether a found quantity overlaps it (found) and whether it covers the same
characters up to white space and brackets (exact), and whether the kind agrees with the gold type.
The reader's rules were developed on `wlp/train`; report `wlp/dev` as the held-out figure.

    .venv/bin/python benchmarks/bench_quantities.py [--split dev] [--show-misses 20]
"""

from __future__ import annotations

import argparse
import collections
import os
import time
from pathlib import Path

from protoact.quantities import Kind, find_quantities

GOLD_KINDS = {
    "Amount": {Kind.VOLUME, Kind.MASS, Kind.CELL_COUNT, Kind.COUNT, Kind.DENSITY},
    "Time": {Kind.DURATION},
    "Temperature": {Kind.TEMPERATURE},
    "Speed": {Kind.SPEED, Kind.FORCE, Kind.FLOW_RATE},
    "Concentration": {Kind.CONCENTRATION, Kind.PERCENT, Kind.RATIO, Kind.DENSITY},
    "Size": {Kind.LENGTH, Kind.SIZE, Kind.AREA, Kind.MESH, Kind.VOLUME},
    "pH": {Kind.PH},
}


def gold_entities(ann: Path) -> list[tuple[str, int, int, str]]:
    out = []
    for line in ann.read_text(encoding="utf-8").splitlines():
        if not line.startswith("T"):
            continue
        _, mid, text = line.split("\t", 2)
        parts = mid.split(" ")
        if ";" in mid:  # discontinuous spans: not a measure
            continue
        out.append((parts[0], int(parts[1]), int(parts[2]), text))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--split", default="dev")
    ap.add_argument("--data", default=os.environ.get("PROTOACT_DATA_ROOT", str(Path(__file__).resolve().parents[1].parent / "shared")))
    ap.add_argument("--show-misses", type=int, default=0)
    args = ap.parse_args()
    folder = Path(args.data) / "wlp" / args.split
    stats: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    misses: list[str] = []
    seconds = 0.0
    files = sorted(folder.glob("*.txt"))
    for txt in files:
        text = txt.read_text(encoding="utf-8")
        started = time.perf_counter()
        found = find_quantities(text)
        seconds += time.perf_counter() - started
        for etype, start, end, etext in gold_entities(txt.with_suffix(".ann")):
            if etype not in GOLD_KINDS or not any(ch.isdigit() for ch in etext):
                continue
            s = stats[etype]
            s["gold"] += 1
            hits = [q for q in found if q.span[0] < end and q.span[1] > start]
            if not hits:
                misses.append(f"{etype:13} {etext!r} in {text[max(0, start - 30):end + 20]!r}")
                continue
            s["found"] += 1
            q = hits[0]
            if q.kind in GOLD_KINDS[etype]:
                s["kind"] += 1
            if text[q.span[0]:q.span[1]].strip(" ()") == etext.strip(" ()"):
                s["exact"] += 1
    print(f"quantity reader vs WLP/{args.split} gold measures ({len(files)} protocols; rules developed on wlp/train)")
    print(f"{'type':14} {'gold':>6} {'found':>7} {'exact':>7} {'kind ok':>8}")
    total: collections.Counter = collections.Counter()
    for etype, s in sorted(stats.items()):
        total.update(s)
        print(f"{etype:14} {s['gold']:6d} {s['found'] / s['gold']:7.3f} {s['exact'] / s['gold']:7.3f} {s['kind'] / s['gold']:8.3f}")
    print(f"{'all':14} {total['gold']:6d} {total['found'] / total['gold']:7.3f} {total['exact'] / total['gold']:7.3f} "
          f"{total['kind'] / total['gold']:8.3f}")
    print(f"speed: {seconds * 1000 / len(files):.2f} ms per protocol")
    for m in misses[: args.show_misses]:
        print("  miss:", m)


if __name__ == "__main__":
    main()
