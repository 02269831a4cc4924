"""The linear-chain CRF entity tagger: trained with python-crfsuite, run with numpy.

Training writes the CRF's non-zero weights (`weights.npz`: attribute names, state weights,
label-transition weights). Tagging sums, per token, the weights of its features and runs Viterbi
over all segments of a text at once. The weights of the features a token takes from the words
around it depend only on those words, so they are summed once per (word, offset) and cached; only
the few features that depend on the whole segment (position, gazetteer, glued chunk, bigrams) are
looked up per token. The result is what crfsuite's own tagger returns, in a fraction of its time.

A model folder may also hold `head.npz` (`protoact.nlp.head`): a small neural head on frozen MiniLM
contextual token vectors; its log-probabilities, times its weight, are added to the CRF's state
scores before Viterbi. The encoder then loads on the first text tagged, and reading each segment
with it costs most of the tagging time. With `encoder_top.npz` (`protoact.nlp.finetune`) the head
reads vectors whose top encoder blocks were fine-tuned with it.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from protoact.nlp.brat import Entity, Relation
from protoact.nlp.corpus import OUTSIDE, Document, sentences, spans_from_labels
from protoact.nlp.features import FAR_FEATURES, NEAR_FEATURES, FeatureExtractor, Gazetteer, WordClusters
from protoact.nlp.head import HEAD_FILE, TokenHead
from protoact.nlp.relations import RELATIONS_FILE, RelationLinker
from protoact.nlp.tokenize import Token, segments, tokenize

WEIGHTS_FILE = "weights.npz"
CLUSTERS_FILE = "clusters.tsv"
GAZETTEER_FILE = "gazetteer.tsv"
META_FILE = "meta.json"


@dataclass(frozen=True)
class Analysis:
    """What the tagger read in one text (offsets into the text as given, end exclusive).

    `relations` are linked on first access only (linking costs about as much as tagging), so a
    caller that needs entities alone does not pay for them.
    """

    text: str
    tokens: list[Token]
    entities: list[Entity]
    segments: list[tuple[int, int]]
    _linker: RelationLinker | None = field(default=None, repr=False, compare=False)
    _pieces: list[tuple[list[Entity], list[Token]]] = field(default_factory=list, repr=False, compare=False)

    @cached_property
    def relations(self) -> list[Relation]:
        if self._linker is None:
            return []
        return [r for entities, tokens in self._pieces if len(entities) > 1
                for r in self._linker.link(entities, tokens)]


class CRFTagger:
    name = "crf"

    def __init__(self, model_dir: Path):
        self.model_dir = Path(model_dir)
        self.meta = json.loads((self.model_dir / META_FILE).read_text(encoding="utf-8"))
        clusters_path = self.model_dir / CLUSTERS_FILE
        gazetteer_path = self.model_dir / GAZETTEER_FILE
        clusters = WordClusters.read(clusters_path.read_text(encoding="utf-8")) if clusters_path.exists() else None
        gazetteer = Gazetteer.read(gazetteer_path.read_text(encoding="utf-8")) if gazetteer_path.exists() else None
        self.features = FeatureExtractor(clusters, gazetteer, self.meta.get("near_features", NEAR_FEATURES),
                                         self.meta.get("far_features", FAR_FEATURES))
        with np.load(self.model_dir / WEIGHTS_FILE) as npz:
            attributes = npz["attributes"].tobytes().decode("utf-8").split("\n")
            self.labels = npz["labels"].tobytes().decode("utf-8").split("\n")
            self.transitions = npz["transitions"].astype(np.float64)
            rows, cols, values = npz["rows"], npz["cols"], npz["values"]
        self.attribute_ids = {a: i for i, a in enumerate(attributes)}
        # one extra all-zero row: every token points at it at least once (reduceat needs non-empty groups)
        self.state = np.zeros((len(attributes) + 1, len(self.labels)))
        self.state[rows, cols] = values
        self._zero = len(attributes)
        self._cached_rows: dict[tuple[str, int], int] = {}
        self._cached = np.zeros((1024, len(self.labels)))
        linker_path = self.model_dir / RELATIONS_FILE
        self.linker = RelationLinker(linker_path) if linker_path.exists() else None
        # optional: the neural head on MiniLM token vectors (head.npz), added to the CRF's state scores
        head_path = self.model_dir / HEAD_FILE
        self.head = TokenHead(head_path) if head_path.exists() else None
        self._contextual = None
        if self.head is not None:
            index = {label: i for i, label in enumerate(self.head.labels)}
            self._head_columns = np.array([index.get(label, -1) for label in self.labels])

    @property
    def types(self) -> list[str]:
        return list(self.meta["types"])

    def analyse(self, text: str) -> Analysis:
        spans = segments(text)
        pieces = [tokenize(text, start, end) for start, end in spans]
        pieces = [p for p in pieces if p]
        labels = self.tag_segments(text, pieces)
        entities: list[Entity] = []
        linked: list[tuple[list[Entity], list[Token]]] = []
        for tokens, tags in zip(pieces, labels, strict=True):
            found = spans_from_labels(tokens, tags, text)
            entities += found
            linked.append((found, list(tokens)))
        return Analysis(text, [t for p in pieces for t in p], entities, spans, self.linker, linked)

    def tag_segments(self, text: str, pieces: Sequence[Sequence[Token]]) -> list[list[str]]:
        """BIO labels of each token sequence."""
        if not pieces:
            return []
        emissions = self._emissions(text, pieces)
        if self.head is not None:
            emissions += self.head.weight * self._head_scores(text, pieces)
        bounds = np.cumsum([0] + [len(p) for p in pieces])
        paths = _viterbi([emissions[bounds[k]:bounds[k + 1]] for k in range(len(pieces))], self.transitions)
        labels = self.labels
        return [[labels[j] for j in path] for path in paths]

    def _emissions(self, text: str, pieces: Sequence[Sequence[Token]]) -> np.ndarray:
        """(tokens, labels) state scores of all tokens of all pieces, in order."""
        ids, rows, zero = self.attribute_ids, self._cached_rows, self._zero
        cached_ids: list[int] = []
        state_ids: list[int] = []
        cached_starts: list[int] = []
        state_starts: list[int] = []
        for tokens in pieces:
            for keys, feats in self.features.sequence_parts(text, tokens):
                cached_starts.append(len(cached_ids))
                state_starts.append(len(state_ids))
                for key in keys:
                    row = rows.get(key)
                    cached_ids.append(row if row is not None else self._cache(key))
                state_ids.append(zero)
                state_ids += [i for i in map(ids.get, feats) if i is not None]
        return (np.add.reduceat(self._cached[cached_ids], cached_starts)
                + np.add.reduceat(self.state[state_ids], state_starts))

    def _head_scores(self, text: str, pieces: Sequence[Sequence[Token]]) -> np.ndarray:
        """(tokens, labels) log-probabilities of the head, in the CRF's label order."""
        if self._contextual is None:
            from protoact.nlp.contextual import ContextualVectors
            from protoact.nlp.finetune import BLOCKS_FILE

            # fine-tuned top encoder blocks, if this model has them (for the tagger's vectors only)
            blocks = self.model_dir / BLOCKS_FILE
            self._contextual = ContextualVectors(self.head.layers, top_blocks=blocks if blocks.exists() else None)
        from protoact.kb.minilm import _one_blas_thread

        vectors = self._contextual.segments_vectors(text, pieces)
        # small matrices, one after another: one BLAS thread is faster than several (as for the encoder)
        with _one_blas_thread():
            scores = np.concatenate([self.head.log_probs(v) for v in vectors])
        out = scores[:, np.maximum(self._head_columns, 0)]
        out[:, self._head_columns < 0] = -20.0  # a label the head never saw
        return out

    def _cache(self, key: tuple[str, int]) -> int:
        ids = [i for i in map(self.attribute_ids.get, self.features.context(*key)) if i is not None]
        row = len(self._cached_rows)
        if row == len(self._cached):
            self._cached = np.concatenate([self._cached, np.zeros_like(self._cached)])
        self._cached[row] = self.state[ids].sum(axis=0)
        self._cached_rows[key] = row
        return row


