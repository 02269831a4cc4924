import json

import pytest
from protoact.action_space import load_program_file, validate_program
from protoact.errors import InputError
from protoact.ir import parse_ir, write_ir
from protoact.pipeline import parse_notes, run_pipeline
from protoact.pipeline.backends import get_backend

from .conftest import biop2e_dirs, require_data

SYNTHETIC = """Initial state: HEK293 cells are grown in MEM with 10% FBS in a T25 flask.

1. Remove the medium from the T25 flask and rinse the cells twice with 3 mL of DPBS.
2. Add 1 mL of Accutase and incubate at 37 °C for 4 min. When the cells detach, add 4 mL of MEM.
3. Centrifuge at 250 × g for 4 min, discard the supernatant, then resuspend the cells in 2 mL of MEM.
4. Dilute the cells to 2 × 10^5 cells/mL and seed 500 μL into each well of a 24-well plate. Culture for 24 h.
5. Add 50 μL of MTT solution to each well and read the absorbance at 570 nm."""


def test_registry_returns_rules_backend():
    be = get_backend("rules")
    assert be.name == "rules" and be.ablation_support["refine"] is True


def test_made_up_protocol_yields_sensible_actions(backend):
    result = run_pipeline(SYNTHETIC, None, backend=backend)
    program = result.schema.program
    assert validate_program(program) == []
    actions = [a["action"] for st in program["stages"] for a in st["subtasks"]]
    for expected in ("discard_medium", "shake", "repeat", "transfer_liquid", "put_into_centrifuge", "set_centrifuge",
                     "start_device", "take_out_centrifuge", "discard_supernatant", "resuspension",
                     "count_cells_trypan_blue", "cell_dilution", "cell_seed", "put_into_incubator", "set_incubator",
                     "add_reagent_to_plate", "measure_cell_viability"):
        assert expected in actions, expected
    assert actions.index("count_cells_trypan_blue") < actions.index("cell_dilution") < actions.index("cell_seed")
    flat = {a["action"]: a for st in program["stages"] for a in st["subtasks"]}
    assert flat["set_centrifuge"] == {"action": "set_centrifuge", "force": "250g", "time": "4min"}
    assert flat["repeat"]["count"] == "1"
    assert flat["cell_seed"]["volume"] == "500μL"
    assert flat["measure_cell_viability"]["wavelength"] == "570nm"
    monitors = [m["type"] for st in program["stages"] for m in st["monitor"]]
    assert "wait_time" in monitors and "resource_ready" in monitors


def test_determinism(backend):
    a = run_pipeline(SYNTHETIC, "1. Before centrifugation, transfer the suspension into a centrifuge tube.", backend=backend)
    b = run_pipeline(SYNTHETIC, "1. Before centrifugation, transfer the suspension into a centrifuge tube.", backend=backend)
    assert write_ir(a.final_ir) == write_ir(b.final_ir)
    assert json.dumps(a.schema.program) == json.dumps(b.schema.program)


@pytest.mark.parametrize("bad", ["", "   \n  ", "abc\x00def"])
def test_bad_input_raises_clean_input_error(backend, bad):
    with pytest.raises(InputError):
        backend.parse(bad, [])


def test_non_utf8_bytes_rejected(backend):
    with pytest.raises(InputError):
        backend.parse(b"\xff\xfe\x00binary", [])


def test_text_without_steps_gives_an_empty_parse_with_sentence_records(backend):
    # issue 9 (bad input): a text that is no protocol is recorded, not refused
    y0, info, _ = backend.parse("The weather was lovely and everyone went home.", [])
    assert y0.blocks == ()
    assert [s["status"] for s in info.extra["sentences"]] == ["not_procedural"]
    program, _ = backend.to_program(y0)
    assert program == {"stages": [{"monitor": [], "subtasks": []}]}


