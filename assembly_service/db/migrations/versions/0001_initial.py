"""initial: assemblies, meshes, assembly_meshes, plans

Revision ID: 0001
Revises:
Create Date: 2026-12-12
"""
import sqlalchemy as sa
from alembic import op

revision = "0001"
down_revision = None
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "meshes",
        sa.Column("sha256", sa.String(64), primary_key=True),
        sa.Column("size_bytes", sa.BigInteger(), nullable=False),
        sa.Column("triangles", sa.Integer(), nullable=False),
    )
    op.create_table(
        "assemblies",
        sa.Column("id", sa.String(36), primary_key=True),
        sa.Column("content_sha256", sa.String(64), nullable=False),
        sa.Column("name", sa.String(128), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("package", sa.JSON(), nullable=False),
        sa.Column("liaison", sa.JSON(), nullable=True),
        sa.Column("precedence", sa.JSON(), nullable=True),
        sa.Column("precedence_problem", sa.JSON(), nullable=True),
    )
    op.create_index("ix_assemblies_content_sha256", "assemblies", ["content_sha256"], unique=True)
    op.create_index("ix_assemblies_created_at", "assemblies", ["created_at"])
    op.create_table(
        "assembly_meshes",
        sa.Column("id", sa.Integer(), primary_key=True, autoincrement=True),
        sa.Column("assembly_id", sa.String(36), sa.ForeignKey("assemblies.id", ondelete="CASCADE"), nullable=False),
        sa.Column("part", sa.String(128), nullable=False),
        sa.Column("mesh_sha256", sa.String(64), sa.ForeignKey("meshes.sha256", ondelete="RESTRICT"), nullable=False),
        sa.UniqueConstraint("assembly_id", "part"),
    )
    op.create_index("ix_assembly_meshes_assembly_id", "assembly_meshes", ["assembly_id"])
    op.create_index("ix_assembly_meshes_mesh_sha256", "assembly_meshes", ["mesh_sha256"])
    op.create_table(
        "plans",
        sa.Column("id", sa.String(36), primary_key=True),
        sa.Column("assembly_id", sa.String(36), sa.ForeignKey("assemblies.id", ondelete="CASCADE"), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("request", sa.JSON(), nullable=False),
        sa.Column("plan", sa.JSON(), nullable=False),
    )
    op.create_index("ix_plans_assembly_id", "plans", ["assembly_id"])


def downgrade() -> None:
    op.drop_table("plans")
    op.drop_table("assembly_meshes")
    op.drop_table("assemblies")
    op.drop_table("meshes")
