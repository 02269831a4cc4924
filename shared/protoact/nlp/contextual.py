"""Contextual token vectors from the offline MiniLM encoder, aligned to the tagger's tokens.

The encoder (`protoact.kb.minilm`, NumPy all-MiniLM-L6-v2) reads one segment at a time; each of
the tagger's tokens gets the mean of the hidden states of the word pieces that overlap it
(character offsets), from a few chosen layers, concatenated. A segment longer than the encoder's
positions is read in windows. No torch: the same code makes the vectors for training and at
`annotate` time, so both see the same numbers.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from protoact.nlp.tokenize import Token

# word pieces per window (plus [CLS] and [SEP]); the model has 512 positions
WINDOW = 254


class ContextualVectors:
    def __init__(self, layers: Sequence[int] = (4, 6), top_blocks: Path | None = None):
        """`top_blocks`: a file of fine-tuned encoder blocks (`protoact.nlp.finetune`) that replace the
        published ones for these vectors only; the shared encoder (retrieval) is not changed."""
        from tokenizers import Tokenizer

        from protoact.kb.minilm import get_encoder, model_dir

        self.encoder = get_encoder()
        if top_blocks is not None:
            from protoact.nlp.finetune import read_blocks

            self.encoder = self.encoder.with_blocks(read_blocks(top_blocks, self.encoder))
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

    def windows(self, text: str) -> tuple[list[np.ndarray], list[tuple[int, int]]]:
        """The encoder's input windows ([CLS] pieces [SEP]) of `text` and the pieces' character offsets."""
        encoding = self.tokenizer.encode(text, add_special_tokens=False)
        ids = np.asarray(encoding.ids, dtype=np.int64)
        return ([np.concatenate([[self.cls], ids[a:a + WINDOW], [self.sep]]) for a in range(0, len(ids), WINDOW)],
                list(encoding.offsets))

    def piece_vectors(self, text: str) -> tuple[np.ndarray, list[tuple[int, int]]]:
        """(pieces, dim) vectors of the word pieces of `text` and their character offsets."""
        windows, offsets = self.windows(text)
        if not offsets:
            return np.zeros((0, self.dim), dtype=np.float32), []
        parts = []
        for window in windows:
            states = self._hidden(window)
            parts.append(np.concatenate([states[layer][1:-1] for layer in self.layers], axis=1))
        return np.concatenate(parts).astype(np.float32), offsets

    def token_vectors(self, text: str, tokens: Sequence[Token]) -> np.ndarray:
        """(tokens, dim) vectors of one segment's tokens (offsets into `text`)."""
        out = np.zeros((len(tokens), self.dim), dtype=np.float32)
        if not tokens:
            return out
        vectors, offsets = self.piece_vectors(segment_text(text, tokens))
        for i, (k, j) in enumerate(token_pieces(tokens, offsets)):
            if j > k:
                out[i] = vectors[k:j].mean(axis=0)
        return out

    def segments_vectors(self, text: str, pieces: Sequence[Sequence[Token]]) -> list[np.ndarray]:
        from protoact.kb.minilm import _one_blas_thread

        with _one_blas_thread():
            return [self.token_vectors(text, tokens) for tokens in pieces]




def segment_text(text: str, tokens: Sequence[Token]) -> str:
    """The text the encoder reads for one segment: from its first token's start to its last's end."""
    return text[tokens[0].start:tokens[-1].end]


def token_pieces(tokens: Sequence[Token], offsets: Sequence[tuple[int, int]]) -> list[tuple[int, int]]:
    """For each token, the range [k, j) of the word pieces that overlap it (offsets relative to the
    segment text); empty (k == j) where none does (the token's vector is then zero)."""
    base = tokens[0].start if tokens else 0
    out = []
    k = 0
    for token in tokens:
        start, end = token.start - base, token.end - base
        while k < len(offsets) and offsets[k][1] <= start:
            k += 1
        j = k
        while j < len(offsets) and offsets[j][0] < end:
            j += 1
        out.append((k, j))
    return out
