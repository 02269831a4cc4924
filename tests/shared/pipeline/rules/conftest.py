from __future__ import annotations

from pathlib import Path

import pytest
from protoact.config import get_settings


def biop2e_dirs(split: str) -> list[Path]:
    root = get_settings().data_root / "biop2e" / split
    return sorted(p for p in root.iterdir() if p.is_dir()) if root.is_dir() else []


@pytest.fixture(scope="session")
def backend():
    from protoact.pipeline.rules import RulesBackend

    return RulesBackend()


def require_data() -> None:
    if not biop2e_dirs("dev"):
        pytest.skip(f"BioP2E data not found under {get_settings().data_root}/biop2e (set PROTOACT_DATA_ROOT)")
