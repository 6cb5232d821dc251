"""The model's default values: the table's friction the paper measured, the gripper jaw's depth and the
suspended-length penalty thresholds (docs/design.md section 1).

Each is the default of a config setting (:mod:`paperfold.config`, where its source is stated) and of the library's
callers that pass no config. The units and the scaling law they are measured in are :mod:`paperfold.units`.
"""

__all__ = ["JAW_DEPTH_M", "MU_K", "MU_S", "PENALTY_LS_BAR", "PENALTY_LS_BAR_DIAGONAL"]

#: the table's static friction coefficient the paper measured (Sec. VI) [-]: the default of every friction setting
MU_S = 0.12
#: the table's kinetic friction coefficient [-] (the paper gives one coefficient; kinetic = static by default)
MU_K = 0.12
#: the gripper jaw's depth beyond the grip [m]: the default of ``robot.jaw.depth_m`` (paperfold.config.JawConfig,
#: where its source is stated), for the simulated robot's callers that pass no config
JAW_DEPTH_M = 0.02
#: the ``l_s`` penalty threshold of Sec. IV-C [-]: below it the suspended part is too short to fold reliably
PENALTY_LS_BAR = 0.958
#: the same threshold for the square folded along its diagonal (origami, the released code's value) [-]
PENALTY_LS_BAR_DIAGONAL = 1.137
