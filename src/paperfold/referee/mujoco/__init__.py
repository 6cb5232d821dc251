"""The 3D referee: the same trajectories executed on a MuJoCo flex shell sheet (docs/referee3d.md)."""

from paperfold.referee.mujoco.engine import STRIP_WIDTH_M, MujocoExecution, MujocoSettings, MujocoSheet, execute_mujoco
from paperfold.referee.mujoco.model import (RIBBON_BENDING_FACTOR, MeshSpec, SheetMesh, modulus_from_lgb, ribbon_mesh,
                                       ribbon_width, sheet_spec, strip_mesh)

__all__ = ["RIBBON_BENDING_FACTOR", "STRIP_WIDTH_M", "MeshSpec", "MujocoExecution", "MujocoSettings", "MujocoSheet",
           "SheetMesh", "execute_mujoco", "modulus_from_lgb", "ribbon_mesh", "ribbon_width", "sheet_spec",
           "strip_mesh"]
