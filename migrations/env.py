"""Alembic environment: target metadata is the store's; the URL is the settings' unless overridden."""

from __future__ import annotations

from alembic import context
from protoact.store.db import make_engine
from protoact.store.models import metadata
from protoact.store.settings import StoreSettings

config = context.config


def _url() -> str:
    return (config.attributes.get("url") or context.get_x_argument(as_dictionary=True).get("url")
            or StoreSettings().database_url)


def _common() -> dict:
    return {"target_metadata": metadata, "compare_type": True, "render_as_batch": True}


def run_migrations_offline() -> None:
    context.configure(url=_url(), literal_binds=True, **_common())
    with context.begin_transaction():
        context.run_migrations()


def run_migrations_online() -> None:
    connection = config.attributes.get("connection")
    if connection is not None:
        context.configure(connection=connection, **_common())
        with context.begin_transaction():
            context.run_migrations()
        return
    engine = make_engine(_url())
    with engine.connect() as conn:
        context.configure(connection=conn, **_common())
        with context.begin_transaction():
            context.run_migrations()
    engine.dispose()


if context.is_offline_mode():
    run_migrations_offline()
else:
    run_migrations_online()
