"""`protoact kb ...` (the Typer sub-app in protoact.cli.kb) on a real store."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from protoact.cli.kb import app
from typer.testing import CliRunner

runner = CliRunner()


def _kb(args: list[str], kb_dir: Path):
    return runner.invoke(app, [*args, "--kb-dir", str(kb_dir)])


def test_cli_add_list_search_remove(tmp_path: Path, examples_dir: Path) -> None:
    kb_dir = tmp_path / "kb"
    added = _kb(["add", str(examples_dir), "--json", "--chunk-size", "800", "--chunk-overlap", "100"], kb_dir)
    assert added.exit_code == 0, added.output
    report = json.loads(added.stdout)
    assert len(report["added"]) == 3 and report["added"][0]["chunk_size"] == 800
    again = _kb(["add", str(examples_dir / "hela-seeding-96-well")], kb_dir)
    assert again.exit_code == 0 and "skipped" in again.stdout

    listed = json.loads(_kb(["list", "--json"], kb_dir).stdout)
    assert {e["title"] for e in listed} == {"hek293-passage-trypsin", "hela-seeding-96-well", "pbmc-isolation-ficoll"}

    found = _kb(["search", "dilute HeLa cells to 5×10^4 cells/mL and seed 100 μL per well in a 96-well plate", "-k", "2", "--json"], kb_dir)
    hits = json.loads(found.stdout)
    assert len(hits) == 2 and hits[0]["source"] == "hela-seeding-96-well"
    text = _kb(["search", "trypsin", "-k", "1"], kb_dir)
    assert text.exit_code == 0 and text.stdout.startswith("1. ")

    target = next(e for e in listed if e["title"] == "pbmc-isolation-ficoll")
    removed = _kb(["remove", target["id"]], kb_dir)
    assert removed.exit_code == 0 and "pbmc-isolation-ficoll" in removed.stdout
    assert len(json.loads(_kb(["list", "--json"], kb_dir).stdout)) == 2


def test_cli_errors_are_one_line(tmp_path: Path, examples_dir: Path) -> None:
    kb_dir = tmp_path / "kb"
    for args in (["add", str(tmp_path / "nope")], ["remove", "abcdef0123"], ["search", " "],
                 ["add", str(examples_dir), "--chunk-size", "20"]):
        result = _kb(args, kb_dir)
        assert result.exit_code != 0
        lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
        assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
        assert "Traceback" not in result.output


def test_cli_store_persists_between_processes(tmp_path: Path, examples_dir: Path) -> None:
    env = {**os.environ, "PROTOACT_KB_DIR": str(tmp_path / "kb"), "HF_HUB_OFFLINE": "1"}
    cmd = [sys.executable, "-c", "from protoact.cli.kb import app; app()"]
    add = subprocess.run([*cmd, "add", str(examples_dir / "hek293-passage-trypsin")], env=env,
                         capture_output=True, text=True, timeout=300)
    assert add.returncode == 0, add.stderr
    listed = subprocess.run([*cmd, "list", "--json"], env=env, capture_output=True, text=True, timeout=300)
    assert [e["title"] for e in json.loads(listed.stdout)] == ["hek293-passage-trypsin"]
    bad = subprocess.run([*cmd, "remove", "ffff"], env=env, capture_output=True, text=True, timeout=300)
    assert bad.returncode != 0 and "Traceback" not in bad.stderr
    assert bad.stderr.strip().splitlines() == ["error: no knowledge-base entry 'ffff' (see `protoact kb list`)"]
