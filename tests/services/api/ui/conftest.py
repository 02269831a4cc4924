"""Fixtures for the reviewer pages: the stack's app served on a loopback port for the browser tests."""

from __future__ import annotations

import pytest
from ui_helpers import LiveServer


@pytest.fixture(scope="session")
def live_server(sqlite_stack):
    server = LiveServer(sqlite_stack.app).start()
    yield server
    server.stop()
