"""Clause-opening verbs learned from annotated protocols.

A hand list of verbs that open a coordinated clause ("add the buffer and spin for 1 min") covers
the verbs its author thought of. This module learns the list from the WLP corpus instead: a word
counts when it follows a coordinating "and" (or a comma) often enough in the training split, and
is annotated as an Action nearly every time it does. A second list holds the verbs that, written
with a capital after a lower-case word, start a new instruction whose full stop is missing
("... to stop the trypsin Centrifuge at 500 rpm").

The learned lists ship as `models/wlp-verbs.json` (words and counts only, no corpus text), made by
`python -m protoact.nlp.verbs --train ../shared/wlp/train`; a test relearns them from the data
folder and compares.
"""

from __future__ import annotations

import argparse
import json
import re
from collections import Counter
from collections.abc import Iterable
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the parser loads the shipped lists only; the corpus reader is for learning them
    from protoact.nlp.corpus import Document

SHIPPED_VERBS = Path(__file__).resolve().parent / "models" / "wlp-verbs.json"

MIN_COUNT = 3
MIN_PRECISION = 0.9

# "and mix", ", vortex": the word after a coordinator. "or" is left out on purpose: "vortex or
# pipette up and down" offers alternatives, and splitting there would run both.
_AFTER_COORDINATOR = re.compile(r"(?:\s+and|,)\s+([A-Za-z][a-z]+(?:-[a-z]+)?)\b")
# "... the trypsin Centrifuge at": a capitalised word right after a lower-case word or a number.
_RUN_ON_CAPITAL = re.compile(r"(?<=[a-z0-9)%])\s+([A-Z][a-z]+)\b")


def _precise(seen: Counter[str], acted: Counter[str], min_count: int, min_precision: float) -> dict[str, list[int]]:
    return {word: [acted[word], seen[word]] for word in sorted(seen)
            if acted[word] >= min_count and acted[word] / seen[word] >= min_precision}


def learn(documents: Iterable[Document], min_count: int = MIN_COUNT, min_precision: float = MIN_PRECISION) -> dict:
    """The two verb lists with, per word, [times annotated as an Action there, times seen there]."""
    after_seen: Counter[str] = Counter()
    after_acted: Counter[str] = Counter()
    capital_seen: Counter[str] = Counter()
    capital_acted: Counter[str] = Counter()
    documents = list(documents)
    for doc in documents:
        action_starts = {e.start for e in doc.entities if e.type == "Action"}
        for pattern, seen, acted in ((_AFTER_COORDINATOR, after_seen, after_acted),
                                     (_RUN_ON_CAPITAL, capital_seen, capital_acted)):
            for m in pattern.finditer(doc.text):
                word = m.group(1).lower()
                if word.endswith("ing"):
                    # ", mixing gently" qualifies the step before it; it does not open a new one
                    continue
                seen[word] += 1
                acted[word] += m.start(1) in action_starts
    return {
        "min_count": min_count,
        "min_precision": min_precision,
        "documents": len(documents),
        "coordinated": _precise(after_seen, after_acted, min_count, min_precision),
        "run_on": _precise(capital_seen, capital_acted, min_count, min_precision),
    }


@lru_cache(maxsize=4)
def load(path: str | None = None) -> dict:
    return json.loads(Path(path or SHIPPED_VERBS).read_text(encoding="utf-8"))


def coordinated_verbs(path: str | None = None) -> frozenset[str]:
    """Words that open a new clause after "and" or a comma."""
    return frozenset(load(path)["coordinated"])


def run_on_verbs(path: str | None = None) -> frozenset[str]:
    """Capitalised words that open a new instruction even without a full stop before them."""
    return frozenset(load(path)["run_on"])


def alternation(words: frozenset[str], capitalised: bool = False) -> str:
    """The words as one regex alternation, longest first (so "re-spin" is tried before "spin")."""
    ordered = sorted(words, key=len, reverse=True)
    return "|".join(w.capitalize() if capitalised else w for w in ordered)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--train", required=True, type=Path, help="folder of NAME.txt + NAME.ann (WLP train)")
    ap.add_argument("--out", type=Path, default=SHIPPED_VERBS)
    a = ap.parse_args(argv)
    from protoact.nlp.corpus import read_folder

    learned = learn(read_folder(a.train))
    a.out.write_text(json.dumps(learned, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    print(f"{a.out}: {len(learned['coordinated'])} coordinated verbs, {len(learned['run_on'])} run-on verbs "
          f"from {learned['documents']} documents")


if __name__ == "__main__":
    main()
