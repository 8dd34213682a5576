"""Simulators: the ideal hybrid model and MuJoCo with contacts."""

from walker_mj.sim.records import RunResult, StepRecord

__all__ = ["RunResult", "StepRecord"]
