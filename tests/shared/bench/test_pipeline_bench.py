"""`protoact bench` running the pipeline (rules backend) over a BioP2E-format folder."""

import json
import shutil

from protoact.action_space import validate_program
from protoact.bench.pipeline_run import ABLATIONS, Configuration, ablation_note, run_on_folder
from protoact.biop2e import load_dataset
from protoact.ir import parse_ir
from protoact.pipeline.backends import get_backend


def _two_protocols(data_root, tmp_path):
    data = tmp_path / "data"
    for slug in ("osteoclasts", "adherent-cell-passage"):
        shutil.copytree(data_root / "biop2e" / "dev" / slug, data / slug)
    return data


def test_run_on_folder_writes_predictions_and_intermediates_and_scores(data_root, tmp_path):
    data = _two_protocols(data_root, tmp_path)
    out = tmp_path / "out"
    report = run_on_folder(load_dataset(data), backend=get_backend("rules"), retriever=None,
                           config=Configuration("full"), out_dir=out, progress=False)
    assert set(report.per_protocol) == {"osteoclasts", "adherent-cell-passage"}
    for slug, outcome in report.per_protocol.items():
        program = json.loads((out / "predictions" / f"{slug}.json").read_text())
        assert validate_program(program) == []
        parse_ir((out / "intermediate" / f"{slug}.txt").read_text())
        assert outcome.status == "scored"
        assert 0.5 < outcome.summary["action_f1"] <= 1.0
        assert outcome.extra["notes"], "the protocol's notes were given to RefineChecker"
    assert report.timings["parse_p50_ms"] > 0


def test_ablation_marks_inert_switches_instead_of_numbers():
    rules = get_backend("rules")
    notes = {c.name: ablation_note(rules, c) for c in ABLATIONS}
    assert notes["ProtoAct (full)"] is None
    assert notes["w/o RefineChecker"] is None
    for name, switch in (("w/o ProtoRAG", "rag"), ("w/o ActSchema", "schema")):
        if rules.ablation_support.get(switch, True):
            assert notes[name] is None
        else:
            assert "no effect" in notes[name]


def test_bench_cli_ablation_writes_the_table(data_root, tmp_path):
    from protoact.cli.main import app
    from typer.testing import CliRunner

    data = _two_protocols(data_root, tmp_path)
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["bench", "--data", str(data), "--backend", "rules", "--out", str(out),
                                      "--ablation", "--no-rag", "--no-progress"])
    assert result.exit_code == 0, result.output
    table = (out / "ablation.md").read_text()
    assert table.count("\n") == 2 + len(ABLATIONS)
    summary = json.loads((out / "summary.json").read_text())
    assert [row["name"] for row in summary["ablation"]] == [c.name for c in ABLATIONS]
    assert "Ablation" in (out / "report.html").read_text()
