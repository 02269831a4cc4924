"""Contextual token vectors from the offline MiniLM encoder, aligned to the tagger's tokens.

The encoder (`protoact.kb.minilm`, NumPy all-MiniLM-L6-v2) reads one segment at a time; each of
the tagger's tokens gets the mean of the hidden states of the word pieces that overlap it
(character offsets), from a few chosen layers, concatenated. A segment longer than the encoder's
positions is read in windows. No torch: the same code makes the vectors for training and at
`annotate` time, so both see the same numbers.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from protoact.nlp.tokenize import Token

# word pieces per window (plus [CLS] and [SEP]); the model has 512 positions
WINDOW = 254


class ContextualVectors:
    def __init__(self, layers: Sequence[int] = (4, 6)):
        from tokenizers import Tokenizer

        from protoact.kb.minilm import get_encoder, model_dir

        self.encoder = get_encoder()
        self.layers = tuple(layers)
        self.tokenizer = Tokenizer.from_file(str(model_dir() / "tokenizer.json"))
        self.tokenizer.no_truncation()
        self.tokenizer.no_padding()
        self.cls = self.tokenizer.token_to_id("[CLS]")
        self.sep = self.tokenizer.token_to_id("[SEP]")
        self.dim = len(self.layers) * self.encoder.word.shape[1]

    def _hidden(self, ids: np.ndarray) -> list[np.ndarray]:
        """Hidden states (embedding output = layer 0, then each block) of one unpadded sequence."""
        return self.encoder.hidden_states(ids)

    def piece_vectors(self, text: str) -> tuple[np.ndarray, list[tuple[int, int]]]:
        """(pieces, dim) vectors of the word pieces of `text` and their character offsets."""
        encoding = self.tokenizer.encode(text, add_special_tokens=False)
        ids = np.asarray(encoding.ids, dtype=np.int64)
        offsets = list(encoding.offsets)
        if not len(ids):
            return np.zeros((0, self.dim), dtype=np.float32), []
        parts = []
        for a in range(0, len(ids), WINDOW):
            window = np.concatenate([[self.cls], ids[a:a + WINDOW], [self.sep]])
            states = self._hidden(window)
            parts.append(np.concatenate([states[layer][1:-1] for layer in self.layers], axis=1))
        return np.concatenate(parts).astype(np.float32), offsets

    def token_vectors(self, text: str, tokens: Sequence[Token]) -> np.ndarray:
        """(tokens, dim) vectors of one segment's tokens (offsets into `text`)."""
        out = np.zeros((len(tokens), self.dim), dtype=np.float32)
        if not tokens:
            return out
        base = tokens[0].start
        vectors, offsets = self.piece_vectors(text[base:tokens[-1].end])
        k = 0
        for i, token in enumerate(tokens):
            start, end = token.start - base, token.end - base
            while k < len(offsets) and offsets[k][1] <= start:
                k += 1
            j = k
            while j < len(offsets) and offsets[j][0] < end:
                j += 1
            if j > k:
                out[i] = vectors[k:j].mean(axis=0)
        return out

    def segments_vectors(self, text: str, pieces: Sequence[Sequence[Token]]) -> list[np.ndarray]:
        from protoact.kb.minilm import _one_blas_thread

        with _one_blas_thread():
            return [self.token_vectors(text, tokens) for tokens in pieces]