def test_huge_protocol_is_refused_and_a_long_one_is_parsed(backend):
    # Speed is measured by benchmarks/bench_parse_speed.py, not asserted here.
    big = SYNTHETIC * (10_000_000 // len(SYNTHETIC))
    with pytest.raises(InputError, match="limit"):
        backend.parse(big, [])
    medium = SYNTHETIC * 200  # ~200 kB, under the limit
    y0, info, _ = backend.parse(medium, [])
    assert y0.subtask_count > 100


def test_contradicting_notes_are_accounted_not_dropped(backend):
    y0, _, hist = backend.parse(SYNTHETIC, [])
    notes = parse_notes("1. After the first centrifugation, the supernatant must not be discarded.\n2. Use a laser to count.")
    y1, accounts, info, _ = backend.refine(y0, notes, hist, SYNTHETIC)
    assert {a.number for a in accounts} == {1, 2}
    assert any(a.outcome == "not_applied" for a in accounts) and info.warnings


@pytest.mark.parametrize("split", ["dev", "kb"])
def test_every_biop2e_protocol_parses_validates_and_round_trips(backend, split):
    require_data()
    for d in biop2e_dirs(split):
        protocol = (d / "original_protocol.txt").read_text(encoding="utf-8")
        notes = parse_notes((d / "protocol_specific_notes.txt").read_text(encoding="utf-8"))
        result = run_pipeline(protocol, notes, backend=backend)
        for ir in (result.rag.y0, result.final_ir):
            assert parse_ir(write_ir(ir)) == ir, d.name
        assert validate_program(result.schema.program) == [], d.name
        assert {a.number for a in result.refine.notes} == {n.number for n in notes}, d.name


def test_gold_y1_maps_to_valid_programs(backend):
    require_data()
    for split in ("dev", "kb"):
        for d in biop2e_dirs(split):
            ir = parse_ir((d / "monitor_subtask_annotation.txt").read_text(encoding="utf-8"), strict=False)
            program, _ = backend.to_program(ir)
            assert validate_program(program) == [], d.name


def _mean_scores(backend, with_notes: bool, split: str = "dev") -> dict[str, float]:
    from protoact.metrics import score_program

    rows = []
    for d in biop2e_dirs(split):
        protocol = (d / "original_protocol.txt").read_text(encoding="utf-8")
        notes = (d / "protocol_specific_notes.txt").read_text(encoding="utf-8") if with_notes else None
        result = run_pipeline(protocol, notes, backend=backend)
        gt = load_program_file(d / "action_function_annotation.json")
        rows.append(score_program(getattr(gt, "program", gt), result.schema.program, scibert=False).summary())
    return {k: sum(r[k] for r in rows) / len(rows) for k in ("action_f1", "monitor_f1", "action_param_f1", "action_bleu", "monitor_bleu", "ldn")}


def test_dev_mean_scores_stay_above_floor(backend):
    """Regression floor a little below the figures reached (see rules/NOTES.md)."""
    require_data()
    m = _mean_scores(backend, with_notes=True)
    assert m["action_f1"] >= 0.955
    assert m["monitor_f1"] >= 0.935
    assert m["action_param_f1"] >= 0.96
    assert m["action_bleu"] >= 0.83
    assert m["monitor_bleu"] >= 0.725
    assert m["ldn"] <= 0.095


def test_kb_mean_scores_stay_above_floor(backend):
    """The kb split has its own floor. It is not held out: the rules were tuned on dev and kb alike."""
    require_data()
    m = _mean_scores(backend, with_notes=True, split="kb")
    # 0.936 before the safety review; it now refuses one discard that the text makes conditional and
    # the annotation counts as done (one kb protocol), which costs about 0.006
    assert m["action_f1"] >= 0.925
    assert m["monitor_f1"] >= 0.855
    # RefineChecker now makes the kb notes' edits (hepatocytes: the tissue transfer and D-Hanks
    # addition before the first spin), which the gold has but the parser's surplus actions already
    # counted for: parameter keys lose precision there (0.972 -> 0.946 on that protocol)
    assert m["action_param_f1"] >= 0.93
    assert m["action_bleu"] >= 0.74
    assert m["monitor_bleu"] >= 0.715
    assert m["ldn"] <= 0.14
