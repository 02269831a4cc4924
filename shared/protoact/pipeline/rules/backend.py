"""The `rules` backend: offline, deterministic, no LLM.

parse:      protocol -> clauses (`clauses.py`) -> operations (`operations.py`) -> Y0 (`planner.py`);
            references rename objects the retrieved examples annotate differently (`exemplars.py`)
refine:     Y0 + reviewer notes -> Y1 (`protoact.refine`: checked edits), one account per note
to_program: Y1 TEXT -> action program (`mapper.py`), valid against the action space
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, ClassVar

from protoact import conventions as conv
from protoact.errors import InputError
from protoact.ir import IntermediateParse
from protoact.pipeline.rules import exemplars, faithful
from protoact.pipeline.rules.clauses import read_protocol_spans
from protoact.pipeline.rules.mapper import ir_to_program
from protoact.pipeline.rules.operations import (
    elided_transfer,
    is_noise,
    mark_wash_spun_after,
    merge_aspirate_then_transfer,
    merge_device_settings,
    merge_removal_into_replacement,
    merge_repeated_culture,
    merge_wash_agitation,
    merge_wash_removal,
    recognise,
    split_culture_at_medium_change,
    why_not_read,
)
from protoact.pipeline.rules.planner import plan
from protoact.pipeline.stages import check_protocol_text
from protoact.pipeline.types import Message, Note, NoteAccount, Reference, StageInfo
from protoact.quantities.reader import SPACE_LIKE


class NoRecognisableSteps(InputError):
    code = "no_recognisable_steps"
    title = "No recognisable protocol steps"


class RulesBackend:
    """See the module docstring. `ablation_support` says which pipeline switches change anything."""

    name = "rules"
    model: str | None = None
    # References: object naming learned from the retrieved annotated examples (exemplars.py).
    ablation_support: ClassVar[dict[str, bool]] = {"rag": True, "refine": True, "schema": False}

    def __init__(self, conventions: str = "biop2e") -> None:
        # which annotation conventions (protoact.conventions) may supply values the text does not state
        self.conventions = conv.check_set(conventions)

    # ------------------------------------------------------------------ ProtoRAG
    def parse(self, protocol: str, references: list[Reference]) -> tuple[IntermediateParse, StageInfo, list[Message]]:
        started = time.perf_counter()
        text = check_protocol_text(protocol)
        info = StageInfo(stage="proto_rag", backend=self.name)
        run = _rules_run(text)
        y0, warnings, counts, unrecognised = run.y0, run.warnings, run.counts, run.unrecognised
        if references and y0.blocks:
            lexicon = exemplars.lexicon_from(references, _plain_y0, _program)
            y0, renamed = exemplars.apply_names(y0, lexicon, _program)
            info.extra["exemplar_renames"] = len(renamed)
            warnings = [*warnings, *renamed]
        problems: list[tuple[tuple[tuple[int, int], ...], str]] = list(run.not_run)
        # the items' names are looked up as written: a no-break or thin space ("1.5\u00a0ml tube") is a space
        # there (one character for one, so every span into the text holds)
        seen = text.translate(SPACE_LIKE)
        if y0.blocks:
            y0 = faithful.itemise(y0, run.block_sources, seen, self.conventions, problems, run.unread_units)
        else:
            warnings = [*warnings, "no laboratory operation recognised: the program is empty (see the sentence records)"]
        for _src, reason in problems:
            warnings.append(f"item not emitted: {reason}")
        info.extra["sentences"] = faithful.sentence_records(seen, run.clause_units, run.op_units, run.initial_span, y0, problems,
                                                                 run.unread_units, run.headings)
        info.extra["conventions"] = self.conventions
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
        if not isinstance(y1, IntermediateParse):
            raise InputError("the intermediate representation is not an IntermediateParse")
        if not y1.blocks:  # nothing recognised: the minimal valid program (one empty stage), no invented item
            info.warnings.append("the intermediate representation has no blocks: the program has one empty stage")
            info.extra.update(trace=[], dropped=[], conventions=self.conventions)
            return {"stages": [{"monitor": [], "subtasks": []}]}, info
        program, trace, warnings, dropped = faithful.assemble(y1, self.conventions)
        if len(warnings) > 12:
            warnings = [*warnings[:12], f"... and {len(warnings) - 12} more"]
        info.warnings.extend(warnings)
        info.extra.update(trace=trace, dropped=dropped, conventions=self.conventions)
        return program, info

    def to_program_unconstrained(self, y1: IntermediateParse) -> tuple[dict[str, Any], StageInfo]:
        """Same mapping without the final validity repair (what the rules produce as they are)."""
        info = StageInfo(stage="act_schema", backend=self.name)
        program, warnings, stats = ir_to_program(y1)
        stats.pop("owners", None)
        info.warnings.extend(warnings)
        info.extra.update(stats)
        return program, info


@dataclass
class _Run:
    y0: IntermediateParse
    warnings: list[str]
    counts: tuple[int, int]
    unrecognised: list[str]
    block_sources: list = field(default_factory=list)
    clause_units: dict = field(default_factory=dict)  # source span -> clause texts read from it
    op_units: dict = field(default_factory=dict)  # source span -> labels of the operations read from it
    initial_span: tuple[int, int] | None = None
    unread_units: dict = field(default_factory=dict)  # source span -> clause texts no operation was read from
    not_run: list = field(default_factory=list)  # (source spans, reason) of clauses recorded but not run (conditional, withheld)
    headings: frozenset = frozenset()  # the spans of the lines that are titles or headings


def _rules_run(text: str) -> _Run:
    """Y0 from the rules alone, with the provenance of each line (see faithful.py)."""
    parsed, clauses = read_protocol_spans(text)
    ops = []
    unrecognised = []
    clause_units: dict = {}
    op_units: dict = {}
    unread_units: dict = {}
    lists = faithful.list_units(text)
    headings = faithful.heading_lines(text)
    not_run: list = []
    for clause in clauses:
        for span in clause.source:
            clause_units.setdefault(span, []).append(clause.text)
        if clause.source and (faithful.is_aside(" ".join(text[a:b] for a, b in clause.source))
                              or all(text[a:b].lstrip().startswith("#") for a, b in clause.source)  # a markdown heading
                              or all(span in headings for span in clause.source)
                              or all(any(a < e and s < b for s, e in lists) for a, b in clause.source)
                              or faithful.is_prohibition(clause.text)):
            continue  # a note, warning, optional branch or materials list: recorded as not_procedural, not planned
        if clause.branch is not None:
            not_run.append((clause.source, f"a conditional step (if {clause.branch[:80]!r}): an action program has no "
                                           "branches, so it is not run unconditionally"))
            continue
        if clause.withheld is not None:
            not_run.append((clause.source, clause.withheld))
            continue
        found, _rule = recognise(clause) if not clause.refers_ahead else ([], None)
        if found:
            ops.extend(found)
            for span in clause.source:
                op_units.setdefault(span, []).extend(o.label for o in found)
        elif ops and (moved := elided_transfer(clause, ops[-1])) is not None:
            ops[-1] = moved  # "remove the top layer and transfer to a new tube": what was removed is moved there
            for span in clause.source:
                op_units.setdefault(span, []).append(moved.label)
        elif (why := why_not_read(clause)) is not None:
            not_run.append((clause.source, why))
        elif not is_noise(clause):
            unrecognised.append(clause.text)
            for span in clause.source:
                unread_units.setdefault(span, []).append(clause.text)
    ops = split_culture_at_medium_change(merge_repeated_culture(merge_wash_agitation(mark_wash_spun_after(
        merge_device_settings(merge_aspirate_then_transfer(merge_wash_removal(merge_removal_into_replacement(ops))))))))
    if not ops:
        return _Run(IntermediateParse(), [], (len(clauses), 0), unrecognised, [], clause_units, op_units, parsed.initial_span,
                    unread_units, not_run, headings)
    block_sources: list = []
    y0, warnings = plan(parsed.initial_state, ops, text, parsed.initial_span, block_sources)
    return _Run(y0, warnings, (len(clauses), len(ops)), unrecognised, block_sources, clause_units, op_units, parsed.initial_span,
                unread_units, not_run, headings)


def _rules_y0(text: str) -> tuple[IntermediateParse, list[str], tuple[int, int], list[str]]:
    """(Y0, warnings, (clauses, operations), unrecognised clause texts) from the rules alone."""
    run = _rules_run(text)
    if not run.y0.blocks:
        raise NoRecognisableSteps("no recognisable protocol steps (no pipetting, centrifugation, incubation, "
                                  "washing, seeding or other laboratory operation found)")
    return run.y0, run.warnings, run.counts, run.unrecognised


def _plain_y0(text: str) -> IntermediateParse:
    return _rules_run(text).y0


def _program(ir: IntermediateParse) -> dict[str, Any]:
    return ir_to_program(ir)[0]
