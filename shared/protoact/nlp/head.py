"""A small neural tagging head on frozen MiniLM contextual token vectors (`protoact.nlp.contextual`).

Per segment: each token's vector is projected (GELU); the projected tokens are then mixed with
their neighbours, by one of two kinds of layer:

- `conv`: a width-3 convolution (zero beyond the segment's edges, GELU);
- `lstm`: a bidirectional LSTM over the whole segment, whose outputs are concatenated with the
  projected token itself;

and a linear layer gives a score per BIO label. A head file may hold several such members (of
either kind, the same size, trained from successive seeds); their log-probabilities are averaged
(and renormalised). The head's
log-probabilities are added, with a weight, to the CRF's state scores before Viterbi (a product of
the two models). Trained with torch on CPU (`train_head`); run with NumPy (`TokenHead`), so
`annotate` needs no torch.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

HEAD_FILE = "head.npz"
KINDS = ("conv", "lstm")


def _gelu(x: np.ndarray) -> np.ndarray:
    # the tanh form of GELU, as torch's approximate="tanh" that the head is trained with
    return 0.5 * x * (1.0 + np.tanh(0.7978845608028654 * (x + 0.044715 * x * x * x)))


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * x))


def _log_softmax(x: np.ndarray) -> np.ndarray:
    x = x - x.max(axis=1, keepdims=True)
    return x - np.log(np.exp(x).sum(axis=1, keepdims=True))


def _lstm(gates_in: np.ndarray, w_hh: np.ndarray) -> np.ndarray:
    """Outputs of one LSTM direction: gates_in (tokens, 4H) = x @ W_ih + biases, torch's gate order i, f, g, o."""
    size = w_hh.shape[0]
    h = np.zeros(size, dtype=np.float32)
    c = np.zeros(size, dtype=np.float32)
    out = np.empty((len(gates_in), size), dtype=np.float32)
    for t in range(len(gates_in)):
        g = gates_in[t] + h @ w_hh
        i, f, o = _sigmoid(g[:size]), _sigmoid(g[size:2 * size]), _sigmoid(g[3 * size:])
        c = f * c + i * np.tanh(g[2 * size:3 * size])
        h = o * np.tanh(c)
        out[t] = h
    return out


class _Member:
    def __init__(self, npz, prefix: str, kind: str):
        def get(name: str) -> np.ndarray:
            # weights are stored as float16 (half the artefact), computed in float32
            return npz[prefix + name].astype(np.float32)

        self.kind = kind
        self.w_in, self.b_in = get("w_in"), get("b_in")
        self.w_out, self.b_out = get("w_out"), get("b_out")
        if kind == "conv":
            self.w_conv, self.b_conv = get("w_conv"), get("b_conv")
        else:
            self.w_ih_f, self.w_hh_f, self.b_f = get("w_ih_f"), get("w_hh_f"), get("b_f")
            self.w_ih_b, self.w_hh_b, self.b_b = get("w_ih_b"), get("w_hh_b"), get("b_b")

    def logits(self, vectors: np.ndarray) -> np.ndarray:
        h = _gelu(vectors @ self.w_in + self.b_in)
        n = len(h)
        if self.kind == "conv":
            padded = np.concatenate([np.zeros_like(h[:1]), h, np.zeros_like(h[:1])])
            z = _gelu(self.b_conv + sum(padded[k:k + n] @ self.w_conv[k] for k in range(3)))
        else:
            forward = _lstm(h @ self.w_ih_f + self.b_f, self.w_hh_f)
            backward = _lstm((h @ self.w_ih_b + self.b_b)[::-1], self.w_hh_b)[::-1]
            z = np.concatenate([h, forward, backward], axis=1)
        return z @ self.w_out + self.b_out


