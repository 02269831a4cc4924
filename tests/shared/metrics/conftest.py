"""Fixtures of the metrics tests: the team's read-only data folder (``PROTOACT_DATA_ROOT``)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from protoact.config import get_settings


def _data_root() -> Path:
    return Path(get_settings().data_root)


@pytest.fixture(scope="session")
def calibration_dir() -> Path:
    path = _data_root() / "calibration" / "osteoclast"
    if not (path / "expected_metrics.json").is_file():
        pytest.skip(f"calibration data absent: {path}/expected_metrics.json (set PROTOACT_DATA_ROOT)")
    return path


@pytest.fixture(scope="session")
def biop2e_programs() -> dict[str, dict]:
    root = _data_root() / "biop2e"
    files = sorted(root.glob("*/*/action_function_annotation.json"))
    if not files:
        pytest.skip(
            f"BioP2E data absent: no {root}/*/*/action_function_annotation.json (set PROTOACT_DATA_ROOT)"
        )
    return {
        f"{f.parent.parent.name}/{f.parent.name}": json.loads(f.read_text(encoding="utf-8")) for f in files
    }
