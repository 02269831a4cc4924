"""Benchmarking: score predictions (or run the pipeline) over a BioP2E-format folder and report."""

from protoact.bench.report import write_report
from protoact.bench.scoring import (
    BenchReport,
    ProtocolOutcome,
    read_prediction_dir,
    score_outcome,
    score_predictions,
)

__all__ = ["BenchReport", "ProtocolOutcome", "read_prediction_dir", "score_outcome", "score_predictions", "write_report"]
