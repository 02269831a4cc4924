"""What a CLI process imports: only what the chosen command, backend and options need.

Each check runs in a fresh interpreter (a subprocess), because this test process itself may have
imported anything. Speed is measured by benchmarks/bench_parse_speed.py, not asserted here.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
PROTOCOL = REPO / "examples" / "hek293-passage-trypsin" / "original_protocol.txt"

# Never needed by a rules parse, with or without retrieval from the bundled examples or --kb folders.
NEVER = ("torch", "transformers", "sentence_transformers", "chromadb", "sqlalchemy", "fastapi", "celery",
         "langchain_core", "langchain_openai", "openai", "matplotlib", "scipy", "sklearn", "onnxruntime")
# Needed only for retrieval (the MiniLM encoder).
RETRIEVAL = ("numpy", "tokenizers")

PROBE = """
import json, sys
argv = json.loads(sys.argv[1])
sys.argv = ["protoact", *argv]
from protoact.cli.main import app
code = 0
if argv:
    try:
        app()
    except SystemExit as exc:
        code = exc.code or 0
print(json.dumps({"code": code, "modules": sorted({m.split(".")[0] for m in sys.modules})}), file=sys.stderr)
"""


def _modules_after(tmp_path: Path, *argv: str) -> set[str]:
    env = {**os.environ, "PROTOACT_KB_DIR": str(tmp_path / "kb")}  # no persistent knowledge base
    proc = subprocess.run([sys.executable, "-c", PROBE, json.dumps([str(a) for a in argv])], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=600)
    report = json.loads(proc.stderr.strip().splitlines()[-1])
    assert report["code"] == 0, proc.stderr[-2000:]
    return set(report["modules"])


def test_importing_the_cli_imports_no_backend_or_service_library(tmp_path: Path) -> None:
    loaded = _modules_after(tmp_path)
    assert loaded.isdisjoint(NEVER + RETRIEVAL), sorted(loaded & set(NEVER + RETRIEVAL))
    assert "typer" in loaded


def test_help_imports_nothing_heavy(tmp_path: Path) -> None:
    loaded = _modules_after(tmp_path, "--help")
    assert loaded.isdisjoint(NEVER + RETRIEVAL), sorted(loaded & set(NEVER + RETRIEVAL))


def test_rules_parse_without_retrieval_imports_no_model(tmp_path: Path) -> None:
    loaded = _modules_after(tmp_path, "parse", PROTOCOL, "--no-rag", "--format", "json", "--out", tmp_path / "p.json")
    assert loaded.isdisjoint(NEVER + RETRIEVAL), sorted(loaded & set(NEVER + RETRIEVAL))
    assert json.loads((tmp_path / "p.json").read_text(encoding="utf-8"))["stages"]


@pytest.mark.parametrize("kb", [None, REPO / "examples" / "hela-seeding-96-well"], ids=["bundled-examples", "kb-folder"])
def test_rules_parse_with_retrieval_uses_the_numpy_encoder_only(tmp_path: Path, kb: Path | None) -> None:
    argv = ["parse", PROTOCOL, "--format", "json", "--out", tmp_path / "p.json"] + (["--kb", kb] if kb else [])
    first = _modules_after(tmp_path, *argv)  # builds the example index (chunking needs the splitter)
    assert first.isdisjoint(set(NEVER) - {"langchain_core"}), sorted(first & set(NEVER))
    assert list((tmp_path / "kb-cache").glob("index-*.npz"))
    loaded = _modules_after(tmp_path, *argv)  # the index is cached now: no splitter either
    assert loaded.isdisjoint((*NEVER, "langchain_text_splitters")), sorted(loaded & set(NEVER))
    assert set(RETRIEVAL) <= loaded  # it did retrieve
    assert json.loads((tmp_path / "p.json").read_text(encoding="utf-8"))["stages"]
