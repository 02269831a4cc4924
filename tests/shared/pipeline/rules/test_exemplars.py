"""Exemplar naming (exemplars.py): references are built from files here, never from Chroma (timing-free)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from protoact.action_space import validate_program
from protoact.ir import parse_ir, write_ir
from protoact.pipeline.rules import exemplars
from protoact.pipeline.rules.backend import _plain_y0, _program
from protoact.pipeline.types import Reference

from .conftest import biop2e_dirs, require_data

EXAMPLE = ("1. Centrifuge the cells at 300 × g for 5 min, then discard the supernatant.\n"
           "2. Resuspend the pellet in 2 mL of cold freezing medium, then aliquot 1 mL into each cryovial.\n"
           "3. Place the cryovials into a -80°C freezer. After 12 h, move them to a liquid-nitrogen storage tank.")
NEW = ("1. Take the cryovial out of the liquid-nitrogen storage tank and thaw it in a water bath at 37°C.\n"
       "2. Transfer the cell suspension from the cryovial to a centrifuge tube containing 5 mL of culture medium "
       "and centrifuge at 200 × g for 5 min.")
RENAMES = {"cryovials": "cell cryopreservation tubes", "cryovial": "cell cryopreservation tube",
           "liquid-nitrogen storage tank": "liquid nitrogen tank"}


def _annotated(program: dict, renames: dict[str, str]) -> dict:
    """The rules' own program with the annotator's names (what a BioP2E annotation looks like)."""
    def fix(value):
        if not isinstance(value, str):
            return value
        return ", ".join(renames.get(part.strip(), part.strip()) for part in value.split(","))
    return {"stages": [{"monitor": [{k: fix(v) for k, v in m.items()} for m in st["monitor"]],
                        "subtasks": [{k: fix(v) for k, v in a.items()} for a in st["subtasks"]]}
                       for st in program["stages"]]}


def _example_folder(tmp_path: Path, protocol: str, renames: dict[str, str], name: str = "example") -> Path:
    folder = tmp_path / name
    folder.mkdir()
    y0 = _plain_y0(protocol)
    (folder / "original_protocol.txt").write_text(protocol, encoding="utf-8")
    (folder / "monitor_subtask_annotation.txt").write_text(write_ir(y0), encoding="utf-8")
    (folder / "action_function_annotation.json").write_text(json.dumps(_annotated(_program(y0), renames)),
                                                             encoding="utf-8")
    return folder


def _chunk_ref(folder: Path, chunk: int = 0) -> Reference:
    """A chunk as KnowledgeBase.search returns it: part of the text, the example in the metadata."""
    return Reference(id=f"abcd-{chunk:03d}", source=folder.name, text="Original Procedure:\n...", distance=0.2,
                     metadata={"entry_id": "abcd", "title": folder.name, "source": str(folder), "chunk": chunk})


def _names(program: dict) -> set[str]:
    return {v for st in program["stages"] for a in st["subtasks"] for k, v in a.items() if k in exemplars.NAME_KEYS}


def test_lexicon_learns_the_annotators_names(tmp_path):
    folder = _example_folder(tmp_path, EXAMPLE, RENAMES)
    lexicon = exemplars.lexicon_from([_chunk_ref(folder, 0), _chunk_ref(folder, 1)], _plain_y0, _program)
    assert lexicon == RENAMES


def test_same_wording_in_a_new_protocol_is_renamed_and_nothing_else_changes(tmp_path, backend):
    folder = _example_folder(tmp_path, EXAMPLE, RENAMES)
    plain, _, _ = backend.parse(NEW, [])
    y0, info, _ = backend.parse(NEW, [_chunk_ref(folder)])
    before, after = _program(plain), _program(y0)
    assert "cell cryopreservation tube" in _names(after) and "cryovial" not in _names(after)
    assert exemplars._signature(before) == exemplars._signature(after)  # same actions, only names differ
    assert info.extra["exemplar_renames"] >= 1
    assert any(w.startswith("exemplar_naming:") for w in info.warnings)
    assert validate_program(backend.to_program(y0)[0]) == []
    assert parse_ir(write_ir(y0)) == y0  # Y0 round-trips


def test_no_references_or_uninformative_references_change_nothing(tmp_path, backend):
    plain, _, _ = backend.parse(NEW, [])
    junk = [Reference(id="x", source="notes.txt", text="Some text about cryovials."),
            Reference(id="y", source=str(tmp_path / "missing"), text="Parsing Result:\nMonitor Condition: x")]
    y0, info, _ = backend.parse(NEW, junk)
    assert y0 == plain and info.extra["exemplar_renames"] == 0


def test_no_rename_when_the_annotation_also_keeps_the_wording(tmp_path):
    # the annotator kept "cryovial" in one place: the wording is not canonicalised away
    folder = _example_folder(tmp_path, EXAMPLE + "\n4. Label one more cryovial.", RENAMES)
    data = json.loads((folder / "action_function_annotation.json").read_text())
    data["stages"][0]["monitor"].append({"type": "resource_ready", "prepare": "cryovial"})
    (folder / "action_function_annotation.json").write_text(json.dumps(data))
    lexicon = exemplars.lexicon_from([_chunk_ref(folder)], _plain_y0, _program)
    assert "cryovial" not in lexicon and lexicon.get("liquid-nitrogen storage tank") == "liquid nitrogen tank"


def test_no_rename_to_another_thing_the_example_protocol_names(tmp_path):
    # the example's protocol itself says "beaker": the annotation's beaker is another object, not a rename
    renames = {"culture dish": "beaker"}
    folder = _example_folder(tmp_path, EXAMPLE.replace("Centrifuge the cells", "Rinse a beaker. Centrifuge the cells"),
                             renames)
    assert "culture dish" not in exemplars.lexicon_from([_chunk_ref(folder)], _plain_y0, _program)


def test_positional_wording_is_no_rename():
    assert not exemplars._plausible("centrifuge tube", "new centrifuge tube")
    assert not exemplars._plausible("culture dish", "cells in culture dish")
    assert exemplars._plausible("cryovial", "cell cryopreservation tube")


def test_chunks_without_a_readable_folder_are_joined(tmp_path):
    y0 = _plain_y0(EXAMPLE)
    text = f"Original Procedure:\n{EXAMPLE}\n\nParsing Result:\n\n{write_ir(y0)}"
    cut = len(text) // 2
    refs = [Reference(id="e-001", source="ex", text=text[cut - 40:], metadata={"entry_id": "e", "chunk": 1}),
            Reference(id="e-000", source="ex", text=text[:cut], metadata={"entry_id": "e", "chunk": 0})]
    [(protocol, ir_text, program)] = exemplars._examples(refs)
    assert protocol == EXAMPLE and program is None
    assert parse_ir(ir_text, strict=False) == y0
    # the annotation keeps the protocol's wording, so the chunks alone teach no rename here
    assert exemplars.lexicon_from(refs, _plain_y0, _program) == {}


def test_kb_examples_rename_only_within_the_same_actions(backend):
    """Real BioP2E folders as exemplars (leave-one-out): thawing learns the tank name from cryopreservation."""
    require_data()
    kb = {d.name: d for d in biop2e_dirs("kb")}
    if "suspension-cell-thawing" not in kb or "suspension-cell-cryopreservation" not in kb:
        pytest.skip("kb protocols not found")
    ref = Reference(id="r-000", source="ex", text="", metadata={"source": str(kb["suspension-cell-cryopreservation"])})
    protocol = (kb["suspension-cell-thawing"] / "original_protocol.txt").read_text(encoding="utf-8")
    plain, _, _ = backend.parse(protocol, [])
    y0, _, _ = backend.parse(protocol, [ref])
    assert "liquid nitrogen tank" in _names(_program(y0))
    assert exemplars._signature(_program(y0)) == exemplars._signature(_program(plain))
