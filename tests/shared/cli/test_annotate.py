"""`protoact annotate` run as a user runs it (a real subprocess), on texts written for the test."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

from protoact.nlp.brat import read_ann


def protoact(*args):
    exe = shutil.which("protoact", path=str(Path(sys.executable).parent)) or "protoact"
    return subprocess.run([exe, *map(str, args)], capture_output=True, text=True, env={**os.environ, "NO_COLOR": "1"})


def test_annotates_a_folder_and_reports_bad_files_without_stopping(tmp_path):
    src = tmp_path / "in"
    (src / "thaw-cells").mkdir(parents=True)
    (src / "wash.txt").write_text("Wash the cells twice with 5 ml PBS.\nSpin for 3 min.\n", encoding="utf-8")
    (src / "thaw-cells" / "original_protocol.txt").write_text("1. Thaw the vial at 37 °C for 2 min.\n",
                                                               encoding="utf-8")
    (src / "empty.txt").write_text("", encoding="utf-8")
    (src / "binary.txt").write_bytes(b"\x00\x01\x02")
    out = tmp_path / "out"
    result = protoact("annotate", src, "--out", out, "--no-progress")
    assert result.returncode == 2
    errors = [line for line in result.stderr.splitlines() if line.startswith("error: ")]
    assert len(errors) == 2 and any("empty.txt: file is empty" in e for e in errors)
    assert any("binary.txt" in e for e in errors)
    assert sorted(p.name for p in out.iterdir()) == ["thaw-cells.ann", "wash.ann"]
    text = (src / "wash.txt").read_text(encoding="utf-8")
    entities = read_ann(out / "wash.ann", text)
    assert ("Action", "Wash") in {(e.type, e.text) for e in entities}
    assert ("Amount", "5 ml") in {(e.type, e.text) for e in entities}
    assert "annotated 2 of 4 protocol(s)" in result.stderr


def test_annotates_one_file(tmp_path):
    path = tmp_path / "spin.txt"
    path.write_text("Centrifuge at 500 x g for 5 min.", encoding="utf-8")
    result = protoact("annotate", path, "--out", tmp_path / "out")
    assert result.returncode == 0, result.stderr
    lines = (tmp_path / "out" / "spin.ann").read_text(encoding="utf-8").splitlines()
    assert lines and all(line.startswith("T") and line.count("\t") == 2 for line in lines)


def test_a_missing_source_is_a_one_line_error(tmp_path):
    result = protoact("annotate", tmp_path / "nope", "--out", tmp_path / "out")
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [f"error: {tmp_path / 'nope'}: not found"]