def _viterbi(emissions: Sequence[np.ndarray], transitions: np.ndarray) -> list[list[int]]:
    """Best label paths of several sequences at once (emissions: one (length, labels) array each).

    The sequences are sorted by length, so at step t the ones still running are a suffix of the
    batch and each step works on that suffix only.
    """
    order = sorted(range(len(emissions)), key=lambda s: len(emissions[s]))
    lengths = [len(emissions[s]) for s in order]
    count, longest, k = len(order), lengths[-1], transitions.shape[0]
    padded = np.zeros((count, longest, k))
    for row, s in enumerate(order):
        padded[row, :lengths[row]] = emissions[s]
    delta = padded[:, 0].copy()
    final = np.empty_like(delta)
    back = np.zeros((count, longest, k), dtype=np.intp)
    first = 0  # sequences before `first` have ended
    for t in range(1, longest + 1):
        ended = first
        while ended < count and lengths[ended] == t:
            ended += 1
        if ended > first:
            final[first:ended] = delta[:ended - first]
            delta = delta[ended - first:]
            first = ended
        if t == longest:
            break
        scores = delta[:, :, None] + transitions
        best = scores.argmax(axis=1)
        back[first:, t] = best
        delta = scores.max(axis=1) + padded[first:, t]
    out: list[list[int]] = [[] for _ in order]
    ends = final.argmax(axis=1).tolist()
    for row, s in enumerate(order):
        current, steps = ends[row], back[row]
        path = [current]
        for t in range(lengths[row] - 1, 0, -1):
            current = int(steps[t, current])
            path.append(current)
        path.reverse()
        out[s] = path
    return out


