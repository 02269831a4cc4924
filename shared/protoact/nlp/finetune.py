"""Fine-tuning the top blocks of the MiniLM encoder together with the tagger's BiLSTM head.

The head (`protoact.nlp.head`, kind `lstm`) reads each token's vector: the mean of its word pieces'
hidden states, layers 0-6 concatenated (`protoact.nlp.contextual`). Here the top `k` blocks of the
encoder (k = 1..3) are trained with the head, by the head's own loss (BIO labels, cross-entropy);
the blocks below stay as published, so their output is computed once (NumPy, `encoder_inputs`) and
each epoch runs only the top `k` blocks forward and backward (torch, CPU). The head starts from a
head already trained on the frozen vectors (`--head`), so a few epochs suffice.

The fine-tuned blocks are written to `encoder_top.npz` beside `head.npz`, as float16 differences
from the published weights (read back onto them, in float32, by `read_blocks`). At tagging time
`ContextualVectors(..., top_blocks=...)` computes the token vectors with them, in NumPy (no torch);
the published encoder that retrieval uses (`protoact.kb.minilm.get_encoder()`) is not changed.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

BLOCKS_FILE = "encoder_top.npz"
LINEAR = ("q", "k", "v", "out", "up", "down")
NORMS = ("ln1", "ln2")


# -- the artefact ----------------------------------------------------------------------------------

def write_blocks(path: Path, blocks: dict[int, dict[str, tuple[np.ndarray, np.ndarray]]], encoder,
                 info: dict) -> Path:
    """Store `blocks` (index -> name -> (weight (in, out), bias) float32) as float16 differences
    from `encoder`'s blocks."""
    arrays = {}
    for i, params in blocks.items():
        for name, (a, b) in params.items():
            base_a, base_b = encoder.blocks[i][name]
            arrays[f"{i}/{name}/0"] = (np.asarray(a, dtype=np.float32) - base_a).astype(np.float16)
            arrays[f"{i}/{name}/1"] = (np.asarray(b, dtype=np.float32) - base_b).astype(np.float16)
    info = {**info, "blocks": sorted(blocks), "base": "all-MiniLM-L6-v2", "stored": "float16 differences"}
    np.savez_compressed(path, info=np.frombuffer(json.dumps(info).encode("utf-8"), dtype=np.uint8), **arrays)
    return Path(path)


def read_blocks(path: Path, encoder) -> dict[int, dict[str, tuple[np.ndarray, np.ndarray]]]:
    """The fine-tuned blocks of `path` (written by `write_blocks`), in float32, for
    `encoder.with_blocks`."""
    out: dict[int, dict[str, tuple[np.ndarray, np.ndarray]]] = {}
    with np.load(path) as npz:
        info = json.loads(npz["info"].tobytes().decode("utf-8"))
        for i in info["blocks"]:
            params = {}
            for name in LINEAR + NORMS:
                if f"{i}/{name}/0" not in npz.files:
                    continue
                base_a, base_b = encoder.blocks[i][name]
                params[name] = (np.ascontiguousarray(base_a + npz[f"{i}/{name}/0"].astype(np.float32)),
                                base_b + npz[f"{i}/{name}/1"].astype(np.float32))
            out[int(i)] = params
    return out


# -- the inputs that stay fixed ----------------------------------------------------------------------

@dataclass
class EncoderInputs:
    """What the frozen part of the encoder gives for a list of segments, computed once.

    `states[layer]`: (window pieces, hidden) float32, every window's [CLS] pieces [SEP] end to end,
    for each layer that a fine-tuned block may read; `window_bounds`: each window's (start, end)
    there; `segment_windows`: each segment's window range; `token_pieces`: per segment, each token's
    range [k, j) of its segment's pieces ([CLS]/[SEP] left out, windows end to end); `frozen`:
    (tokens, (layers) * hidden) float16, each token's mean piece vector of layers 0..max(states)
    (the head's inputs that no fine-tuned block changes); `token_bounds`: each segment's rows there.
    """

    states: dict[int, np.ndarray]
    window_bounds: np.ndarray
    segment_windows: list[tuple[int, int]]
    token_pieces: list[list[tuple[int, int]]]
    frozen: np.ndarray
    token_bounds: np.ndarray

    def save(self, folder: Path) -> None:
        folder.mkdir(parents=True, exist_ok=True)
        np.save(folder / "frozen.npy", self.frozen)
        for layer, array in self.states.items():
            np.save(folder / f"states{layer}.npy", array)
        (folder / "index.json").write_text(json.dumps({
            "layers": sorted(self.states), "window_bounds": self.window_bounds.tolist(),
            "segment_windows": self.segment_windows, "token_pieces": self.token_pieces,
            "token_bounds": self.token_bounds.tolist()}), encoding="utf-8")

    @classmethod
    def load(cls, folder: Path) -> EncoderInputs:
        index = json.loads((folder / "index.json").read_text(encoding="utf-8"))
        return cls({layer: np.load(folder / f"states{layer}.npy", mmap_mode="r") for layer in index["layers"]},
                   np.asarray(index["window_bounds"]), [tuple(w) for w in index["segment_windows"]],
                   [[tuple(p) for p in seg] for seg in index["token_pieces"]],
                   np.load(folder / "frozen.npy", mmap_mode="r"), np.asarray(index["token_bounds"]))


