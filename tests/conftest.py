"""Project-wide fixtures: where the team's data folder is, and skipping cleanly without it."""

from __future__ import annotations

from pathlib import Path

import pytest
from protoact.config import get_settings


@pytest.fixture(scope="session")
def data_root() -> Path:
    root = get_settings().data_root
    if not (root / "biop2e").is_dir():
        pytest.skip(f"team data folder not found at {root} (set PROTOACT_DATA_ROOT)")
    return root


@pytest.fixture(scope="session")
def biop2e_dirs(data_root: Path) -> list[Path]:
    return sorted(p for split in ("kb", "dev") for p in (data_root / "biop2e" / split).iterdir() if p.is_dir())