class TokenHead:
    def __init__(self, path: Path):
        with np.load(path) as npz:
            self.labels = npz["labels"].tobytes().decode("utf-8").split("\n")
            self.info = json.loads(npz["info"].tobytes().decode("utf-8"))
            kinds = self.info.get("kinds", ["conv"])  # the first heads' files: one convolution member
            # one member: unprefixed arrays (the first heads' files); several: "m0/", "m1/", ...
            prefixes = [""] if "w_in" in npz.files else [f"m{i}/" for i in range(len(kinds))]
            self.members = [_Member(npz, p, kind) for p, kind in zip(prefixes, kinds, strict=True)]
        self.layers = tuple(self.info["layers"])
        self.weight = float(self.info.get("weight", 1.0))

    def log_probs(self, vectors: np.ndarray) -> np.ndarray:
        """(tokens, labels) log-probabilities of one segment's tokens (the members' mean, renormalised)."""
        total = 0.0
        for member in self.members:
            total = total + _log_softmax(member.logits(vectors))
        return _log_softmax(total / len(self.members))


def _train_member(vectors, labels, index, *, kind, hidden, epochs, lr, dropout, seed, verbose):
    """Arrays of one trained member (NumPy, float16 weights)."""
    import torch

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    dim = vectors[0].shape[1]
    n_labels = len(index)
    proj = torch.nn.Linear(dim, hidden)
    drop = torch.nn.Dropout(dropout)
    if kind == "conv":
        mix = torch.nn.Conv1d(hidden, hidden, 3, padding=1)
        outl = torch.nn.Linear(hidden, n_labels)
    else:
        mix = torch.nn.LSTM(hidden, hidden // 2, batch_first=True, bidirectional=True)
        outl = torch.nn.Linear(2 * hidden, n_labels)
    params = [*proj.parameters(), *mix.parameters(), *outl.parameters()]
    opt = torch.optim.AdamW(params, lr=lr, weight_decay=0.01)

    if kind == "conv":
        # all segments end to end, one zero row between neighbours (the convolution's edge padding)
        n_rows = sum(len(v) + 1 for v in vectors) + 1
        x = np.zeros((n_rows, dim), dtype=np.float32)
        y = np.full(n_rows, -100, dtype=np.int64)
        pos = 1
        for v, seg_labels in zip(vectors, labels, strict=True):
            x[pos:pos + len(v)] = v
            y[pos:pos + len(v)] = [index[label] for label in seg_labels]
            pos += len(v) + 1
        mask = (y >= 0).astype(np.float32)
        xt, yt, mt = torch.from_numpy(x), torch.from_numpy(y), torch.from_numpy(mask)
        chunk = 4096
        chunks = list(range(0, n_rows, chunk))
        steps = len(chunks)
    else:
        xs = [torch.from_numpy(np.asarray(v, dtype=np.float32)) for v in vectors]
        ys = [torch.tensor([index[label] for label in seg], dtype=torch.int64) for seg in labels]
        by_length = np.argsort([len(v) for v in vectors], kind="stable")
        budget = 4096  # tokens per batch (padded)
        batches, current, longest = [], [], 0
        for i in by_length:
            longest = max(longest, len(vectors[i]))
            if current and longest * (len(current) + 1) > budget:
                batches.append(current)
                current, longest = [], len(vectors[i])
            current.append(int(i))
        if current:
            batches.append(current)
        steps = len(batches)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=lr, total_steps=epochs * steps, pct_start=0.1)
    for epoch in range(epochs):
        loss_sum = 0.0
        if kind == "conv":
            order = rng.permutation(len(chunks))
            # a random shift each epoch, so chunk edges fall in different places
            shift = int(rng.integers(0, chunk))
        else:
            order = rng.permutation(len(batches))
        for c in order:
            if kind == "conv":
                a = max(0, chunks[c] - shift)
                b = min(n_rows, a + chunk)
                h = torch.nn.functional.gelu(proj(drop(xt[a:b])), approximate="tanh") * mt[a:b, None]
                z = torch.nn.functional.gelu(mix(drop(h).T[None])[0].T, approximate="tanh")
                logits = outl(drop(z))
                target = yt[a:b]
            else:
                batch = batches[c]
                lengths = torch.tensor([len(xs[i]) for i in batch])
                xb = torch.nn.utils.rnn.pad_sequence([xs[i] for i in batch], batch_first=True)
                target = torch.nn.utils.rnn.pad_sequence([ys[i] for i in batch], batch_first=True, padding_value=-100)
                h = torch.nn.functional.gelu(proj(drop(xb)), approximate="tanh")
                packed = torch.nn.utils.rnn.pack_padded_sequence(drop(h), lengths, batch_first=True,
                                                                 enforce_sorted=False)
                out, _ = mix(packed)
                out, _ = torch.nn.utils.rnn.pad_packed_sequence(out, batch_first=True, total_length=xb.shape[1])
                logits = outl(drop(torch.cat([h, out], dim=2))).reshape(-1, n_labels)
                target = target.reshape(-1)
            loss_sum += train_step(opt, sched, logits, target)
        if verbose:
            print(f"head (seed {seed}) epoch {epoch + 1}: loss {loss_sum / steps:.4f}", flush=True)

    def half(t) -> np.ndarray:
        return t.detach().numpy().astype(np.float16)

    arrays = {"w_in": half(proj.weight.T), "b_in": half(proj.bias), "w_out": half(outl.weight.T),
              "b_out": half(outl.bias)}
    if kind == "conv":
        arrays["w_conv"] = np.ascontiguousarray(mix.weight.detach().numpy().transpose(2, 1, 0)).astype(np.float16)
        arrays["b_conv"] = half(mix.bias)
    else:
        arrays.update(lstm_arrays(mix))
    return arrays


