"""`protoact parse --batch` and `--format record` run as a user runs them (a real subprocess)."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path


def protoact(*args):
    exe = shutil.which("protoact", path=str(Path(sys.executable).parent)) or "protoact"
    return subprocess.run([exe, *map(str, args)], capture_output=True, text=True, env={**os.environ, "NO_COLOR": "1"})


def test_batch_parses_every_file_records_the_bad_one_and_goes_on(tmp_path):
    src = tmp_path / "in"
    (src / "spin-down").mkdir(parents=True)
    (src / "wash.txt").write_text("1. Wash the cells twice with 4 mL of PBS.\n", encoding="utf-8")
    (src / "spin-down" / "original_protocol.txt").write_text("Spin the tube at 200 x g for 3 min.\n", encoding="utf-8")
    (src / "broken.txt").write_bytes(b"\x00\x01\x02")
    out = tmp_path / "out"
    result = protoact("parse", "--batch", src, "--out", out, "--format", "record", "--no-rag", "--no-progress")
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in out.iterdir()) == ["broken.error.json", "spin-down.json", "summary.json", "wash.json"]
    rec = json.loads((out / "wash.json").read_text(encoding="utf-8"))
    assert set(rec) == {"program", "trace", "sentences", "notes", "warnings"}
    assert "binary" in json.loads((out / "broken.error.json").read_text(encoding="utf-8"))["error"]
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert [f["ok"] for f in summary["files"]] == [False, True, True]


def test_batch_fails_only_when_every_file_failed(tmp_path):
    src = tmp_path / "in"
    src.mkdir()
    (src / "broken.txt").write_bytes(b"\x00\x01\x02")
    result = protoact("parse", "--batch", src, "--out", tmp_path / "out", "--no-rag", "--no-progress")
    assert result.returncode == 1


def test_parse_record_to_file(tmp_path):
    p = tmp_path / "p.txt"
    p.write_text("1. Centrifuge the tube at 150 x g for 4 min.\n", encoding="utf-8")
    result = protoact("parse", p, "--format", "record", "--out", tmp_path / "r.json", "--no-rag")
    assert result.returncode == 0, result.stderr
    rec = json.loads((tmp_path / "r.json").read_text(encoding="utf-8"))
    spin = next(t for t in rec["trace"] if t["values"].get("force"))
    a, b = spin["values"]["force"]["span"]
    assert p.read_text(encoding="utf-8")[a:b] == "150 x g"


def test_batch_with_worker_processes_writes_what_one_process_writes(tmp_path):
    src = tmp_path / "in"
    (src / "seed-plate").mkdir(parents=True)
    (src / "wash.txt").write_text("1. Rinse the dish two times with 3 mL of warm PBS.\n", encoding="utf-8")
    (src / "spin.txt").write_text("1. Spin the cell suspension at 250 x g for 6 min.\n2. Remove the supernatant.\n",
                                  encoding="utf-8")
    (src / "seed-plate" / "original_protocol.txt").write_text("Seed the cells into a 6-well plate and incubate at 37 °C.\n",
                                                             encoding="utf-8")
    (src / "broken.txt").write_bytes(b"\x00\x01\x02")
    outputs = {}
    for jobs in (1, 2):
        out = tmp_path / f"out{jobs}"
        result = protoact("parse", "--batch", src, "--out", out, "--format", "record", "--no-rag", "--no-progress",
                          "--jobs", jobs)
        assert result.returncode == 0, result.stderr
        outputs[jobs] = {p.name: p.read_bytes() for p in out.iterdir()}
    assert sorted(outputs[2]) == ["broken.error.json", "seed-plate.json", "spin.json", "summary.json", "wash.json"]
    assert outputs[2] == outputs[1]
