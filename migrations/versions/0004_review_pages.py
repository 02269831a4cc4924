"""reviewer pages: provenance per revision (Y1 items, trace, sentences), approvals, web sessions, sim episode videos

Revision ID: 0004
Revises: 0003
Create Date: 2027-01-10
"""

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = '0004'
down_revision: str | None = '0003'
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table('revisions', schema=None) as batch_op:
        batch_op.add_column(sa.Column('y1_items', sa.JSON(), nullable=True))
        batch_op.add_column(sa.Column('trace', sa.JSON(), nullable=True))
        batch_op.add_column(sa.Column('sentences', sa.JSON(), nullable=True))
    with op.batch_alter_table('sim_evaluations', schema=None) as batch_op:
        batch_op.add_column(sa.Column('videos', sa.JSON(), nullable=True))
    op.create_table('approvals',
    sa.Column('parse_id', sa.Uuid(), nullable=False),
    sa.Column('revision_id', sa.Uuid(), nullable=False),
    sa.Column('revision_number', sa.Integer(), nullable=False),
    sa.Column('approved_by', sa.String(length=200), nullable=False),
    sa.Column('approved_by_key_id', sa.Uuid(), nullable=True),
    sa.Column('approved_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('id', sa.Uuid(), nullable=False),
    sa.ForeignKeyConstraint(['parse_id'], ['parses.id'], name=op.f('fk_approvals_parse_id_parses'), ondelete='CASCADE'),
    sa.ForeignKeyConstraint(['revision_id'], ['revisions.id'], name=op.f('fk_approvals_revision_id_revisions'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_approvals')),
    sa.UniqueConstraint('revision_id', name=op.f('uq_approvals_revision_id'))
    )
    with op.batch_alter_table('approvals', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_approvals_parse_id'), ['parse_id'], unique=False)
    op.create_table('reviewer_sessions',
    sa.Column('token_hash', sa.String(length=64), nullable=False),
    sa.Column('api_key_id', sa.Uuid(), nullable=False),
    sa.Column('csrf_token', sa.String(length=64), nullable=False),
    sa.Column('created_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('expires_at', sa.DateTime(timezone=True), nullable=False),
    sa.Column('ended_at', sa.DateTime(timezone=True), nullable=True),
    sa.Column('id', sa.Uuid(), nullable=False),
    sa.ForeignKeyConstraint(['api_key_id'], ['api_keys.id'], name=op.f('fk_reviewer_sessions_api_key_id_api_keys'), ondelete='CASCADE'),
    sa.PrimaryKeyConstraint('id', name=op.f('pk_reviewer_sessions')),
    sa.UniqueConstraint('token_hash', name=op.f('uq_reviewer_sessions_token_hash'))
    )
    with op.batch_alter_table('reviewer_sessions', schema=None) as batch_op:
        batch_op.create_index(batch_op.f('ix_reviewer_sessions_api_key_id'), ['api_key_id'], unique=False)


def downgrade() -> None:
    with op.batch_alter_table('reviewer_sessions', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_reviewer_sessions_api_key_id'))
    op.drop_table('reviewer_sessions')
    with op.batch_alter_table('approvals', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_approvals_parse_id'))
    op.drop_table('approvals')
    with op.batch_alter_table('sim_evaluations', schema=None) as batch_op:
        batch_op.drop_column('videos')
    with op.batch_alter_table('revisions', schema=None) as batch_op:
        batch_op.drop_column('sentences')
        batch_op.drop_column('trace')
        batch_op.drop_column('y1_items')
