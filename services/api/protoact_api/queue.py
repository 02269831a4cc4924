"""The API's Celery *client*: it only sends tasks by name (the worker package is never imported).
Sending gives up fast when the broker is down (the outbox keeps the task, the sweep relays it)."""

from __future__ import annotations

from typing import Any

from celery import Celery
from protoact.store import tasknames
from protoact.store.outbox import Dispatcher, OutgoingTask


def broker_options(visibility_timeout_s: float, connect_timeout_s: float) -> dict[str, Any]:
    """Celery/kombu settings shared by every process that sends tasks."""
    return {"broker_transport_options": {"visibility_timeout": visibility_timeout_s,
                                         "socket_connect_timeout": connect_timeout_s,
                                         "socket_timeout": max(2.0, connect_timeout_s * 2)},
            "broker_connection_timeout": connect_timeout_s,
            "task_publish_retry": False}


class TaskQueue:
    def __init__(self, broker_url: str, visibility_timeout_s: float, connect_timeout_s: float = 1.0,
                 unavailable_backoff_s: float = 5.0):
        # No result backend: nothing reads Celery results (the SQL row is the result), and a Redis
        # result backend would retry its reconnection for ~20 s inside every send while Redis is down.
        self.app = Celery("protoact_api", broker=broker_url)
        self.app.conf.update(task_serializer="json", accept_content=["json"], result_serializer="json",
                             task_default_queue=tasknames.QUEUE, task_ignore_result=True,
                             **broker_options(visibility_timeout_s, connect_timeout_s))
        self.dispatch = Dispatcher(self._send, backoff_s=unavailable_backoff_s)

    def _send(self, task: OutgoingTask) -> None:
        self.app.send_task(task.name, kwargs=task.kwargs, queue=tasknames.QUEUE, retry=False, **task.options)

    def ping(self, timeout: float = 2.0) -> None:
        with self.app.connection_for_write() as conn:
            conn.ensure_connection(max_retries=1, timeout=timeout)
            client = getattr(conn.default_channel, "client", None)
            if client is not None and hasattr(client, "ping"):
                client.ping()

    def close(self) -> Any:
        return self.app.close()
