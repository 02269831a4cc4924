"""Run the pipeline over every protocol of a BioP2E-format folder, then score the programs."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from protoact.bench.scoring import BenchReport, score_outcome
from protoact.biop2e import BioP2EProtocol
from protoact.errors import ProtoActError
from protoact.ir import write_ir
from protoact.pipeline import Backend, Retriever, run_pipeline


@dataclass(frozen=True)
class Configuration:
    name: str
    use_rag: bool = True
    use_refine: bool = True
    use_schema: bool = True

    @property
    def switched_off(self) -> list[str]:
        return [s for s, on in (("rag", self.use_rag), ("refine", self.use_refine), ("schema", self.use_schema)) if not on]


# The paper's ablation table: the full pipeline, then each stage removed in turn.
ABLATIONS = (
    Configuration("ProtoAct (full)"),
    Configuration("w/o ProtoRAG", use_rag=False),
    Configuration("w/o ActSchema", use_schema=False),
    Configuration("w/o RefineChecker", use_refine=False),
)


def run_on_folder(protocols: list[BioP2EProtocol], *, backend: Backend, retriever: Retriever | None,
                  config: Configuration, top_k: int = 5, out_dir: Path | None = None, scibert: Any = False,
                  progress: bool = True) -> BenchReport:
    """Parse every protocol (its notes as RefineChecker input unless refine is off), write
    `predictions/<slug>.json` and `intermediate/<slug>.txt` under `out_dir`, and score."""
    if out_dir is not None:
        (out_dir / "predictions").mkdir(parents=True, exist_ok=True)
        (out_dir / "intermediate").mkdir(parents=True, exist_ok=True)
    outcomes = {}
    parse_ms: list[float] = []
    retrieval_ms: list[float] = []
    started = time.perf_counter()
    for protocol in tqdm(protocols, desc=config.name, unit="protocol", disable=not progress, leave=False):
        try:
            text = protocol.protocol_text
            if text is None:
                raise ProtoActError("no original_protocol.txt", source=str(protocol.path))
            t0 = time.perf_counter()
            result = run_pipeline(text, protocol.notes_text if config.use_refine else None, backend=backend,
                                  retriever=retriever, top_k=top_k, use_rag=config.use_rag,
                                  use_refine=config.use_refine, use_schema=config.use_schema)
            parse_ms.append((time.perf_counter() - t0) * 1000)
            retrieval_ms.append(float(result.rag.info.extra.get("retrieval_ms", 0.0)))
        except ProtoActError as exc:
            outcomes[protocol.slug] = score_outcome(protocol, exc, scibert=scibert, status="pipeline_error")
            continue
        if out_dir is not None:
            (out_dir / "predictions" / f"{protocol.slug}.json").write_text(
                json.dumps(result.schema.program, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
            (out_dir / "intermediate" / f"{protocol.slug}.txt").write_text(write_ir(result.final_ir), encoding="utf-8")
        outcome = score_outcome(protocol, result.schema.program, scibert=scibert)
        outcome.extra = {
            "llm": llm_usage(result),
            "violations": len(result.schema.violations),
            "notes": [n.to_dict() for n in result.refine.notes] if result.refine else [],
            "references": [r.id for r in result.rag.references],
            "warnings": result.rag.info.warnings + (result.refine.info.warnings if result.refine else [])
            + result.schema.info.warnings,
        }
        outcomes[protocol.slug] = outcome
    timings = {"total_s": time.perf_counter() - started}
    if parse_ms:
        timings["parse_p50_ms"] = _median(parse_ms)
        timings["parse_max_ms"] = max(parse_ms)
        # Retrieval embeds the protocol with MiniLM; the stages themselves are what the rules cost.
        timings["retrieval_p50_ms"] = _median(retrieval_ms)
        timings["stages_p50_ms"] = _median([p - r for p, r in zip(parse_ms, retrieval_ms, strict=True)])
    return BenchReport(per_protocol=outcomes, timings=timings,
                       config={"configuration": config.name, "backend": backend.name, "model": backend.model,
                               "use_rag": config.use_rag, "use_refine": config.use_refine,
                               "use_schema": config.use_schema, "top_k": top_k})


def llm_usage(result: Any) -> dict[str, int]:
    """LLM calls and tokens one protocol cost, over the three stages (zero for the rules backend)."""
    infos = [result.rag.info, result.schema.info] + ([result.refine.info] if result.refine else [])
    return {"calls": sum(int(i.extra.get("calls", 0) or 0) for i in infos),
            "prompt_tokens": sum(int(i.prompt_tokens or 0) for i in infos),
            "completion_tokens": sum(int(i.completion_tokens or 0) for i in infos)}


def _median(values: list[float]) -> float:
    ordered = sorted(values)
    return ordered[len(ordered) // 2]


def ablation_note(backend: Backend, config: Configuration) -> str | None:
    """Why a configuration has no number for this backend (the switch changes nothing), if so."""
    support = getattr(backend, "ablation_support", {"rag": True, "refine": True, "schema": True})
    inert = [s for s in config.switched_off if not support.get(s, True)]
    if inert:
        return f"no effect for the {backend.name} backend ({', '.join(inert)} switch is inert)"
    return None
