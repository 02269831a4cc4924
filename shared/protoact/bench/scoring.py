"""Score a set of predicted programs against BioP2E-format ground truth."""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from protoact.action_space import load_program_file, load_program_lenient
from protoact.biop2e import ANNOTATION_FILE, BioP2EProtocol
from protoact.errors import ProtoActError
from protoact.metrics import aggregate, score_program

EMPTY_PROGRAM: dict[str, Any] = {"stages": []}


@dataclass
class ProtocolOutcome:
    slug: str
    status: str  # "scored" | "missing_prediction" | "invalid_prediction" | "pipeline_error"
    summary: dict[str, float | None]
    detail: dict[str, Any]
    problem: str | None = None
    quirks: list[dict[str, str]] = field(default_factory=list)
    gt_program: dict[str, Any] | None = None
    pred_program: dict[str, Any] | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"status": self.status, **self.summary, "problem": self.problem, "quirks": self.quirks,
                "detail": self.detail, **({"extra": self.extra} if self.extra else {})}


@dataclass
class BenchReport:
    per_protocol: dict[str, ProtocolOutcome]
    config: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def metrics(self) -> dict[str, dict[str, Any]]:
        return aggregate({slug: o.summary for slug, o in self.per_protocol.items()})

    @property
    def missing(self) -> list[str]:
        return [s for s, o in self.per_protocol.items() if o.status == "missing_prediction"]

    @property
    def failed(self) -> list[str]:
        return [s for s, o in self.per_protocol.items() if o.status in ("invalid_prediction", "pipeline_error")]

    def to_dict(self) -> dict[str, Any]:
        return {
            "metrics": self.metrics,
            "per_protocol": {s: o.to_dict() for s, o in self.per_protocol.items()},
            "missing_predictions": self.missing,
            "failed_predictions": self.failed,
            "config": self.config,
            "timings": self.timings,
        }


def _require_gt(protocol: BioP2EProtocol) -> dict[str, Any]:
    if ANNOTATION_FILE not in protocol.files:
        raise ProtoActError(f"no {ANNOTATION_FILE}: cannot score", source=str(protocol.path))
    return protocol.program or EMPTY_PROGRAM


def score_outcome(protocol: BioP2EProtocol, prediction: Mapping[str, Any] | ProtoActError | None, *,
                  scibert: Any = False, status: str | None = None) -> ProtocolOutcome:
    """Score one protocol. A missing or unreadable prediction scores as an empty program (zero),
    and the outcome says why; it is never dropped."""
    gt = _require_gt(protocol)
    quirks: list[dict[str, str]] = []
    problem = None
    if prediction is None:
        pred, status, problem = EMPTY_PROGRAM, status or "missing_prediction", "no prediction file"
    elif isinstance(prediction, ProtoActError):
        pred, status, problem = EMPTY_PROGRAM, status or "invalid_prediction", str(prediction)
    else:
        try:
            loaded = load_program_lenient(prediction)
            pred, quirks = loaded.program, [q.to_dict() for q in loaded.quirks]
            status = status or "scored"
        except ProtoActError as exc:
            pred, status, problem = EMPTY_PROGRAM, "invalid_prediction", str(exc)
    score = score_program(gt, pred, scibert=scibert)
    return ProtocolOutcome(slug=protocol.slug, status=status, summary=score.summary(), detail=score.to_dict(),
                           problem=problem, quirks=quirks, gt_program=gt, pred_program=pred)


def read_prediction_dir(pred_dir: Path, slugs: Iterable[str]) -> dict[str, dict[str, Any] | ProtoActError | None]:
    pred_dir = Path(pred_dir)
    if not pred_dir.is_dir():
        raise ProtoActError("prediction folder not found", source=str(pred_dir))
    out: dict[str, dict[str, Any] | ProtoActError | None] = {}
    for slug in slugs:
        path = pred_dir / f"{slug}.json"
        if not path.exists():
            out[slug] = None
            continue
        try:
            out[slug] = load_program_file(path).program
        except ProtoActError as exc:
            out[slug] = exc
    return out


def score_predictions(protocols: list[BioP2EProtocol], predictions: Mapping[str, Any], *, scibert: Any = False,
                      progress: bool = True, config: dict[str, Any] | None = None) -> BenchReport:
    started = time.perf_counter()
    outcomes = {}
    for protocol in tqdm(protocols, desc="scoring", unit="protocol", disable=not progress, leave=False):
        outcomes[protocol.slug] = score_outcome(protocol, predictions.get(protocol.slug), scibert=scibert)
    return BenchReport(per_protocol=outcomes, config=dict(config or {}),
                       timings={"scoring_s": time.perf_counter() - started})
