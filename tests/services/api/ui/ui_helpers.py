"""Helpers of the reviewer-page tests: the app served by uvicorn for a real browser, and signing in
through the form as a browser would."""

from __future__ import annotations

import re
import threading
import time
from typing import Any


class LiveServer:
    """The stack's app served by uvicorn on a free loopback port (a thread), for a real browser."""

    def __init__(self, app: Any):
        import uvicorn
        from service_servers import free_port

        self.port = free_port()
        # lifespan off: the stack's TestClient already ran it, and its shutdown would close the database.
        # Pure-Python loop and HTTP parser: this server runs in a thread of the test process beside
        # Playwright's greenlet loop and the TestClient's portal, and a CI run died of a segmentation
        # fault there with uvloop/httptools (the C defaults of uvicorn[standard]) in that thread.
        config = uvicorn.Config(app, host="127.0.0.1", port=self.port, lifespan="off", log_level="warning",
                                access_log=False, loop="asyncio", http="h11", ws="none")
        self.server = uvicorn.Server(config)
        self.thread = threading.Thread(target=self.server.run, daemon=True)

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def start(self) -> LiveServer:
        self.thread.start()
        deadline = time.monotonic() + 30
        while not self.server.started:
            if time.monotonic() > deadline or not self.thread.is_alive():
                raise RuntimeError("uvicorn did not start")
            time.sleep(0.05)
        return self

    def stop(self) -> None:
        self.server.should_exit = True
        self.thread.join(10)


def sign_in(client: Any, key: str) -> Any:
    """Sign in through the form, as a browser would (the login CSRF cookie, then the post)."""
    page = client.get("/ui/login")
    assert page.status_code == 200, page.text
    token = re.search(r'name="csrf_token" value="([^"]+)"', page.text).group(1)
    return client.post("/ui/login", data={"api_key": key, "csrf_token": token, "next": "/ui/parses"},
                       follow_redirects=False)


def csrf_of(html: str) -> str:
    return re.search(r'name="csrf_token" value="([^"]+)"', html).group(1)
