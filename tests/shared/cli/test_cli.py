"""The `protoact` command line, run as a user runs it (a real subprocess)."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

CALIBRATION_MODELS = ("gpt-5.3", "qwen3-max", "qwen-max", "deepseek-v3.2", "deepseek-r1", "kimi-k2", "glm-4.5")


def protoact(*args, check=False):
    exe = shutil.which("protoact", path=str(Path(sys.executable).parent)) or "protoact"
    proc = subprocess.run([exe, *map(str, args)], capture_output=True, text=True, env={**os.environ, "NO_COLOR": "1"})
    if check:
        assert proc.returncode == 0, proc.stderr
    return proc


def test_schema_prints_the_json_schema():
    schema = json.loads(protoact("schema", check=True).stdout)
    assert schema["title"] == "ProtoAct action program"
    assert "action.set_centrifuge" in schema["$defs"]


def test_validate_lists_violations_with_pointers(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"stages": [{"monitor": [{"type": "wait_time"}],
                                           "subtasks": [{"action": "aspirate", "object": "PBS", "amount": "lots", "x": 1}]}]}))
    proc = protoact("validate", bad)
    assert proc.returncode == 1
    assert "/stages/0/monitor/0/time" in proc.stdout
    assert "/stages/0/subtasks/0/x" in proc.stdout
    assert "/stages/0/subtasks/0/amount" not in proc.stdout  # symbolic amounts are allowed
    good = tmp_path / "good.json"
    good.write_text(json.dumps({"stages": [{"monitor": [], "subtasks": [{"action": "shake", "object": "dish"}]}]}))
    assert protoact("validate", good).returncode == 0


@pytest.mark.parametrize(("content", "message"), [
    (b"", "file is empty"), (b"\xff\xfe\xfa", "not UTF-8"), (b"{nope", "invalid JSON"), (b'{"steps": []}', "not an action program"),
])
def test_bad_input_gives_one_line_error_and_no_traceback(tmp_path, content, message):
    f = tmp_path / "pred.json"
    f.write_bytes(content)
    proc = protoact("score", "--gt", f, "--pred", f)
    assert proc.returncode == 2
    assert message in proc.stderr and str(f) in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_score_reproduces_the_calibration_for_one_model(data_root):
    cal = data_root / "calibration" / "osteoclast"
    expected = json.loads((cal / "expected_metrics.json").read_text())["kimi-k2"]
    out = json.loads(protoact("score", "--gt", cal / "gt_osteoclast.json", "--pred", cal / "kimi-k2_pred_osteoclast.json",
                              check=True).stdout)
    for key in ("action_primitive", "monitor_type", "action_param_key", "monitor_param_key"):
        assert {k: out["detail"][key][k] for k in ("tp", "fp", "fn")} == {k: expected[key][k] for k in ("tp", "fp", "fn")}
    assert out["detail"]["action_param_bleu"]["sum"] == pytest.approx(expected["action_param_bleu"]["sum"], abs=1e-9)
    assert out["summary"]["action_scibert"] is None
    assert "unavailable" in out["detail"]["action_scibert"]["reason"]


def test_bench_scores_ground_truth_against_itself_and_zeroes_missing(data_root, tmp_path):
    dev = data_root / "biop2e" / "dev"
    preds = tmp_path / "preds"
    preds.mkdir()
    slugs = sorted(p.name for p in dev.iterdir() if p.is_dir())
    for slug in slugs[1:]:
        shutil.copy(dev / slug / "action_function_annotation.json", preds / f"{slug}.json")
    out = tmp_path / "out"
    proc = protoact("bench", "--data", dev, "--pred-dir", preds, "--out", out, "--no-progress", check=True)
    assert f"missing predictions (scored as zero): {slugs[0]}" in proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["missing_predictions"] == [slugs[0]]
    assert summary["per_protocol"][slugs[0]]["action_f1"] == 0.0
    for slug in slugs[1:]:
        row = summary["per_protocol"][slug]
        assert row["status"] == "scored"
        for key in ("action_f1", "monitor_f1", "action_param_f1", "monitor_param_f1", "action_bleu", "monitor_bleu"):
            assert row[key] == 1.0, (slug, key)
        assert row["ldn"] == 0.0
    assert set(summary["metrics"]["action_f1"]) >= {"mean", "std"}
    html = (out / "report.html").read_text()
    assert "mean ± std" in html and html.count("data:image/png;base64,") == 3


def test_bench_on_missing_folder_is_a_clean_error(tmp_path):
    proc = protoact("bench", "--data", tmp_path / "nope", "--pred-dir", tmp_path, "--out", tmp_path / "o")
    assert proc.returncode == 2 and "folder not found" in proc.stderr and "Traceback" not in proc.stderr


def test_parse_prints_y0_y1_notes_and_a_valid_program(data_root, tmp_path):
    from protoact.action_space import validate_program

    folder = data_root / "biop2e" / "dev" / "osteoclasts"
    out = tmp_path / "parse.txt"
    proc = protoact("parse", folder / "original_protocol.txt", "--notes", folder / "protocol_specific_notes.txt",
                    "--no-rag", "--format", "both", "--out", out, check=True)
    text = out.read_text()
    assert "# Y0 (ProtoRAG)" in text and "# Y1 (RefineChecker)" in text and "# Notes" in text
    program = json.loads(text.split("# Action program (ActSchema)\n", 1)[1])
    assert validate_program(program) == []
    assert "parsed in" in proc.stderr
    as_json = json.loads(protoact("parse", folder / "original_protocol.txt", "--no-rag", "--format", "json", check=True).stdout)
    assert as_json["stages"]


@pytest.mark.parametrize(("content", "message"), [
    (b"", "file is empty"), (b"\x00\x01\x02binary", "binary file"), (b"caf\xe9", "not UTF-8"),
])
def test_parse_rejects_unusable_protocol_files(tmp_path, content, message):
    f = tmp_path / "protocol.txt"
    f.write_bytes(content)
    proc = protoact("parse", f, "--no-rag")
    assert proc.returncode == 2 and message in proc.stderr and "Traceback" not in proc.stderr


def test_parse_of_text_without_steps_gives_a_record_saying_why(tmp_path):
    # issue 9 (bad input): a text that is no protocol is parsed into the minimal valid program and a
    # record whose sentences say why nothing was mapped, not refused
    f = tmp_path / "protocol.txt"
    f.write_text("The weather was lovely and nobody went to the lab.", encoding="utf-8")
    proc = protoact("parse", f, "--no-rag", "--format", "record")
    assert proc.returncode == 0 and "Traceback" not in proc.stderr
    rec = json.loads(proc.stdout)
    assert rec["program"] == {"stages": [{"monitor": [], "subtasks": []}]}
    assert [s["status"] for s in rec["sentences"]] == ["not_procedural"]
    assert "warning: no laboratory operation recognised" in proc.stderr
