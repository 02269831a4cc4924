"""tenancy: tenants own keys, integrations, protocols, parses, batches, evaluations, sim evaluations;
integration secret rotation

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-16
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0002"
down_revision: str | None = "0001"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

DEFAULT_TENANT_ID = "00000000-0000-4000-8000-000000000001"
OWNED = ("api_keys", "integrations", "protocols", "batches", "parses", "evaluations", "sim_evaluations")


def upgrade() -> None:
    tenants = op.create_table(
        "tenants",
        sa.Column("name", sa.String(length=200), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("id", sa.Uuid(), nullable=False),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_tenants")),
        sa.UniqueConstraint("name", name=op.f("uq_tenants_name")),
    )
    # Everything written before tenancy belongs to the default tenant.
    import uuid
    from datetime import UTC, datetime

    op.bulk_insert(tenants, [{"id": uuid.UUID(DEFAULT_TENANT_ID), "name": "default", "created_at": datetime.now(UTC)}])
    for table in OWNED:
        with op.batch_alter_table(table) as batch:
            batch.add_column(sa.Column("tenant_id", sa.Uuid(), nullable=True))
        op.execute(sa.text(f"UPDATE {table} SET tenant_id = :t").bindparams(
            sa.bindparam("t", uuid.UUID(DEFAULT_TENANT_ID), type_=sa.Uuid())))
        with op.batch_alter_table(table) as batch:
            batch.alter_column("tenant_id", existing_type=sa.Uuid(), nullable=False)
            batch.create_foreign_key(op.f(f"fk_{table}_tenant_id_tenants"), "tenants", ["tenant_id"], ["id"],
                                     ondelete="CASCADE")
            batch.create_index(op.f(f"ix_{table}_tenant_id"), ["tenant_id"], unique=False)
    with op.batch_alter_table("protocols") as batch:
        batch.drop_constraint("uq_protocols_external_id_text_sha256", type_="unique")
        batch.create_unique_constraint(op.f("uq_protocols_tenant_id_external_id_text_sha256"),
                                       ["tenant_id", "external_id", "text_sha256"])
    with op.batch_alter_table("integrations") as batch:
        batch.drop_constraint("uq_integrations_name", type_="unique")
        batch.create_unique_constraint(op.f("uq_integrations_tenant_id_name"), ["tenant_id", "name"])
        batch.add_column(sa.Column("previous_secret", sa.String(length=200), nullable=True))
        batch.add_column(sa.Column("previous_expires_at", sa.DateTime(timezone=True), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("integrations") as batch:
        batch.drop_column("previous_expires_at")
        batch.drop_column("previous_secret")
        batch.drop_constraint("uq_integrations_tenant_id_name", type_="unique")
        batch.create_unique_constraint("uq_integrations_name", ["name"])
    with op.batch_alter_table("protocols") as batch:
        batch.drop_constraint("uq_protocols_tenant_id_external_id_text_sha256", type_="unique")
        batch.create_unique_constraint("uq_protocols_external_id_text_sha256", ["external_id", "text_sha256"])
    for table in reversed(OWNED):
        with op.batch_alter_table(table) as batch:
            batch.drop_index(f"ix_{table}_tenant_id")
            batch.drop_constraint(f"fk_{table}_tenant_id_tenants", type_="foreignkey")
            batch.drop_column("tenant_id")
    op.drop_table("tenants")