def export_weights(crfsuite_model: Path, out: Path) -> None:
    """The non-zero weights of a crfsuite model as `weights.npz`."""
    import pycrfsuite

    tagger = pycrfsuite.Tagger()
    tagger.open(str(crfsuite_model))
    info = tagger.info()
    labels = sorted(info.labels.keys(), key=info.labels.get)
    label_index = {label: i for i, label in enumerate(labels)}
    attributes = sorted({a for a, _ in info.state_features})
    attribute_index = {a: i for i, a in enumerate(attributes)}
    items = sorted(info.state_features.items())
    transitions = np.zeros((len(labels), len(labels)), dtype=np.float32)
    for (a, b), w in info.transitions.items():
        transitions[label_index[a], label_index[b]] = w
    tagger.close()
    np.savez_compressed(
        out,
        attributes=np.frombuffer("\n".join(attributes).encode("utf-8"), dtype=np.uint8),
        labels=np.frombuffer("\n".join(labels).encode("utf-8"), dtype=np.uint8),
        rows=np.array([attribute_index[a] for (a, _), _ in items], dtype=np.int32),
        cols=np.array([label_index[label] for (_, label), _ in items], dtype=np.int16),
        values=np.array([w for _, w in items], dtype=np.float32),
        transitions=transitions,
    )


def train_crf(docs: Sequence[Document], out_dir: Path, *, clusters: WordClusters | None = None,
              types: Iterable[str] | None = None, gazetteer_folds: int = 5,
              c1: float = 0.05, c2: float = 0.01, max_iterations: int = 200, meta: dict | None = None,
              verbose: bool = False) -> Path:
    """Train on `docs` and write the CRF weights, the gazetteer and meta.json to `out_dir`.

    The gazetteer features of the training text come from a gazetteer built on the other folds
    (jackknife), so the CRF learns how far a phrase list built on other protocols can be trusted;
    the shipped gazetteer is built on all of `docs`. `gazetteer_folds=0` trains without one.
    """
    import tempfile

    import pycrfsuite

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    keep = set(types) if types is not None else None
    per_doc = [(doc, sentences(doc, keep)) for doc in docs]

    def labelled(items) -> list[tuple[list[str], list[str]]]:
        return [([t.text.lower() for t in s.tokens], s.labels) for _, sents in items for s in sents]

    trainer = pycrfsuite.Trainer(verbose=verbose)
    seen_types: set[str] = set()
    folds = max(gazetteer_folds, 1)
    for fold in range(folds):
        part = [item for i, item in enumerate(per_doc) if i % folds == fold]
        gazetteer = None
        if gazetteer_folds:
            gazetteer = Gazetteer.build(labelled(item for i, item in enumerate(per_doc) if i % folds != fold))
        extractor = FeatureExtractor(clusters, gazetteer)
        for doc, sents in part:
            for s in sents:
                trainer.append(extractor.sequence(doc.text, s.tokens), s.labels)
                seen_types.update(label[2:] for label in s.labels if label != OUTSIDE)
    trainer.set_params({"c1": c1, "c2": c2, "max_iterations": max_iterations,
                        "feature.possible_transitions": True})
    with tempfile.TemporaryDirectory() as tmp:
        model = Path(tmp) / "model.crfsuite"
        trainer.train(str(model))
        export_weights(model, out_dir / WEIGHTS_FILE)
    gazetteer_path = out_dir / GAZETTEER_FILE
    if gazetteer_folds:
        gazetteer_path.write_text(Gazetteer.build(labelled(per_doc)).to_text(), encoding="utf-8")
    elif gazetteer_path.exists():
        gazetteer_path.unlink()
    info = {"types": sorted(seen_types), "c1": c1, "c2": c2, "max_iterations": max_iterations,
            "gazetteer_folds": gazetteer_folds, "clusters": clusters is not None,
            "near_features": list(NEAR_FEATURES), "far_features": list(FAR_FEATURES), "training_documents": len(docs), **(meta or {})}
    (out_dir / META_FILE).write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")
    return out_dir
