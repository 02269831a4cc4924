"""The Celery application: Redis broker and result backend, JSON only, late acks."""

from __future__ import annotations

from celery import Celery
from protoact.store import tasknames, values

from protoact_worker.settings import get_settings


def make_app() -> Celery:
    s = get_settings()
    s.require_secrets("the worker")
    values.configure(s)
    # No result backend unless one is configured: the SQL row is every task's result.
    app = Celery("protoact_worker", broker=s.broker_url, backend=s.result_backend)
    app.conf.update(
        task_serializer="json",
        result_serializer="json",
        accept_content=["json"],
        result_accept_content=["json"],
        event_serializer="json",
        task_acks_late=True,
        task_reject_on_worker_lost=True,
        task_acks_on_failure_or_timeout=True,
        worker_prefetch_multiplier=s.worker_prefetch_multiplier,
        worker_concurrency=s.worker_concurrency,
        task_ignore_result=True,  # the SQL row is the result; nothing reads Celery results
        result_expires=3600,
        task_default_queue=tasknames.QUEUE,
        task_routes={tasknames.SWEEP: {"queue": tasknames.MAINTENANCE_QUEUE}},
        broker_transport_options={"visibility_timeout": s.broker_visibility_timeout_s,
                                  "socket_connect_timeout": s.broker_connect_timeout_s,
                                  "socket_timeout": max(2.0, s.broker_connect_timeout_s * 2)},
        broker_connection_timeout=s.broker_connect_timeout_s,
        broker_connection_retry_on_startup=True,
        broker_connection_max_retries=None,  # a worker outlives a Redis restart
        task_publish_retry=False,
        worker_hijack_root_logger=False,
        timezone="UTC",
        beat_schedule={"sweep": {"task": tasknames.SWEEP, "schedule": s.sweep_interval_s}},
        include=["protoact_worker.parses.tasks", "protoact_worker.revisions.tasks",
                 "protoact_worker.callbacks.tasks", "protoact_worker.sim.tasks",
                 "protoact_worker.maintenance.tasks"],
    )
    return app


app = make_app()
