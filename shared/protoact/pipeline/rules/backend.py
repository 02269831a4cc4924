"""The `rules` backend: offline, deterministic, no LLM.

parse:      protocol -> clauses (`clauses.py`) -> operations (`operations.py`) -> Y0 (`planner.py`);
            references rename objects the retrieved examples annotate differently (`exemplars.py`)
refine:     Y0 + reviewer notes -> Y1 (`protoact.refine`: checked edits), one account per note
to_program: Y1 TEXT -> action program (`mapper.py`), valid against the action space
"""

from __future__ import annotations

import time
from typing import Any, ClassVar

from protoact.action_space import validate_program
from protoact.errors import InputError
from protoact.ir import IntermediateParse
from protoact.pipeline.rules import exemplars
from protoact.pipeline.rules.clauses import read_protocol
from protoact.pipeline.rules.mapper import ir_to_program
from protoact.pipeline.rules.operations import (
    is_noise,
    merge_aspirate_then_transfer,
    merge_device_settings,
    merge_repeated_culture,
    recognise,
    split_culture_at_medium_change,
)
from protoact.pipeline.rules.planner import plan
from protoact.pipeline.stages import check_protocol_text
from protoact.pipeline.types import Message, Note, NoteAccount, Reference, StageInfo


class NoRecognisableSteps(InputError):
    code = "no_recognisable_steps"
    title = "No recognisable protocol steps"


class RulesBackend:
    """See the module docstring. `ablation_support` says which pipeline switches change anything."""

    name = "rules"
    model: str | None = None
    # References: object naming learned from the retrieved annotated examples (exemplars.py).
    ablation_support: ClassVar[dict[str, bool]] = {"rag": True, "refine": True, "schema": False}

    # ------------------------------------------------------------------ ProtoRAG
    def parse(self, protocol: str, references: list[Reference]) -> tuple[IntermediateParse, StageInfo, list[Message]]:
        started = time.perf_counter()
        text = check_protocol_text(protocol)
        info = StageInfo(stage="proto_rag", backend=self.name)
        y0, warnings, counts, unrecognised = _rules_y0(text)
        if references:
            lexicon = exemplars.lexicon_from(references, _plain_y0, _program)
            y0, renamed = exemplars.apply_names(y0, lexicon, _program)
            info.extra["exemplar_renames"] = len(renamed)
            warnings = [*warnings, *renamed]
        if not y0.blocks:
            raise NoRecognisableSteps("the recognised operations produced no subtasks")
        info.warnings.extend(warnings)
        for t in unrecognised[:20]:
            info.warnings.append(f"clause not recognised, left out: {t[:100]!r}")
        if len(unrecognised) > 20:
            info.warnings.append(f"... and {len(unrecognised) - 20} more unrecognised clauses")
        info.extra.update({"clauses": counts[0], "operations": counts[1], "unrecognised_clauses": len(unrecognised),
                           "references_used": len(references), "parse_ms": (time.perf_counter() - started) * 1000})
        history: list[Message] = [{"role": "user", "content": text[:20000]},
                                  {"role": "assistant", "content": "(rules backend Y0)"}]
        return y0, info, history

    # ------------------------------------------------------------------ RefineChecker
    def refine(self, y0: IntermediateParse, notes: list[Note], history: list[Message],
               protocol: str) -> tuple[IntermediateParse, list[NoteAccount], StageInfo, list[Message]]:
        info = StageInfo(stage="refine_checker", backend=self.name)
        from protoact.refine import refine_notes

        y1, accounts, warnings = refine_notes(y0, notes, protocol)
        info.warnings.extend(warnings)
        info.extra["applied"] = sum(1 for a in accounts if a.outcome == "applied")
        new_history = [*history, {"role": "user", "content": "\n".join(f"{n.number}. {n.text}" for n in notes)},
                       {"role": "assistant", "content": "(rules backend Y1)"}]
        return y1, accounts, info, new_history

    # ------------------------------------------------------------------ ActSchema
    def to_program(self, y1: IntermediateParse) -> tuple[dict[str, Any], StageInfo]:
        info = StageInfo(stage="act_schema", backend=self.name)
        if not isinstance(y1, IntermediateParse) or not y1.blocks:
            raise InputError("the intermediate representation has no blocks")
        program, warnings, stats = ir_to_program(y1)
        program = _ensure_valid(program, warnings)
        info.warnings.extend(warnings)
        info.extra.update(stats)
        return program, info

    def to_program_unconstrained(self, y1: IntermediateParse) -> tuple[dict[str, Any], StageInfo]:
        """Same mapping without the final validity repair (what the rules produce as they are)."""
        info = StageInfo(stage="act_schema", backend=self.name)
        program, warnings, stats = ir_to_program(y1)
        info.warnings.extend(warnings)
        info.extra.update(stats)
        return program, info


def _rules_y0(text: str) -> tuple[IntermediateParse, list[str], tuple[int, int], list[str]]:
    """(Y0, warnings, (clauses, operations), unrecognised clause texts) from the rules alone."""
    initial, clauses = read_protocol(text)
    ops = []
    unrecognised = []
    for clause in clauses:
        found, _rule = recognise(clause)
        if found:
            ops.extend(found)
        elif not is_noise(clause):
            unrecognised.append(clause.text)
    ops = split_culture_at_medium_change(merge_repeated_culture(merge_device_settings(merge_aspirate_then_transfer(ops))))
    if not ops:
        raise NoRecognisableSteps("no recognisable protocol steps (no pipetting, centrifugation, incubation, "
                                  "washing, seeding or other laboratory operation found)")
    y0, warnings = plan(initial, ops, text)
    return y0, warnings, (len(clauses), len(ops)), unrecognised


def _plain_y0(text: str) -> IntermediateParse:
    return _rules_y0(text)[0]


def _program(ir: IntermediateParse) -> dict[str, Any]:
    return ir_to_program(ir)[0]




def _ensure_valid(program: dict[str, Any], warnings: list[str]) -> dict[str, Any]:
    """Drop any item the action space rejects (a rule bug must not make the stage fail) and say so."""
    violations = validate_program(program)
    if not violations:
        return program
    bad: set[tuple[int, str, int]] = set()
    for v in violations:
        parts = v.pointer.strip("/").split("/")
        if len(parts) >= 4 and parts[0] == "stages":
            bad.add((int(parts[1]), parts[2], int(parts[3])))
        warnings.append(f"dropped invalid item: {v}")
    stages = []
    for s, stage in enumerate(program["stages"]):
        stages.append({"monitor": [m for i, m in enumerate(stage["monitor"]) if (s, "monitor", i) not in bad],
                       "subtasks": [a for i, a in enumerate(stage["subtasks"]) if (s, "subtasks", i) not in bad]})
    stages = [st for st in stages if st["monitor"] or st["subtasks"]]
    for st in stages:
        if not st["monitor"]:
            st["monitor"] = [{"type": "visual_state", "observe": "previous subtasks completed"}]
    if not stages:
        stages = [{"monitor": [{"type": "visual_state", "observe": "nothing recognised"}], "subtasks": []}]
    program = {"stages": stages}
    if validate_program(program):  # e.g. a repeat whose target was dropped
        for st in program["stages"]:
            st["subtasks"] = [a for a in st["subtasks"] if a.get("action") != "repeat"]
    return program
