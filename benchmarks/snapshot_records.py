"""Write the parse records of every BioP2E dev/kb and wlp/dev protocol to a folder, or compare two such folders.

A check for speed work that must not change outputs: run `write` before a change and again after,
then `compare` the two folders; any file that differs (or is missing on one side) is listed.
Records are written with the batch CLI's own code (`protoact.cli.batch.run_batch`, `--format record`),
for `--conventions none` and `biop2e`, with and without retrieval from the bundled examples.

    PROTOACT_DATA_ROOT=../shared .venv/bin/python benchmarks/snapshot_records.py write /tmp/before
    PROTOACT_DATA_ROOT=../shared .venv/bin/python benchmarks/snapshot_records.py compare /tmp/before /tmp/after

`write --with-train` also writes the wlp/train protocols (the rules are tuned there, so it covers the
most rules). `write --jobs N` parses with N worker processes (`protoact parse --batch --jobs N`).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def folders(data_root: Path, with_train: bool = False) -> list[tuple[str, Path]]:
    found = [("biop2e-dev", data_root / "biop2e" / "dev"), ("biop2e-kb", data_root / "biop2e" / "kb"),
             ("wlp-dev", data_root / "wlp" / "dev")]
    if with_train:
        found.append(("wlp-train", data_root / "wlp" / "train"))
    return found


def write(out: Path, data_root: Path, jobs: int = 1, with_train: bool = False) -> None:
    from protoact.cli.batch import run_batch

    started = time.perf_counter()
    for conventions in ("none", "biop2e"):
        for no_rag in (True, False):
            for label, folder in folders(data_root, with_train):
                if not folder.is_dir():
                    sys.exit(f"{folder}: not found (set PROTOACT_DATA_ROOT)")
                dest = out / f"{conventions}-{'norag' if no_rag else 'rag'}" / label
                run_batch(folder, dest, backend="rules", fmt="record", conventions=conventions, kb=None,
                          no_rag=no_rag, top_k=5, progress=False, jobs=jobs)
    files = sum(1 for _ in out.rglob("*.json"))
    print(f"wrote {files} files under {out} in {time.perf_counter() - started:.1f} s")


def compare(a: Path, b: Path) -> int:
    left = {p.relative_to(a) for p in a.rglob("*.json")}
    right = {p.relative_to(b) for p in b.rglob("*.json")}
    bad = sorted(left ^ right)
    for rel in sorted(left & right):
        if (a / rel).read_bytes() != (b / rel).read_bytes():
            bad.append(rel)
    for rel in bad[:50]:
        print(f"DIFFERS: {rel}")
    print(f"{len(left & right)} files compared, {len(bad)} differ or are missing on one side")
    return 1 if bad else 0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    w = sub.add_parser("write")
    w.add_argument("out", type=Path)
    w.add_argument("--jobs", type=int, default=1, help="worker processes per batch (the outputs must not change)")
    w.add_argument("--with-train", action="store_true",
                   help="also the wlp/train protocols (the rules are tuned there; the widest coverage)")
    w.add_argument("--data-root", type=Path, default=Path(os.environ.get("PROTOACT_DATA_ROOT", REPO.parent / "shared")))
    c = sub.add_parser("compare")
    c.add_argument("a", type=Path)
    c.add_argument("b", type=Path)
    args = ap.parse_args()
    if args.cmd == "write":
        write(args.out, args.data_root, args.jobs, args.with_train)
    else:
        sys.exit(compare(args.a, args.b))


if __name__ == "__main__":
    main()
