from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def backend():
    from protoact.pipeline.rules import RulesBackend

    return RulesBackend()
