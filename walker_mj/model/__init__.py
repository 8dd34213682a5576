"""Analytic model of the planar three-link biped in the seed's coordinates."""

from walker_mj.model.three_link import RELABEL, ThreeLinkModel

__all__ = ["RELABEL", "ThreeLinkModel"]
