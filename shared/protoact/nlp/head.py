"""A small neural tagging head on frozen MiniLM contextual token vectors (`protoact.nlp.contextual`).

Per segment: each token's vector is projected (GELU), a width-3 convolution over the projected
tokens (zero beyond the segment's edges, GELU) mixes in the neighbours, and a linear layer gives a
score per BIO label; the head's log-probabilities are added, with a weight, to the CRF's state
scores before Viterbi (a product of the two models). Trained with torch on CPU
(`train_head`); run with NumPy (`TokenHead`), so `annotate` needs no torch.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

HEAD_FILE = "head.npz"


def _gelu(x: np.ndarray) -> np.ndarray:
    # the tanh form of GELU, as torch's approximate="tanh" that the head is trained with
    return 0.5 * x * (1.0 + np.tanh(0.7978845608028654 * (x + 0.044715 * x * x * x)))


class TokenHead:
    def __init__(self, path: Path):
        with np.load(path) as npz:
            self.labels = npz["labels"].tobytes().decode("utf-8").split("\n")
            self.info = json.loads(npz["info"].tobytes().decode("utf-8"))
            # weights are stored as float16 (half the artefact), computed in float32
            self.w_in, self.b_in = npz["w_in"].astype(np.float32), npz["b_in"]
            self.w_conv, self.b_conv = npz["w_conv"].astype(np.float32), npz["b_conv"]
            self.w_out, self.b_out = npz["w_out"].astype(np.float32), npz["b_out"]
        self.layers = tuple(self.info["layers"])
        self.weight = float(self.info.get("weight", 1.0))

    def log_probs(self, vectors: np.ndarray) -> np.ndarray:
        """(tokens, labels) log-probabilities of one segment's tokens."""
        h = _gelu(vectors @ self.w_in + self.b_in)
        padded = np.concatenate([np.zeros_like(h[:1]), h, np.zeros_like(h[:1])])
        n = len(h)
        z = self.b_conv + sum(padded[k:k + n] @ self.w_conv[k] for k in range(3))
        logits = _gelu(z) @ self.w_out + self.b_out
        logits -= logits.max(axis=1, keepdims=True)
        return logits - np.log(np.exp(logits).sum(axis=1, keepdims=True))


def train_head(vectors: Sequence[np.ndarray], labels: Sequence[Sequence[str]], label_names: Sequence[str],
               out: Path, *, layers: Sequence[int], hidden: int = 256, epochs: int = 12, lr: float = 1e-3,
               dropout: float = 0.3, seed: int = 0, weight: float = 1.0, verbose: bool = False) -> Path:
    """Train on per-segment (tokens, dim) vectors and BIO labels; write `out` (npz)."""
    import torch

    torch.set_num_threads(1)

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    index = {label: i for i, label in enumerate(label_names)}
    dim = vectors[0].shape[1]
    # all segments end to end, one zero row between neighbours (the convolution's edge padding)
    n_rows = sum(len(v) + 1 for v in vectors) + 1
    x = np.zeros((n_rows, dim), dtype=np.float32)
    y = np.full(n_rows, -100, dtype=np.int64)
    starts = []
    pos = 1
    for v, seg_labels in zip(vectors, labels, strict=True):
        x[pos:pos + len(v)] = v
        y[pos:pos + len(v)] = [index[label] for label in seg_labels]
        starts.append(pos)
        pos += len(v) + 1
    mask = (y >= 0).astype(np.float32)
    xt, yt, mt = torch.from_numpy(x), torch.from_numpy(y), torch.from_numpy(mask)

    proj = torch.nn.Linear(dim, hidden)
    conv = torch.nn.Conv1d(hidden, hidden, 3, padding=1)
    outl = torch.nn.Linear(hidden, len(label_names))
    params = [*proj.parameters(), *conv.parameters(), *outl.parameters()]
    opt = torch.optim.AdamW(params, lr=lr, weight_decay=0.01)
    drop = torch.nn.Dropout(dropout)
    chunk = 4096
    chunks = list(range(0, n_rows, chunk))
    total = epochs * len(chunks)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=lr, total_steps=total, pct_start=0.1)
    for epoch in range(epochs):
        order = rng.permutation(len(chunks))
        # a random shift each epoch, so chunk edges fall in different places
        shift = int(rng.integers(0, chunk))
        loss_sum = 0.0
        for c in order:
            a = max(0, chunks[c] - shift)
            b = min(n_rows, a + chunk)
            h = torch.nn.functional.gelu(proj(drop(xt[a:b])), approximate="tanh") * mt[a:b, None]
            z = torch.nn.functional.gelu(conv(drop(h).T[None])[0].T, approximate="tanh")
            logits = outl(drop(z))
            loss = torch.nn.functional.cross_entropy(logits, yt[a:b], ignore_index=-100)
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
            loss_sum += float(loss.detach())
        if verbose:
            print(f"head epoch {epoch + 1}: loss {loss_sum / len(chunks):.4f}", flush=True)
    w_conv = conv.weight.detach().numpy()  # (out, in, 3)
    info = {"layers": list(layers), "hidden": hidden, "epochs": epochs, "lr": lr, "dropout": dropout,
            "seed": seed, "weight": weight}
    out = Path(out)
    np.savez_compressed(
        out,
        labels=np.frombuffer("\n".join(label_names).encode("utf-8"), dtype=np.uint8),
        info=np.frombuffer(json.dumps(info).encode("utf-8"), dtype=np.uint8),
        w_in=proj.weight.detach().numpy().T.astype(np.float16), b_in=proj.bias.detach().numpy(),
        w_conv=np.ascontiguousarray(w_conv.transpose(2, 1, 0)).astype(np.float16), b_conv=conv.bias.detach().numpy(),
        w_out=outl.weight.detach().numpy().T.astype(np.float16), b_out=outl.bias.detach().numpy(),
    )
    return out
