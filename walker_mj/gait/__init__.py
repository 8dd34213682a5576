"""Gait design: Bezier virtual constraints, zero dynamics, optimizer, gait files."""

from walker_mj.gait.virtual_constraints import (
    SEED_F0_DEG,
    SEED_F_PUBLISHED,
    VirtualConstraints,
    from_seed_f,
    impact_invariant_alpha,
)

__all__ = ["SEED_F0_DEG", "SEED_F_PUBLISHED", "VirtualConstraints", "from_seed_f", "impact_invariant_alpha"]
