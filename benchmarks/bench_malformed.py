"""Malformed parameter values in the rules backend's programs for a folder of protocols.

Parses every `NAME.txt` of a folder (default `wlp/dev`) with the rules backend in process (no
knowledge base, no notes) and checks every value of every program item with
`protoact.quantities.values.malformed_reason` under the value kind the action space gives that key
("000g", ",5mL", a name that is nothing but a quantity). The values are those of the program as the
rules map it, before the backend's validity repair (which drops every item the validator rejects,
malformed ones included, and warns); the repair's dropped items are counted too, as are values the
value kind's pattern rejects for another reason (a range of volumes "1-2mL"). Prints the counts, the
count per reason, and with `--show N` the first N malformed values with their key (the values only,
never the text).

    .venv/bin/python benchmarks/bench_malformed.py [--data ../shared/wlp/dev] [--show 20]

The rules parser was developed on BioP2E dev/kb and the project's examples; the quantity reader on
WLP train. WLP dev was read while developing the quantity reader, so this is not a held-out figure.
"""

from __future__ import annotations

import argparse
import os
from collections import Counter
from pathlib import Path
from typing import Any

from protoact.action_space.spec import load_action_space
from protoact.pipeline import run_pipeline
from protoact.pipeline.rules import RulesBackend
from protoact.quantities.values import malformed_reason


def _items(program: dict[str, Any]):
    for stage in program.get("stages", []):
        for monitor in stage.get("monitor", []) or []:
            yield "monitor", monitor
        for action in stage.get("subtasks", []) or []:
            yield "action", action


def checked_values(program: dict[str, Any]) -> list[tuple[str, str, str, str | None, str | None]]:
    """(primitive, key, value, malformed reason, any reason its value kind rejects it) per value."""
    space = load_action_space()
    out = []
    for item_kind, item in _items(program):
        label = "action" if item_kind == "action" else "type"
        spec = space.primitive(item_kind, str(item.get(label, "")))
        if spec is None:
            continue
        for key, value in item.items():
            kind = space.kind_of(spec, key) if key != label and isinstance(value, str) else None
            if kind is not None:
                out.append((spec.name, key, value, malformed_reason(kind.name, value), kind.check(value, space)))
    return out


def main() -> None:
    root = os.environ.get("PROTOACT_DATA_ROOT", str(Path(__file__).resolve().parents[1].parent / "shared"))
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", default=str(Path(root) / "wlp" / "dev"))
    ap.add_argument("--show", type=int, default=0)
    args = ap.parse_args()
    files = sorted(Path(args.data).glob("*.txt"))
    backend = RulesBackend()
    found: list[tuple[str, str, str, str, str]] = []
    values = failed = invalid = dropped = 0
    for path in files:
        text = path.read_text(encoding="utf-8")
        try:
            raw = run_pipeline(text, backend=backend, use_rag=False, use_schema=False).schema.program
            final = run_pipeline(text, backend=backend, use_rag=False).schema
        except Exception as exc:  # a protocol the rules refuse counts apart, the run goes on
            failed += 1
            print(f"{path.name}: not parsed ({type(exc).__name__})")
            continue
        values += sum(1 for _, item in _items(raw) for v in item.values() if isinstance(v, str))
        checked = checked_values(raw)
        found.extend((path.name, prim, key, value, bad) for prim, key, value, bad, _ in checked if bad)
        invalid += sum(1 for *_, rejected in checked if rejected)
        dropped += sum(1 for w in final.info.warnings if w.startswith("dropped invalid item"))
    print(f"{len(files)} protocols from {args.data} ({failed} not parsed), {values} values in the mapped "
          f"programs: {len(found)} malformed, {invalid} rejected by their value kind in all; "
          f"{dropped} items dropped by the validity repair")
    reasons = Counter(r.removeprefix(repr(v)).strip() for _, _, _, v, r in found)
    for reason, n in reasons.most_common():
        print(f"  {n:4d}  {reason}")
    for name, prim, key, value, _ in found[:args.show]:
        print(f"  {name}: {prim}.{key} = {value!r}")


if __name__ == "__main__":
    main()
