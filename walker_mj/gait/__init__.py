"""Gait design: Bezier virtual constraints, zero dynamics, optimizer, gait files."""

from walker_mj.gait.virtual_constraints import SEED_F_PUBLISHED, VirtualConstraints

__all__ = ["SEED_F_PUBLISHED", "VirtualConstraints"]