def train_step(opt, sched, logits, target) -> float:
    """One optimiser step on the cross-entropy of `logits` (rows, labels) against `target` (-100: no label)."""
    import torch

    loss = torch.nn.functional.cross_entropy(logits, target, ignore_index=-100)
    opt.zero_grad()
    loss.backward()
    opt.step()
    sched.step()
    return float(loss.detach())


def lstm_arrays(mix) -> dict[str, np.ndarray]:
    """The float16 arrays of a trained torch BiLSTM (one layer) as `_Member` reads them."""
    arrays = {}
    for suffix, name in (("", "f"), ("_reverse", "b")):
        arrays[f"w_ih_{name}"] = getattr(mix, f"weight_ih_l0{suffix}").detach().numpy().T.astype(np.float16)
        arrays[f"w_hh_{name}"] = getattr(mix, f"weight_hh_l0{suffix}").detach().numpy().T.astype(np.float16)
        bias = getattr(mix, f"bias_ih_l0{suffix}") + getattr(mix, f"bias_hh_l0{suffix}")
        arrays[f"b_{name}"] = bias.detach().numpy().astype(np.float16)
    return arrays


def train_head(vectors: Sequence[np.ndarray], labels: Sequence[Sequence[str]], label_names: Sequence[str],
               out: Path, *, layers: Sequence[int], kinds: Sequence[str] = ("conv",), hidden: int = 256,
               epochs: int = 12, lr: float = 1e-3, dropout: float = 0.3, seed: int = 0, weight: float = 1.0,
               verbose: bool = False) -> Path:
    """Train on per-segment (tokens, dim) vectors and BIO labels; write `out` (npz).

    One member per entry of `kinds` ("conv" or "lstm"), from seeds `seed`, `seed + 1`, ..., in one file.
    """
    import torch

    kinds = list(kinds)
    unknown = [kind for kind in kinds if kind not in KINDS]
    if unknown or not kinds:
        raise ValueError(f"head kinds {kinds!r}: each must be one of {', '.join(KINDS)}")
    torch.set_num_threads(1)
    index = {label: i for i, label in enumerate(label_names)}
    arrays = {}
    for m, kind in enumerate(kinds):
        trained = _train_member(vectors, labels, index, kind=kind, hidden=hidden, epochs=epochs, lr=lr,
                                dropout=dropout, seed=seed + m, verbose=verbose)
        prefix = "" if len(kinds) == 1 else f"m{m}/"
        arrays.update({prefix + k: v for k, v in trained.items()})
    info = {"kinds": kinds, "layers": list(layers), "hidden": hidden, "epochs": epochs, "lr": lr,
            "dropout": dropout, "seed": seed, "weight": weight}
    out = Path(out)
    np.savez_compressed(
        out,
        labels=np.frombuffer("\n".join(label_names).encode("utf-8"), dtype=np.uint8),
        info=np.frombuffer(json.dumps(info).encode("utf-8"), dtype=np.uint8),
        **arrays,
    )
    return out
