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