def encoder_inputs(texts_tokens: Sequence[tuple[str, Sequence]], first_trained: int, verbose: bool = False
                   ) -> EncoderInputs:
    """Frozen-encoder inputs of segments (text, tokens): the hidden states that blocks
    `first_trained`..5 read (0-based block b reads layer b), and the mean-piece token vectors of
    layers 0..5 (the head takes those below the first fine-tuned block from here)."""
    from protoact.kb.minilm import _one_blas_thread
    from protoact.nlp.contextual import ContextualVectors, segment_text, token_pieces

    contextual = ContextualVectors(tuple(range(7)))
    encoder = contextual.encoder
    read_layers = list(range(first_trained, encoder.layers))
    frozen_layers = encoder.layers  # layers 0..5
    hidden = encoder.word.shape[1]
    states: dict[int, list[np.ndarray]] = {layer: [] for layer in read_layers}
    window_bounds, segment_windows, pieces_of, frozen, token_bounds = [], [], [], [], [0]
    n_windows = position = 0
    started = time.perf_counter()
    with _one_blas_thread():
        for s, (text, tokens) in enumerate(texts_tokens):
            vectors = np.zeros((len(tokens), frozen_layers * hidden), dtype=np.float32)
            ranges: list[tuple[int, int]] = []
            first_window = n_windows
            if tokens:
                windows, offsets = contextual.windows(segment_text(text, tokens))
                ranges = token_pieces(tokens, offsets)
                stripped = []
                for window in windows:
                    all_states = encoder.hidden_states(window)
                    for layer in read_layers:
                        states[layer].append(all_states[layer])
                    window_bounds.append((position, position + len(window)))
                    position += len(window)
                    n_windows += 1
                    stripped.append(np.concatenate(all_states[:frozen_layers], axis=1)[1:-1])
                if offsets:
                    piece_vectors = np.concatenate(stripped)
                    for i, (k, j) in enumerate(ranges):
                        if j > k:
                            vectors[i] = piece_vectors[k:j].mean(axis=0)
            segment_windows.append((first_window, n_windows))
            pieces_of.append(ranges)
            frozen.append(vectors.astype(np.float16))
            token_bounds.append(token_bounds[-1] + len(tokens))
            if verbose and s % 1000 == 0:
                print(f"encoder inputs: {s} segments, {time.perf_counter() - started:.0f} s", flush=True)
    return EncoderInputs(
        {layer: np.concatenate(states[layer]).astype(np.float32) if states[layer] else np.zeros((0, hidden), np.float32)
         for layer in read_layers},
        np.asarray(window_bounds, dtype=np.int64).reshape(-1, 2), segment_windows, pieces_of,
        np.concatenate(frozen) if frozen else np.zeros((0, frozen_layers * hidden), np.float16),
        np.asarray(token_bounds, dtype=np.int64))


# -- training ---------------------------------------------------------------------------------------

