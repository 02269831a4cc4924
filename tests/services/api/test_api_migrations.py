"""Alembic migrations upgrade and downgrade on SQLite and PostgreSQL, and agree with the models
(autogenerate's compare finds no difference)."""

from __future__ import annotations

import pytest
from alembic import command
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from protoact.store.models import metadata
from sqlalchemy import create_engine, inspect


@pytest.fixture(params=["sqlite", "postgresql"])
def empty_db_url(request, tmp_path):
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'migrate.db'}"
    pg = request.getfixturevalue("postgres")
    return pg.create_database("protoact_migrations")


def test_upgrade_compare_downgrade(empty_db_url):
    from service_servers import alembic_config

    cfg = alembic_config(empty_db_url)
    command.upgrade(cfg, "head")
    engine = create_engine(empty_db_url)
    try:
        with engine.connect() as conn:
            diff = compare_metadata(MigrationContext.configure(conn, opts={"compare_type": True}), metadata)
            assert diff == [], f"models and migrations disagree: {diff}"
            assert set(metadata.tables) <= set(inspect(conn).get_table_names())
        command.downgrade(cfg, "base")
        with engine.connect() as conn:
            assert set(inspect(conn).get_table_names()) <= {"alembic_version"}
        command.upgrade(cfg, "head")  # and back up again
    finally:
        engine.dispose()
