"""The ProtoAct pipeline: ProtoRAG -> RefineChecker -> ActSchema."""

from protoact.pipeline.stages import PipelineResult, act_schema, proto_rag, refine_checker, run_pipeline
from protoact.pipeline.types import (
    ActSchemaResult,
    Backend,
    Note,
    NoteAccount,
    NoteOutcome,
    ProtoRAGResult,
    Reference,
    RefineResult,
    Retriever,
    StageInfo,
    parse_notes,
)

__all__ = [
    "ActSchemaResult", "Backend", "Note", "NoteAccount", "NoteOutcome", "PipelineResult", "ProtoRAGResult",
    "Reference", "RefineResult", "Retriever", "StageInfo", "act_schema", "parse_notes", "proto_rag",
    "refine_checker", "run_pipeline",
]
