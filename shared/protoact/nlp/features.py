"""Features of one token for the linear-chain CRF.

Everything a token says on its own (its form, shape, affixes, word clusters) is computed once per
distinct token text and cached; a token's feature list joins its own features with its neighbours'
under position prefixes. Optional extras (a model folder has them or not): word clusters
(`WordClusters`, k-means groups of the offline MiniLM encoder's embeddings of single words, so
unseen words share features with similar seen ones) and a jackknifed gazetteer (`Gazetteer`).
"""

from __future__ import annotations

import re
import unicodedata
from collections.abc import Sequence

from protoact.nlp.tokenize import Token


def shape(word: str) -> str:
    out = []
    for ch in word:
        if ch.isupper():
            out.append("X")
        elif ch.islower():
            out.append("x")
        elif ch.isdigit():
            out.append("d")
        else:
            out.append(ch)
    return "".join(out)


_REPEATS = re.compile(r"(.)\1+")


def short_shape(word: str) -> str:
    return _REPEATS.sub(r"\1", shape(word))


class WordClusters:
    """Cluster ids of words at a few granularities, with a word-piece fallback for unseen words."""

    def __init__(self, table: dict[str, tuple[str, ...]], levels: Sequence[str]):
        self.table = table
        self.levels = tuple(levels)
        self._cache: dict[str, tuple[str, ...]] = {}

    def of(self, lower: str) -> tuple[str, ...]:
        hit = self._cache.get(lower)
        if hit is not None:
            return hit
        ids = self.table.get(lower)
        if ids is None:
            # the longest known prefix stands for the word (as word-piece tokenisation would start)
            for cut in range(len(lower) - 1, 2, -1):
                ids = self.table.get(lower[:cut])
                if ids is not None:
                    ids = tuple("~" + i for i in ids)
                    break
            else:
                ids = ()
        self._cache[lower] = ids
        return ids

    @classmethod
    def read(cls, content: str) -> WordClusters:
        lines = content.splitlines()
        levels = lines[0].split("\t")[1:]
        table = {}
        for line in lines[1:]:
            word, *ids = line.split("\t")
            table[word] = tuple(ids)
        return cls(table, levels)


# which of a neighbour's own features (by prefix) it lends to the tagged token, one and two tokens
# away; a model records the sets it was trained with in its meta.json
NEAR_FEATURES = ("w=", "sh=", "k", "s3=", "num", "cap", "cat=")
FAR_FEATURES = ("w=", "sh=", "k", "cap", "cat=")


def _is_punct(word: str) -> bool:
    return len(word) == 1 and not word.isalnum()


class FeatureExtractor:
    def __init__(self, clusters: WordClusters | None = None, gazetteer: Gazetteer | None = None,
                 near: Sequence[str] = NEAR_FEATURES, far: Sequence[str] = FAR_FEATURES):
        self.clusters = clusters
        self.gazetteer = gazetteer
        self.near, self.far = tuple(near), tuple(far)
        self._own: dict[str, list[str]] = {}
        self._context: dict[tuple[str, int], list[str]] = {}
        self._chunks: dict[str, list[str]] = {}

    def own(self, word: str) -> list[str]:
        """Features of a token text on its own (cached)."""
        hit = self._own.get(word)
        if hit is not None:
            return hit
        lower = word.lower()
        feats = [f"w={lower}", f"sh={short_shape(word)}", f"lsh={shape(word)[:8]}"]
        if len(lower) > 2:
            feats += [f"p2={lower[:2]}", f"p3={lower[:3]}", f"s2={lower[-2:]}", f"s3={lower[-3:]}"]
        if len(lower) > 4:
            feats += [f"p4={lower[:4]}", f"s4={lower[-4:]}"]
        if word[0].isdigit():
            feats.append("num")
            try:
                value = float(word.replace(",", ""))
                feats.append(f"mag={len(str(int(value)))}")
            except ValueError:
                pass
        elif word[0].isupper():
            feats.append("cap" if not word.isupper() or len(word) == 1 else "caps")
        if _is_punct(word):
            feats.append(f"cat={unicodedata.category(word)}")
        if self.clusters is not None:
            feats += [f"k{level}={cid}" for level, cid in zip(self.clusters.levels, self.clusters.of(lower), strict=False)]
        self._own[word] = feats
        return feats

    def _chunk(self, chunk: str) -> list[str]:
        hit = self._chunks.get(chunk)
        if hit is None:
            hit = self._chunks[chunk] = [f"chunk={chunk.lower()}", f"chunk_sh={short_shape(chunk)}"]
        return hit

    def context(self, word: str, offset: int) -> list[str]:
        """The features a token at `offset` from the tagged one contributes (offset 0: its own), cached."""
        if offset == 0:
            return self.own(word)
        key = (word, offset)
        hit = self._context.get(key)
        if hit is not None:
            return hit
        prefix = f"{offset:+d}:"
        keep = self.near if abs(offset) == 1 else self.far
        feats = [prefix + f for f in self.own(word) if f.startswith(keep)]
        self._context[key] = feats
        return feats

    def sequence_parts(self, text: str, tokens: Sequence[Token]) -> list[tuple[list[tuple[str, int]], list[str]]]:
        """Per token: the (word, offset) pairs whose cached features it takes, and its other features.

        The first part depends only on the words around the token, so the tagger caches its weights;
        the second (position, gazetteer, glued chunk, bigrams) is computed each time.
        """
        words = [t.text for t in tokens]
        n = len(words)
        lowers = [w.lower() for w in words]
        first_word = next((i for i, w in enumerate(words) if w[0].isalpha()), -1)
        marks = self.gazetteer.marks(lowers) if self.gazetteer is not None else [None] * n
        out = []
        for i, token in enumerate(tokens):
            keys = [(words[j], j - i) for j in range(max(0, i - 2), min(n, i + 3))]
            feats = ["bias"]
            feats += [f"{offset:+d}:edge" for offset in (-2, -1, 1, 2) if not 0 <= i + offset < n]
            for offset in (-1, 0, 1):
                mark = marks[i + offset] if 0 <= i + offset < n else None
                if mark is not None:
                    feats.append(f"g{offset:+d}={mark[0]}-{mark[1]}")
                    if offset == 0:
                        feats += [f"gt={mark[1]}", f"gr={mark[1]}-{mark[2]}"]
            if i == first_word:
                feats.append("first_word")
            glued_left = i > 0 and tokens[i - 1].end == token.start
            glued_right = i + 1 < n and tokens[i + 1].start == token.end
            if glued_left:
                feats.append("glued_left")
            if glued_right:
                feats.append("glued_right")
            if glued_left or glued_right:
                # the whitespace-delimited chunk this token is part of ("14,000xg", "Tween-20")
                a = i
                while a > 0 and tokens[a - 1].end == tokens[a].start:
                    a -= 1
                b = i
                while b + 1 < n and tokens[b + 1].start == tokens[b].end:
                    b += 1
                feats += self._chunk(text[tokens[a].start:tokens[b].end])
                feats.append(f"chunk_pos={i - a}")
            if i > 0:
                feats.append(f"bi-={lowers[i - 1]}|{lowers[i]}")
            if i + 1 < n:
                feats.append(f"bi+={lowers[i]}|{lowers[i + 1]}")
            out.append((keys, feats))
        return out

    def sequence(self, text: str, tokens: Sequence[Token]) -> list[list[str]]:
        """Feature strings of the tokens of one segment (what training sees)."""
        return [[f for key in keys for f in self.context(*key)] + feats
                for keys, feats in self.sequence_parts(text, tokens)]


