"""The API's Celery *client*: it only sends tasks by name (the worker package is never imported)."""

from __future__ import annotations

from typing import Any

from celery import Celery
from protoact.store import tasknames
from protoact.store.outbox import OutgoingTask


class TaskQueue:
    def __init__(self, broker_url: str, result_backend: str, visibility_timeout_s: float):
        self.app = Celery("protoact_api", broker=broker_url, backend=result_backend)
        self.app.conf.update(task_serializer="json", accept_content=["json"], result_serializer="json",
                             task_default_queue=tasknames.QUEUE, task_ignore_result=True,
                             broker_transport_options={"visibility_timeout": visibility_timeout_s},
                             task_publish_retry_policy={"max_retries": 2, "interval_start": 0,
                                                        "interval_step": 0.5, "interval_max": 1})

    def dispatch(self, task: OutgoingTask) -> None:
        self.app.send_task(task.name, kwargs=task.kwargs, queue=tasknames.QUEUE, **task.options)

    def ping(self, timeout: float = 2.0) -> None:
        with self.app.connection_for_write() as conn:
            conn.ensure_connection(max_retries=1, timeout=timeout)
            client = getattr(conn.default_channel, "client", None)
            if client is not None and hasattr(client, "ping"):
                client.ping()

    def close(self) -> Any:
        return self.app.close()