def _torch_block(params: dict, heads: int, eps: float, dropout: float):
    """A BERT block in torch with `params` (NumPy, as MiniLMEncoder.blocks) as its initial weights;
    the same computation as `MiniLMEncoder.hidden_states` (exact GELU)."""
    import torch

    class Block(torch.nn.Module):
        def __init__(self):
            super().__init__()
            self.lin = torch.nn.ModuleDict()
            for name in LINEAR:
                w, b = params[name]
                layer = torch.nn.Linear(w.shape[0], w.shape[1])
                with torch.no_grad():
                    layer.weight.copy_(torch.from_numpy(np.array(w, dtype=np.float32).T.copy()))
                    layer.bias.copy_(torch.from_numpy(np.array(b, dtype=np.float32)))
                self.lin[name] = layer
            self.norms = torch.nn.ModuleDict()
            for name in NORMS:
                g, b = params[name]
                norm = torch.nn.LayerNorm(g.shape[0], eps=eps)
                with torch.no_grad():
                    norm.weight.copy_(torch.from_numpy(np.array(g, dtype=np.float32)))
                    norm.bias.copy_(torch.from_numpy(np.array(b, dtype=np.float32)))
                self.norms[name] = norm
            self.drop = torch.nn.Dropout(dropout)

        def forward(self, x, pad_bias):
            n_batch, n, hidden = x.shape
            d = hidden // heads

            def split(t):
                return t.reshape(n_batch, n, heads, d).transpose(1, 2)

            q, k, v = (split(self.lin[name](x)) for name in ("q", "k", "v"))
            scores = q @ k.transpose(-1, -2) / (d ** 0.5) + pad_bias
            context = (self.drop(torch.softmax(scores, dim=-1)) @ v).transpose(1, 2).reshape(n_batch, n, hidden)
            x = self.norms["ln1"](self.drop(self.lin["out"](context)) + x)
            h = torch.nn.functional.gelu(self.lin["up"](x))
            return self.norms["ln2"](self.drop(self.lin["down"](h)) + x)

        def arrays(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
            out = {name: (self.lin[name].weight.detach().numpy().T.copy(), self.lin[name].bias.detach().numpy().copy())
                   for name in LINEAR}
            out.update({name: (self.norms[name].weight.detach().numpy().copy(),
                               self.norms[name].bias.detach().numpy().copy()) for name in NORMS})
            return out

    return Block()


def _head_modules(dim: int, hidden: int, n_labels: int, init: Path | None, label_names: Sequence[str]):
    """proj, BiLSTM and output layer of an `lstm` head, from `init` (a head.npz of one lstm member) if given."""
    import torch

    proj = torch.nn.Linear(dim, hidden)
    mix = torch.nn.LSTM(hidden, hidden // 2, batch_first=True, bidirectional=True)
    outl = torch.nn.Linear(2 * hidden, n_labels)
    if init is not None:
        with np.load(init) as npz:
            labels = npz["labels"].tobytes().decode("utf-8").split("\n")
            info = json.loads(npz["info"].tobytes().decode("utf-8"))
            if labels != list(label_names) or info.get("kinds") != ["lstm"] or info.get("hidden") != hidden:
                raise ValueError(f"{init}: not a one-member lstm head of size {hidden} over these labels")

            def t(name):
                return torch.from_numpy(npz[name].astype(np.float32))

            with torch.no_grad():
                proj.weight.copy_(t("w_in").T)
                proj.bias.copy_(t("b_in"))
                outl.weight.copy_(t("w_out").T)
                outl.bias.copy_(t("b_out"))
                for suffix, name in (("", "f"), ("_reverse", "b")):
                    getattr(mix, f"weight_ih_l0{suffix}").copy_(t(f"w_ih_{name}").T)
                    getattr(mix, f"weight_hh_l0{suffix}").copy_(t(f"w_hh_{name}").T)
                    getattr(mix, f"bias_ih_l0{suffix}").copy_(t(f"b_{name}"))
                    getattr(mix, f"bias_hh_l0{suffix}").zero_()
    return proj, mix, outl


class FineTuner:
    """The top `k` encoder blocks and an lstm head, trained on `EncoderInputs` of labelled segments."""

    def __init__(self, inputs: EncoderInputs, k: int, label_names: Sequence[str], *, hidden: int = 256,
                 init_head: Path | None = None, block_dropout: float = 0.1, head_dropout: float = 0.3,
                 seed: int = 0):
        import torch

        from protoact.kb.minilm import get_encoder

        torch.manual_seed(seed)
        self.encoder = get_encoder()
        self.k = k
        self.first = self.encoder.layers - k
        if self.first not in inputs.states:
            raise ValueError(f"these encoder inputs start at layer {min(inputs.states)}; k={k} needs layer {self.first}")
        self.inputs = inputs
        self.hidden_size = self.encoder.word.shape[1]
        self.label_names = list(label_names)
        self.blocks = torch.nn.ModuleList([
            _torch_block(self.encoder.blocks[b], self.encoder.heads, self.encoder.eps, block_dropout)
            for b in range(self.first, self.encoder.layers)])
        dim = (self.encoder.layers + 1) * self.hidden_size
        self.hidden = hidden
        self.proj, self.mix, self.outl = _head_modules(dim, hidden, len(label_names), init_head, label_names)
        self.drop = torch.nn.Dropout(head_dropout)
        self.seed = seed

    def _batch(self, segs: Sequence[int]):
        """Tensors of one batch of segments (fixed across epochs)."""
        import torch

        inp = self.inputs
        windows = [w for s in segs for w in range(*inp.segment_windows[s])]
        lengths = [int(inp.window_bounds[w, 1] - inp.window_bounds[w, 0]) for w in windows]
        longest = max(lengths) if lengths else 0
        x = np.zeros((len(windows), longest, self.hidden_size), dtype=np.float32)
        pad = np.full((len(windows), longest), -1e4, dtype=np.float32)
        real = []  # flat (window, position) of each real piece, windows in order
        for r, (w, n) in enumerate(zip(windows, lengths, strict=True)):
            a = int(inp.window_bounds[w, 0])
            x[r, :n] = inp.states[self.first][a:a + n]
            pad[r, :n] = 0.0
            real += [r * longest + p for p in range(1, n - 1)]
        # pooling: token t of the batch = mean of its pieces (batch-flat piece numbering)
        tok_idx, piece_idx, weights, n_tokens, piece_base = [], [], [], 0, 0
        frozen_rows, seg_lengths = [], []
        for s in segs:
            n_pieces = 0
            for i, (k, j) in enumerate(inp.token_pieces[s]):
                for p in range(k, j):
                    tok_idx.append(n_tokens + i)
                    piece_idx.append(piece_base + p)
                    weights.append(1.0 / (j - k))
                n_pieces = max(n_pieces, j)
            a, b = int(inp.token_bounds[s]), int(inp.token_bounds[s + 1])
            frozen_rows.append((a, b))
            seg_lengths.append(b - a)
            n_tokens += b - a
            w0, w1 = inp.segment_windows[s]
            piece_base += sum(int(inp.window_bounds[w, 1] - inp.window_bounds[w, 0]) - 2 for w in range(w0, w1))
        frozen_dim = (self.first + 1) * self.hidden_size
        frozen = np.concatenate([np.asarray(inp.frozen[a:b, :frozen_dim], dtype=np.float32) for a, b in frozen_rows])
        return {"x": torch.from_numpy(x), "pad": torch.from_numpy(pad)[:, None, None, :],
                "real": torch.tensor(real, dtype=torch.int64), "tok": torch.tensor(tok_idx, dtype=torch.int64),
                "piece": torch.tensor(piece_idx, dtype=torch.int64),
                "weight": torch.tensor(weights, dtype=torch.float32)[:, None], "n_tokens": n_tokens,
                "frozen": torch.from_numpy(frozen), "lengths": torch.tensor(seg_lengths, dtype=torch.int64)}

    def _logits(self, batch, train: bool):
        import torch

        x = batch["x"]
        tops = []
        for block in self.blocks:
            x = block(x, batch["pad"])
            tops.append(x.reshape(-1, self.hidden_size)[batch["real"]])
        pieces = torch.cat(tops, dim=1)
        pooled = torch.zeros(batch["n_tokens"], pieces.shape[1]).index_add_(
            0, batch["tok"], pieces[batch["piece"]] * batch["weight"])
        vectors = torch.cat([batch["frozen"], pooled], dim=1)
        rows = torch.split(vectors, batch["lengths"].tolist())
        xb = torch.nn.utils.rnn.pad_sequence(rows, batch_first=True)
        h = torch.nn.functional.gelu(self.proj(self.drop(xb)), approximate="tanh")
        packed = torch.nn.utils.rnn.pack_padded_sequence(self.drop(h), batch["lengths"], batch_first=True,
                                                         enforce_sorted=False)
        out, _ = self.mix(packed)
        out, _ = torch.nn.utils.rnn.pad_packed_sequence(out, batch_first=True, total_length=xb.shape[1])
        return self.outl(self.drop(torch.cat([h, out], dim=2)))

    def batches(self, segs: Sequence[int], budget: int) -> list[list[int]]:
        inp = self.inputs
        size = [sum(int(inp.window_bounds[w, 1] - inp.window_bounds[w, 0]) for w in range(*inp.segment_windows[s]))
                for s in segs]
        order = np.argsort(size, kind="stable")
        out, current, longest = [], [], 0
        for i in order:
            longest = max(longest, size[i])
            if current and longest * (len(current) + 1) > budget:
                out.append(current)
                current, longest = [], size[i]
            current.append(int(segs[i]))
        if current:
            out.append(current)
        return out

    def train(self, segs: Sequence[int], labels: Sequence[Sequence[str]], *, epochs: int, lr_blocks: float,
              lr_head: float, budget: int = 2048, verbose: bool = False, max_batches: int = 0) -> None:
        """Train on the segments numbered `segs` of the inputs (with their BIO `labels`)."""
        import torch

        from protoact.nlp.head import train_step

        torch.set_num_threads(1)
        index = {label: i for i, label in enumerate(self.label_names)}
        targets = {s: torch.tensor([index[label] for label in seg_labels], dtype=torch.int64)
                   for s, seg_labels in zip(segs, labels, strict=True)}
        usable = [s for s in segs if len(targets[s])]
        batch_lists = self.batches(usable, budget)
        if max_batches:
            batch_lists = batch_lists[:max_batches]
        prepared = [self._batch(b) for b in batch_lists]
        ys = [torch.nn.utils.rnn.pad_sequence([targets[s] for s in b], batch_first=True, padding_value=-100).reshape(-1)
              for b in batch_lists]
        head_params = [*self.proj.parameters(), *self.mix.parameters(), *self.outl.parameters()]
        opt = torch.optim.AdamW([{"params": list(self.blocks.parameters()), "lr": lr_blocks},
                                 {"params": head_params, "lr": lr_head}], weight_decay=0.01)
        steps = len(prepared)
        sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=[lr_blocks, lr_head], total_steps=epochs * steps,
                                                    pct_start=0.1)
        rng = np.random.default_rng(self.seed)
        modules = [self.blocks, self.proj, self.mix, self.outl, self.drop]
        for m in modules:
            m.train()
        started = time.perf_counter()
        for epoch in range(epochs):
            loss_sum = 0.0
            for c in rng.permutation(steps):
                logits = self._logits(prepared[c], train=True).reshape(-1, len(self.label_names))
                loss_sum += train_step(opt, sched, logits, ys[c])
            if verbose:
                print(f"fine-tuning epoch {epoch + 1}: loss {loss_sum / steps:.4f} "
                      f"({time.perf_counter() - started:.0f} s)", flush=True)
        for m in modules:
            m.eval()

    def log_probs(self, segs: Sequence[int], budget: int = 4096) -> dict[int, np.ndarray]:
        """(tokens, labels) log-probabilities of each segment (torch; for scoring during experiments)."""
        import torch

        out = {}
        with torch.no_grad():
            for b in self.batches([s for s in segs if self.inputs.token_bounds[s + 1] > self.inputs.token_bounds[s]],
                                  budget):
                batch = self._batch(b)
                lp = torch.log_softmax(self._logits(batch, train=False), dim=-1).numpy()
                for r, s in enumerate(b):
                    out[s] = lp[r, :int(batch["lengths"][r])]
        return out

    def save(self, out_dir: Path, *, weight: float, info: dict) -> None:
        """head.npz (the format `TokenHead` reads) and encoder_top.npz (the fine-tuned blocks)."""
        from protoact.nlp.head import HEAD_FILE, lstm_arrays

        def half(t) -> np.ndarray:
            return t.detach().numpy().astype(np.float16)

        arrays = {"w_in": half(self.proj.weight.T), "b_in": half(self.proj.bias), "w_out": half(self.outl.weight.T),
                  "b_out": half(self.outl.bias), **lstm_arrays(self.mix)}
        head_info = {"kinds": ["lstm"], "layers": list(range(self.encoder.layers + 1)), "hidden": self.hidden,
                     "weight": weight, "fine_tuned_blocks": list(range(self.first, self.encoder.layers)), **info}
        out_dir = Path(out_dir)
        np.savez_compressed(
            out_dir / HEAD_FILE,
            labels=np.frombuffer("\n".join(self.label_names).encode("utf-8"), dtype=np.uint8),
            info=np.frombuffer(json.dumps(head_info).encode("utf-8"), dtype=np.uint8), **arrays)
        write_blocks(out_dir / BLOCKS_FILE,
                     {self.first + i: block.arrays() for i, block in enumerate(self.blocks)}, self.encoder, info)