class Gazetteer:
    """Token sequences seen as entities in training, with their usual type and how reliably they are one.

    `rate` is the share of the phrase's occurrences in the training text that were annotated as an
    entity at all (bucketed), so a frequent word that is only sometimes an entity says so.
    """

    MAX_LENGTH = 6

    def __init__(self, entries: dict[tuple[str, ...], tuple[str, str]]):
        self.entries = entries

    @staticmethod
    def rate_bucket(rate: float) -> str:
        return "hi" if rate >= 0.7 else "mid" if rate >= 0.3 else "lo"

    def marks(self, lowers: Sequence[str]) -> list[tuple[str, str, str] | None]:
        """Per token: (B|I, type, rate bucket) of the longest phrase starting at or covering it, or None."""
        out: list[tuple[str, str, str] | None] = [None] * len(lowers)
        i, n = 0, len(lowers)
        while i < n:
            for length in range(min(self.MAX_LENGTH, n - i), 0, -1):
                hit = self.entries.get(tuple(lowers[i:i + length]))
                if hit is not None:
                    out[i] = ("B", *hit)
                    for j in range(i + 1, i + length):
                        out[j] = ("I", *hit)
                    i += length
                    break
            else:
                i += 1
        return out

    def to_text(self) -> str:
        return "".join(f"{' '.join(k)}\t{t}\t{r}\n" for k, (t, r) in sorted(self.entries.items()))

    @classmethod
    def read(cls, content: str) -> Gazetteer:
        entries = {}
        for line in content.splitlines():
            phrase, entity_type, rate = line.split("\t")
            entries[tuple(phrase.split(" "))] = (entity_type, rate)
        return cls(entries)

    @classmethod
    def build(cls, sequences: Sequence[tuple[Sequence[str], Sequence[str]]]) -> Gazetteer:
        """From (lower-cased tokens, BIO labels) sequences."""
        from collections import Counter

        typed: dict[tuple[str, ...], Counter] = {}
        for lowers, labels in sequences:
            i = 0
            while i < len(labels):
                if labels[i].startswith("B-"):
                    j = i + 1
                    while j < len(labels) and labels[j] == "I-" + labels[i][2:]:
                        j += 1
                    if j - i <= cls.MAX_LENGTH:
                        typed.setdefault(tuple(lowers[i:j]), Counter())[labels[i][2:]] += 1
                    i = j
                else:
                    i += 1
        seen: Counter = Counter()
        for lowers, _ in sequences:
            for i in range(len(lowers)):
                for length in range(1, min(cls.MAX_LENGTH, len(lowers) - i) + 1):
                    key = tuple(lowers[i:i + length])
                    if key in typed:
                        seen[key] += 1
        entries = {}
        for key, counts in typed.items():
            entity_type, n = counts.most_common(1)[0]
            entries[key] = (entity_type, cls.rate_bucket(n / max(seen[key], n)))
        return cls(entries)
