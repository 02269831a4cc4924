"""Learned text analysis of wet-lab protocols: tokens and WLP entity types.

Interface (stable; the parser core and `protoact annotate` use it)::

    from protoact.nlp import get_tagger

    analysis = get_tagger().analyse(text)
    analysis.tokens     # [Token(start, end, text)], in text order
    analysis.entities   # [Entity(type, start, end, text)], in text order, never overlapping
    analysis.segments   # [(start, end)]: the lines / sentences / table cells the tagger read
    analysis.relations  # [Relation(type, head, argument)]: links inside a segment (computed on first use)

Offsets are character offsets into `text` exactly as given, end exclusive, so
`text[e.start:e.end] == e.text` for every token and entity. Any layout works: one step per line
(WLP), numbered paragraphs, bullets, prose (cut into sentences) and tables (`|` or tab separated
cells); see `protoact.nlp.tokenize`.

Entity types are those of the Wet Lab Protocols corpus (Kulkarni et al., NAACL 2018, WNUT-2020):
Action, Reagent, Amount, Concentration, Time, Temperature, Speed, Device, Location, Method,
Modifier, Measure-Type, Numerical, Generic-Measure, Size, Seal, pH, Mention
(`get_tagger().types`).

Relations follow WLP: for an action, `Acts-on`, `Site`, `Using`, `Setting` (its Time, Temperature,
Speed...), `Count`, `Product`, `Measure-Type-Link`; between other entities `Measure` (a reagent or
location -> its Amount / Concentration), `Mod-Link` (-> its Modifier), `Meronym`, `Or`... Each
argument has at most one incoming link from an action and one from another entity; links stay inside
one segment.

`get_tagger()` loads the shipped model once per process (cached): a linear-chain CRF over token
features (form, shape, affixes, neighbours, the glued chunk a token is part of, bigrams; trained
with python-crfsuite, run with numpy: no torch), combined with a small neural head on frozen
contextual token vectors of the offline MiniLM encoder (NumPy; `protoact.nlp.head`), and a linear
relation classifier, trained on
`wlp/train` + `wlp/dev` by `scripts/train_tagger.sh`. `models/wlp-crf-train` (`TRAIN_ONLY_MODEL_DIR`)
is the same recipe trained on `wlp/train` alone, whose `wlp/dev` score is a held-out figure
(`benchmarks/bench_annotate.py` scores it by default). The model folder is chosen by the setting
`PROTOACT_TAGGER_MODEL_DIR` (default: the shipped `models/wlp-crf`). The model is trained on the
WLP corpus (MIT), whose texts come from protocols.io (CC BY 4.0); see `models/wlp-crf/NOTICE.md`.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

from protoact.nlp.brat import Entity, Relation
from protoact.nlp.tokenize import Token

if TYPE_CHECKING:
    from protoact.nlp.crf import Analysis, CRFTagger

SHIPPED_MODEL_DIR = Path(__file__).resolve().parent / "models" / "wlp-crf"
# the same recipe trained on wlp/train alone: the model whose wlp/dev score is a held-out figure
TRAIN_ONLY_MODEL_DIR = Path(__file__).resolve().parent / "models" / "wlp-crf-train"

__all__ = ["SHIPPED_MODEL_DIR", "TRAIN_ONLY_MODEL_DIR", "Analysis", "CRFTagger", "Entity", "Relation", "Token", "get_tagger", "load_tagger"]


def __getattr__(name: str) -> Any:
    # The CRF (numpy) loads only when a tagger is used: the tokeniser alone (the safety review,
    # every rules parse) must not pay for it.
    if name in ("Analysis", "CRFTagger"):
        from protoact.nlp import crf

        return getattr(crf, name)
    raise AttributeError(f"module 'protoact.nlp' has no attribute {name!r}")


def load_tagger(model_dir: Path | None = None) -> CRFTagger:
    """A tagger from `model_dir` (a trained model folder); not cached."""
    from protoact.errors import InputError
    from protoact.nlp.crf import CRFTagger

    model_dir = Path(model_dir) if model_dir is not None else SHIPPED_MODEL_DIR
    if not (model_dir / "weights.npz").is_file():
        raise InputError("no trained tagger model here (expected weights.npz; run scripts/train_tagger.sh)",
                         source=str(model_dir))
    return CRFTagger(model_dir)


@lru_cache(maxsize=4)
def _cached(model_dir: Path) -> CRFTagger:
    return load_tagger(model_dir)


def get_tagger(model_dir: Path | None = None) -> CRFTagger:
    """The tagger of `model_dir`, or of the setting `tagger_model_dir` (default: shipped), cached."""
    if model_dir is None:
        from protoact.config import get_settings

        model_dir = get_settings().tagger_model_dir or SHIPPED_MODEL_DIR
    return _cached(Path(model_dir).resolve())
