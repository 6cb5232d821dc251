"""The simulated robot: a whole sheet on a table with Coulomb friction, gripped at one end and moved
quasi-statically through any trajectory of the project's format (docs/design.md section 7)."""

from paperfold.referee.planar.sheet import SheetSpec, grip_constraints, gripper_wrench, width_profile
from paperfold.referee.planar.simulator import ExecutionError, SheetSimulator, SnapEvent, StepRecord, liftoff_length

__all__ = [
    "ExecutionError",
    "SheetSimulator",
    "SheetSpec",
    "SnapEvent",
    "StepRecord",
    "grip_constraints",
    "gripper_wrench",
    "liftoff_length",
    "width_profile",
]
