"""The experiment configuration: one typed model of ``config.yaml``, its defaults, and its errors.

Every setting is declared here once, with its default, its unit and its bounds. The command line and the
Snakefile both load a config through :func:`load_config`; the JSON schema the Snakefile validates against
(``workflow/schemas/config.schema.yaml``) is generated from this model (``python -m paperfold.config
--write-schema``; a test keeps the file equal to the model). A bad config gets one :class:`ConfigError` that
names each wrong key, the value seen and what is allowed.

A new section is one small class (deriving from :class:`Section`) and one field of :class:`Config`.
"""

from __future__ import annotations

import argparse
import difflib
import re
import sys
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from paperfold.defaults import MU_K, MU_S, PENALTY_LS_BAR, PENALTY_LS_BAR_DIAGONAL
from paperfold.units import Paper

__all__ = [
    "Config",
    "ConfigError",
    "EXPERIMENT_METHODS",
    "ExperimentsConfig",
    "OnlineCameraConfig",
    "OnlineConfig",
    "OnlineMPCConfig",
    "OnlinePerceptionConfig",
    "OnlineRenderConfig",
    "PAPER_HIDDEN",
    "PaperConfig",
    "PlanningConfig",
    "SamplingConfig",
    "SimulationConfig",
    "TrainingConfig",
    "default_config",
    "paper",
    "paper_from_entry",
    "load_config",
    "MAX_YAML_VALUES",
    "read_yaml",
    "schema",
    "SCHEMA_PATH",
    "validate_section",
]

#: the paper's network: 4 hidden layers of 392 ReLU units (Sec. IV-B)
PAPER_HIDDEN = (392, 392, 392, 392)
#: a scenario is named {paper}_{crease}: crease ``half`` or C in metres
SCENARIO_PATTERN = r"^[A-Za-z0-9]+_(half|[0-9]*\.?[0-9]+)$"
#: the bounds of the config's sizes, so that what they size fits in 24 GiB of memory (most far below; docs/cli.md,
#: "Exit statuses, bounds and JSON"): DER edges of a rod, points of a curve or a plan, the finest spacing of a grid
#: or a family of samples [L_gb], and the other counts (epochs, batches)
MAX_EDGES = 100_000
MAX_POINTS = 100_000
MIN_SPACING_BAR = 1e-3
MAX_COUNT = 10_000_000
#: where the generated schema lives, relative to the repository root
SCHEMA_PATH = Path("workflow/schemas/config.schema.yaml")


class ConfigError(ValueError):
    """A config that does not fit the model; the message names every wrong key."""


#: the most values (mappings, lists and scalars, with every YAML alias expanded) a config or camera file may hold:
#: far more than config.yaml's few hundred, far less than an alias bomb's millions
MAX_YAML_VALUES = 100_000


def read_yaml(path: str | Path, what: str = "config file", error: type[Exception] = ConfigError) -> Any:
    """The YAML of a file, read as ``yaml.safe_load`` reads it; ``error`` (a message naming the file) for a file
    that cannot be read, is not UTF-8 text or YAML, or holds more than :data:`MAX_YAML_VALUES` values once its
    aliases are expanded (an alias bomb: a few hundred bytes that expand to gigabytes)."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as e:
        raise error(f"{p}: cannot read the {what} ({e.strerror or type(e).__name__})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(f"{p}: not UTF-8 text (byte 0x{raw[e.start]:02x} at position {e.start}); a {what} is "
                    "UTF-8 YAML") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise error(f"{p}: not valid YAML ({_cut(str(e))})") from None
    todo, seen = [data], 0
    while todo:  # every value, a shared (aliased) one each time it is reached
        v = todo.pop()
        seen += 1
        if seen > MAX_YAML_VALUES:
            raise error(f"{p}: more than {MAX_YAML_VALUES} values once its YAML aliases are expanded (a {what} "
                        "holds a few hundred; is it an alias bomb?)")
        if isinstance(v, dict):
            todo.extend(v.keys())
            todo.extend(v.values())
        elif isinstance(v, list):
            todo.extend(v)
    return data


def _cut(text: str, limit: int = 300) -> str:
    """``text``, at most ``limit`` characters."""
    return text if len(text) <= limit else text[:limit] + " ..."


class Section(BaseModel):
    """A config section: unknown keys are errors (a typo must not pass silently), values are frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True)



class PaperConfig(Section):
    """A sheet of the experiments (``papers:``)."""

    length: float = Field(gt=0, description="length along the fold direction [m]")
    width: float = Field(gt=0, description="width [m]")
    lgb: float = Field(gt=0, description="gravito-bending length L_gb [m] (paperfold measure-lgb)")
    penalty_ls_bar: float = Field(PENALTY_LS_BAR, ge=0, description="l_s/L_gb below which cells are penalised [-]")
    start_m: tuple[float, float] | None = Field(None, description="this paper's own start (x, z) [m]")
    thickness: float | None = Field(None, gt=0, description="[m] the sheet's thickness (the sheet planner's bending "
                                                            "limit r_min = thickness / (2 yield strain))")
    r_min_m: float | None = Field(None, gt=0, description="[m] the sheet planner's smallest bending radius "
                                                          "(null: from thickness and planning.sheet.yield_strain)")


class RodConfig(Section):
    n_edges: int = Field(100, ge=10, le=MAX_EDGES, description="DER edges of a rod")


class CalibrationConfig(Section):
    """The hanging-test curve eps(lbar) (results/calibration/lgb_curve.parquet)."""

    n_edges: int = Field(400, ge=50, le=MAX_EDGES)
    lbar_min: float = Field(0.1, gt=0)
    lbar_max: float = Field(10.0, gt=0, le=12)
    n_points: int = Field(100, ge=2, le=MAX_POINTS)

    @model_validator(mode="after")
    def _range(self):
        if self.lbar_min >= self.lbar_max:
            raise ValueError(f"lbar_min ({self.lbar_min}) must be below lbar_max ({self.lbar_max})")
        return self


class SimulationConfig(Section):
    """The paper the force-manifold simulation stands for."""

    lgb: float = Field(0.0365, gt=0, description="L_gb of the dimensional columns [m]")
    thickness: float = Field(1.0e-4, gt=0, description="[m]; sets k_s / (rho g A L_gb) = 24 (L_gb / h)^2")
    density: float = Field(800.0, gt=0, description="[kg/m^3]")
    width: float = Field(0.21, gt=0, description="[m]")


class SamplingConfig(Section):
    """Force-manifold samples: one family per l_s of ls_min:ls_step:ls_max, in nondimensional units."""

    ls_min: float = Field(0.3, gt=0)
    ls_max: float = Field(6.84, gt=0, le=6.84)
    ls_step: float = Field(0.05, ge=MIN_SPACING_BAR)
    step: float = Field(0.06, ge=MIN_SPACING_BAR, le=0.5, description="spacing of samples along a family [L_gb]")
    dl: float = Field(0.0125, ge=1e-4, le=0.1, description="DER edge length [L_gb]")
    min_edges: int = Field(80, ge=8, le=MAX_EDGES)
    n_shards: int = Field(8, ge=1, le=1000)

    @model_validator(mode="after")
    def _range(self):
        if self.ls_min > self.ls_max:
            raise ValueError(f"ls_min ({self.ls_min}) must not exceed ls_max ({self.ls_max})")
        return self


class EvaluationConfig(Section):
    holdout_every: int = Field(4, ge=1, description="every n-th mid-grid l_s family is held out")


class TrainingConfig(Section):
    """The training of the neural force manifold (paperfold.nfm.train; the network of paper Sec. IV-B)."""

    seed: int = 0
    hidden: tuple[Annotated[int, Field(ge=1, le=4096)], ...] = Field((192, 192, 192), min_length=1, max_length=16, description="hidden layer widths")
    activation: Literal["relu", "silu", "tanh", "gelu"] = "silu"
    features: Literal["cartesian", "polar"] = Field(
        "cartesian", description="inputs: x_bar, z_bar (cartesian), and r_bar, theta about the origin (polar)")
    val_fraction: float = Field(0.2, gt=0, lt=1)
    batch_start: int = Field(256, ge=1, le=MAX_COUNT, description="the split phase's first mini-batch (doubles up to batch_max)")
    batch_max: int = Field(2048, ge=1, le=MAX_COUNT)
    lr_adam: float = Field(3e-3, gt=0, description="Adam's peak rate (one-cycle schedule)")
    epochs: int = Field(250, ge=1, le=MAX_COUNT, description="Adam epochs on the split (train on 80 %, validate on 20 %)")
    patience: int = Field(250, ge=1, le=MAX_COUNT, description="epochs without a 1 % better validation error end the split phase")
    final_epochs: int = Field(50, ge=0, le=MAX_COUNT, description="the phase on the whole dataset: Adam epochs or L-BFGS iterations")
    final_optimizer: Literal["adam", "lbfgs"] = Field(
        "adam", description="adam: batch_max, rate final_lr cosine-annealed; lbfgs: full-batch, pseudo-Huber loss")
    final_lr: float = Field(3e-4, gt=0, description="the Adam full phase's first rate")
    final_float64: bool = Field(True, description="the L-BFGS phase in float64")
    lbfgs_history: int = Field(50, ge=1, le=1000, description="L-BFGS memory (pairs of steps)")
    huber_delta: float = Field(0.1, gt=0, description="L-BFGS loss: pseudo-Huber scale, in tolerance units")
    threads: int = Field(1, ge=1, le=1024, description="torch threads (the weights depend on the count)")
    tolerance: tuple[float, float, float, float] = Field(
        (0.0015, 0.001, 0.005, 0.006), description="accuracy targets of psi [rad], alpha [rad], ls_bar, "
                                                    "fn_log = log(1 + fn_bar) (a relative error of 1 + F_n)")

    @model_validator(mode="after")
    def _checks(self):
        if any(h < 1 for h in self.hidden):
            raise ValueError(f"hidden layer sizes must be >= 1, got {list(self.hidden)}")
        if any(t <= 0 for t in self.tolerance):
            raise ValueError(f"tolerances must be > 0, got {list(self.tolerance)}")
        return self

    @classmethod
    def from_dict(cls, d: dict | None) -> TrainingConfig:
        return validate_section(cls, dict(d or {}), "training")


class HeightPenaltyConfig(Section):
    """Soft cost ``weight * max(0, 1 - z / z_min)`` that keeps the gripper off the table; off by default."""

    z_min_m: float = Field(0.0, ge=0, description="[m]")
    weight: float = Field(0.0, ge=0)

    @model_validator(mode="after")
    def _both(self):
        if self.weight > 0 and self.z_min_m <= 0:
            raise ValueError(f"weight = {self.weight} with z_min_m = {self.z_min_m} penalises nothing; "
                             "give z_min_m > 0 (e.g. 0.01) or weight 0 to switch it off")
        return self


class LgbSweepConfig(Section):
    """Paper Fig. 5(d): one paper and crease planned with each of several L_gb between the same start and goal."""

    paper: str = "A4"
    crease: str = "0.25"
    lgb_m: tuple[float, ...] = Field((0.03, 0.04, 0.048, 0.06, 0.075), min_length=1)


class VerificationConfig(Section):
    """Physics re-check of every trajectory (rule verify_trajectory, `paperfold verify`)."""

    points: int = Field(16, ge=2, le=MAX_POINTS, description="DER re-solves (simulate-point) along each trajectory")


#: a colour channel or an 8-bit HSV value
Byte = Annotated[int, Field(ge=0, le=255)]


class OnlineCameraConfig(Section):
    """The camera: a calibrated camera file (``calibration``, any pose), else the inline straight-down one
    (RealSense D435 colour stream): pinhole intrinsics [px], distortion, pose [m]."""

    resolution: tuple[Annotated[int, Field(ge=16, le=4096)], Annotated[int, Field(ge=16, le=4096)]] = (640, 480)
    fx: float = Field(615.0, gt=0)
    fy: float = Field(615.0, gt=0)
    cx: float = 319.5
    cy: float = 239.5
    distortion: tuple[float, float, float, float, float] = (0.06, -0.12, 0.0005, -0.0004, 0.04)
    distort: bool = False
    height_m: float = Field(0.6, gt=0)
    position_m: tuple[float, float] = (0.2, 0.0)
    calibration: str | None = Field(None, description="a camera file of `paperfold calibrate-camera` (any pose); "
                                                      "when set it replaces the inline keys above")


class OnlineRenderConfig(Section):
    supersample: int = Field(4, ge=1, le=8)
    noise_sigma: float = Field(2.0, ge=0)
    gradient: float = Field(0.15, ge=0, lt=1)
    gradient_deg: float = 30.0
    vignette: float = Field(0.25, ge=0, lt=1)
    table_bgr: tuple[Byte, Byte, Byte] = (70, 45, 20)
    paper_bgr: tuple[Byte, Byte, Byte] = (235, 238, 240)


class OnlinePerceptionConfig(Section):
    hsv_lower: tuple[Byte, Byte, Byte] = (0, 0, 110)
    hsv_upper: tuple[Byte, Byte, Byte] = (180, 80, 255)
    dark_value: float = Field(20.0, ge=0)
    min_area_px: int = Field(2000, ge=1)


class OnlineMPCConfig(Section):
    n_parts: int = Field(5, ge=1, le=1000)
    max_start_shift_m: float = Field(0.005, ge=0)
    window_margin_m: float = Field(0.03, gt=0)


class OnlineConfig(Section):
    """The online module (src/paperfold/online/): camera, rendering, perception, closed-loop MPC."""

    camera: OnlineCameraConfig = OnlineCameraConfig()
    render: OnlineRenderConfig = OnlineRenderConfig()
    perception: OnlinePerceptionConfig = OnlinePerceptionConfig()
    mpc: OnlineMPCConfig = OnlineMPCConfig()


class SheetPlanningConfig(Section):
    """The sheet planner (``paperfold plan --objective sheet``, docs/planning.md): the whole sheet's friction demand,
    from the flat grasp, the peak demand minimised first."""

    margin: float = Field(0.02, ge=0, description="the plan's peak demand should stay this far below planning.mu_s")
    yield_strain: float = Field(0.005, gt=0, lt=1, description="surface strain of the sheet's elastic limit: "
                                                                "r_min = thickness / (2 yield_strain)")
    goal_z_m: tuple[float, float] = Field((0.01, 0.15), description="[m] the goal height range above the crease line")
    step_weight: float = Field(0.01, ge=0, description="the sum stage's cost of a cell entered, beside its demand")
    spacing_bar: float = Field(0.01, ge=MIN_SPACING_BAR, description="tabulation spacing of the dataset's fields [L_gb]")
    flip_radius_bar: float = Field(1.5, ge=0, description="[L_gb] a flip's entry lies this near the grasp (0: "
                                                          "no flip, the lift curve only)")
    flip_ls_fraction: tuple[float, ...] = Field(
        (0.5, 0.6, 0.7, 0.8, 0.9),
        description="where on the lift curve a flip may start: l_s as a share of the sheet's limit (each one "
                    "solved by the DER, once per paper: rule sheet_liftoff)")
    flip_spacing_bar: float = Field(0.1, ge=MIN_SPACING_BAR, description="[L_gb] the lattice of the flips' entries (each start x "
                                                           "each entry is one DER solve of the lift-off library)")
    flip_demand_cap: float = Field(1.0, gt=0, description="a flip's move is abandoned where its demand passes this "
                                                          "(no table the planner serves has mu_s near 1)")
    # the stand-up (paperfold.planning.liftoff.build_standups): a short, stiff sheet stood up on its far edge like a
    # plank and rolled over, the grip's angle keeping the horizontal force at zero; the defaults are the path that
    # benchmarks/cardboard_liftoff.py measured for the cardboard (docs/planning.md, "The sheet planner")
    standup_max_length_bar: float = Field(
        3.0, ge=0, description="[L_gb] a paper no longer than this gets stand-ups in its lift-off library (a sheet "
                               "a few L_gb long stands on its far edge like a plank; a longer one folds over under "
                               "its own weight, and its flips serve it); 0: none")
    standup_ls_fraction: float = Field(0.93, gt=0, le=1, description="the stand-up leaves the lift curve at l_s = "
                                                                      "this share of the sheet's limit")
    standup_height_fraction: float = Field(0.9, gt=0, le=1, description="the stand's grip height: this share of "
                                                                         "the sheet's length")
    standup_alpha: float = Field(1.55, gt=0, lt=3.1416, description="[rad] the stand's grip angle (pi/2: the sheet "
                                                                     "leaves the grip straight down)")
    standup_entry_demand: float = Field(0.05, gt=0, description="a stand-up enters the dataset's manifold at each "
                                                                "point of the flip lattice where its D is at most "
                                                                "this (where the sheet needs hardly any horizontal "
                                                                "force)")

    @model_validator(mode="after")
    def _range(self):
        lo, hi = self.goal_z_m
        if not 0 < lo <= hi:
            raise ValueError(f"goal_z_m = {self.goal_z_m}: need 0 < z_min <= z_max")
        return self


class PlanningConfig(Section):
    """Planning over the neural force manifold (docs/design.md section 4)."""

    delta_m: float = Field(0.002, ge=1e-4, description="cell size [m]")
    start_m: tuple[float, float] = Field((0.01, 0.03), description="start (x, z) [m]")
    goal_offset_m: tuple[float, float] = Field((0.01, 0.03), description="goal = (C - [0], [1]) [m]")
    n_points: int = Field(240, ge=2, le=MAX_POINTS)
    mu_s: float = Field(MU_S, ge=0, description="the table's static friction")
    grid_spacing_bar: float = Field(0.01, ge=MIN_SPACING_BAR, description="tabulation spacing of the network [L_gb]")
    search: Literal["dijkstra", "ucs"] = "dijkstra"
    height_penalty: HeightPenaltyConfig = HeightPenaltyConfig()
    snap_start: bool = Field(True, description="a start in the penalty region or outside W moves to the nearest "
                                               "valid cell centre of the trained network (logged)")
    length_margin_m: float = Field(0.01, ge=0, description="the plan keeps l_s <= l - this [m]: a flat part on the "
                                                          "table, which the network's model assumes")
    scenarios: tuple[str, ...] = Field(("A4_0.25", "A4_half", "US_0.20", "US_half", "CB_0.20", "CB_half", "OR_0.30"),
                                       description="the trajectories `rule all` builds")
    lgb_sweep: LgbSweepConfig = LgbSweepConfig()
    sheet: SheetPlanningConfig = SheetPlanningConfig()

    @model_validator(mode="after")
    def _names(self):
        for i, s in enumerate(self.scenarios):
            if not re.match(SCENARIO_PATTERN, s):
                raise ValueError(f"scenarios[{i}] = {s!r}: a scenario is {{paper}}_{{crease}}, crease 'half' or "
                                 "C in metres (A4_half, A4_0.25)")
        return self


class JawConfig(Section):
    """The gripper's jaw as a body: a rigid segment of ``depth_m`` continuing the sheet's tangent beyond the grip,
    along ``(-cos alpha, sin alpha)`` (the simulated clamp's ghost edge); its thickness is neglected, like the
    sheet's. Its tip stays on or above the table (``z + depth_m sin alpha >= 0``), and ``clearance_m`` above it
    where the jaw points down (``alpha > pi``). The defaults are an assumption, not a measurement of the paper's
    robot: 20 mm is the length of sheet a parallel gripper's finger pad holds, 2 mm a margin of the arm's
    repeatability and the table's flatness."""

    depth_m: float = Field(0.02, ge=0, description="[m] length of the jaw beyond the grip")
    clearance_m: float = Field(0.002, ge=0, description="[m] the jaw tip's margin above the table where alpha > pi")


class RobotConfig(Section):
    """Where the paper frame sits in the robot's base frame: ``p_base = R p_paper + base_position``; the jaw; the
    sheet's friction on itself.

    ``mu_pp`` is the paper-on-paper friction coefficient of the simulated sheet's self-contact (one layer resting on
    another, paperfold.rod.selfcontact; null: the layers pass through each other). Paper-on-paper static friction is
    measured by the inclined-plane and horizontal-plane methods of TAPPI T 815 and ISO 15359; office and copy
    papers typically give 0.4-0.7. The default 0.5 is such a typical value, assumed, not measured for the papers of
    the experiments (the paper reports none)."""

    jaw: JawConfig = JawConfig()
    mu_pp: float | None = Field(0.5, ge=0, allow_inf_nan=False,
                                description="paper-on-paper friction of the sheet's self-contact (null: none)")
    base_position: tuple[float, float, float] = Field((0.45, 0.0, 0.0), description="[m]")
    base_rotation_deg: tuple[float, float, float] = Field((0.0, 0.0, 0.0), description="extrinsic Euler [deg]")
    euler_order: str = Field("xyz", pattern="^[xyzXYZ]{3}$")


#: the methods the experiment stage knows (paperfold.experiments.grid.METHODS; the online module adds closed_loop)
EXPERIMENT_METHODS = ("intuitive", "sota", "nfm_open", "closed_loop", "sheet_open", "sheet_closed")


class NarrowStripConfig(Section):
    """A narrow strip of a paper (Table II): the wide paper's trajectory, executed on a sheet of ``width``.

    Its scenario is ``{name}_{crease}`` (``A4n_half``); it reuses ``{paper}_{crease}``'s trajectories, since the
    plan depends on ``L_gb`` and the length, not on the width.
    """

    name: str = Field(pattern=r"^[A-Za-z0-9]+$", description="the strip's paper name in scenario names (A4n)")
    paper: str = Field(description="the paper of papers: it is cut from")
    width: float = Field(gt=0, description="the strip's width [m]")
    crease: str = Field("half", pattern=r"^(half|[0-9]*\.?[0-9]+)$", description="'half' or C [m]")
    camera_height_m: float | None = Field(
        None, gt=0, description="the closed loop's camera height for this strip [m] (null: online.camera's); at "
                                "0.6 m a 2.5 cm strip is 25 px wide, too narrow for perception's two far corners")


class PerturbationSpreadConfig(Section):
    """Spreads of a trial's perturbation (paperfold.referee.core.draw_perturbation says where each comes from)."""

    mu_rel: float = Field(0.05, ge=0, le=0.5, description="relative sigma of each half's friction [-]")
    lgb_rel: float = Field(0.035, ge=0, le=0.2, description="relative sigma of the true L_gb vs the planner's [-]")
    jitter_m: float = Field(1e-4, ge=0, description="sigma of the gripper's position error per waypoint [m]")
    jitter_deg: float = Field(0.2, ge=0, description="sigma of the gripper's angle error per waypoint [deg]")


class SheetResolutionConfig(Section):
    """The simulated sheet's rod (paperfold.rod.sheet.SheetSpec); null = the simulator's own default."""

    min_edges: int | None = Field(None, ge=4, le=MAX_EDGES, description="at least this many edges (simulator default 100)")
    max_edge_m: float | None = Field(None, ge=1e-5, description="edges no longer than this [m] (default 0.002)")


class SimulatorStepConfig(Section):
    """Load stepping of the simulated robot (paperfold.rod.sheet_simulator.SheetSimulator); null = its default."""

    max_step: float | None = Field(None, ge=1e-5, description="longest gripper step [L_gb] (default 0.05)")
    max_turn: float | None = Field(None, ge=1e-5, description="largest grip turn per step [rad] (default 3 deg)")
    snap_jump: float | None = Field(None, gt=0, description="node jump that triggers bisection [L_gb] (default 0.1)")
    max_bisections: int | None = Field(None, ge=0, le=30, description="step bisections before giving up (default 6)")


def _default_narrow() -> tuple[NarrowStripConfig, ...]:
    """The narrow strips of the paper's Table II: w = 2.5 cm of A4 and cardboard, half fold."""
    return (NarrowStripConfig(name="A4n", paper="A4", width=0.025, camera_height_m=0.45),
            NarrowStripConfig(name="CBn", paper="CB", width=0.025, camera_height_m=0.45))


class ExperimentsConfig(Section):
    """The simulated experiments of paper Sec. VI (workflow/rules/experiments.smk, paperfold.experiments.grid)."""

    trials: int = Field(10, ge=1, le=10_000, description="trials per scenario and method (the paper: 10)")
    seed: int = Field(0, ge=0, le=2**32 - 1, description="trial k of a scenario draws from (seed, scenario, k)")
    methods: tuple[Literal[EXPERIMENT_METHODS], ...] = Field(
        ("intuitive", "sota", "nfm_open", "closed_loop", "sheet_open", "sheet_closed"), min_length=1,
        description="the paper's four (Sec. VI-B) and the sheet planner's plan open loop and closed loop "
                    "(docs/planning.md)")
    scenarios: tuple[str, ...] | None = Field(None, description="null: planning.scenarios")
    narrow: tuple[NarrowStripConfig, ...] = Field(default_factory=_default_narrow)
    mu_s: float = Field(MU_S, ge=0, description="the table's static friction (the paper's measured value)")
    mu_k: float = Field(MU_K, ge=0, description="the table's kinetic friction")
    spread: PerturbationSpreadConfig = PerturbationSpreadConfig()
    resolution: SheetResolutionConfig = SheetResolutionConfig()
    simulator: SimulatorStepConfig = SimulatorStepConfig()
    figure_instants: int = Field(5, ge=2, le=12, description="side views per method in the execution figures")
    friction_sweep: tuple[Annotated[float, Field(ge=0, allow_inf_nan=False)], ...] = Field(
        (0.08, 0.12, 0.18, 0.25, 0.35), min_length=1,
        description="table friction coefficients (mu_k = mu_s) of the friction-sensitivity report: one unperturbed "
        "execution per scenario, open-loop method and coefficient (a report, not a fit: the grid keeps mu_s)")
    input_perturbation_rel: float = Field(
        0.0, ge=0, le=1e-3, allow_inf_nan=False,
        description="every trial's inputs (waypoints, drawn perturbation, the sheet's length and width) scaled by "
                    "1 + rel * u, u uniform in [-1, 1] per value (paperfold.experiments.grid.nudge_inputs); 0: the "
                    "nominal grid")
    sensitivity_rel: float = Field(
        1e-12, gt=0, le=1e-3, allow_inf_nan=False,
        description="the nudge every incomplete trial of the grid is run again with (fold_results marks it "
                    "sensitive where its status changes), and that of the grid_sensitivity rule's second grid "
                    "(results/tables/grid_sensitivity.md): a trial whose status changes under it sits at a knife's "
                    "edge")

    @model_validator(mode="after")
    def _checks(self):
        if self.mu_k > self.mu_s:
            raise ValueError(f"mu_k ({self.mu_k}) exceeds mu_s ({self.mu_s})")
        if len(set(self.methods)) != len(self.methods):
            raise ValueError(f"methods are listed twice: {list(self.methods)}")
        for i, s in enumerate(self.scenarios or ()):
            if not re.match(SCENARIO_PATTERN, s):
                raise ValueError(f"scenarios[{i}] = {s!r}: a scenario is {{paper}}_{{crease}}")
        names = [n.name for n in self.narrow]
        if len(set(names)) != len(names):
            raise ValueError(f"narrow strip names are listed twice: {names}")
        return self


def _default_papers() -> dict[str, PaperConfig]:
    """The four papers of the paper's experiments (Sec. VI-C; docs/design.md section 1)."""
    return {
        "A4": PaperConfig(length=0.297, width=0.210, lgb=0.048, thickness=1.0e-4),
        "US": PaperConfig(length=0.2794, width=0.2159, lgb=0.060, thickness=1.0e-4),
        "CB": PaperConfig(length=0.2794, width=0.2159, lgb=0.132, thickness=3.0e-4),
        # square origami paper folded along its diagonal: ``length`` is the diagonal of a 26 cm square
        "OR": PaperConfig(length=0.3677, width=0.3677, lgb=0.043, penalty_ls_bar=PENALTY_LS_BAR_DIAGONAL,
                          thickness=7.0e-5),
    }


class Config(Section):
    """The whole experiment (``config.yaml``). Add a section: one :class:`Section` class and one field here."""

    papers: dict[str, PaperConfig] = Field(default_factory=_default_papers, min_length=1)
    rod: RodConfig = RodConfig()
    calibration: CalibrationConfig = CalibrationConfig()
    simulation: SimulationConfig = SimulationConfig()
    sampling: SamplingConfig = SamplingConfig()
    evaluation: EvaluationConfig = EvaluationConfig()
    training: TrainingConfig = TrainingConfig()
    planning: PlanningConfig = PlanningConfig()
    robot: RobotConfig = RobotConfig()
    verification: VerificationConfig = VerificationConfig()
    experiments: ExperimentsConfig = ExperimentsConfig()
    online: OnlineConfig = OnlineConfig()

    @model_validator(mode="after")
    def _scenarios_name_papers(self):
        for i, s in enumerate(self.planning.scenarios):
            paper, _, crease = s.partition("_")
            if paper not in self.papers:
                raise _KeyedError(f"planning.scenarios[{i}]",
                                  f"{s!r} names paper {paper!r}, which is not under papers: "
                                  f"(known: {', '.join(sorted(self.papers))})")
            length = self.papers[paper].length
            if crease != "half" and float(crease) > length + 1e-12:
                raise _KeyedError(f"planning.scenarios[{i}]",
                                  f"{s!r}: crease C = {crease} m is longer than paper {paper} ({length} m)")
        for i, s in enumerate(self.experiments.scenarios or ()):
            paper = s.partition("_")[0]
            if paper not in self.papers:
                raise _KeyedError(f"experiments.scenarios[{i}]",
                                  f"{s!r} names paper {paper!r}, which is not under papers: "
                                  f"(known: {', '.join(sorted(self.papers))})")
        explicit = "narrow" in self.experiments.model_fields_set
        for i, n in enumerate(self.experiments.narrow):
            key = f"experiments.narrow[{i}]"
            if n.paper not in self.papers and not explicit:
                continue  # the default strips of a config without their papers: the grid leaves them out
            if n.paper not in self.papers:
                raise _KeyedError(key, f"{n.name!r} is cut from paper {n.paper!r}, which is not under papers: "
                                       f"(known: {', '.join(sorted(self.papers))})")
            if n.name in self.papers:
                raise _KeyedError(key, f"{n.name!r} is already a paper's name; a strip needs its own")
            if n.width > self.papers[n.paper].width + 1e-12:
                raise _KeyedError(key, f"{n.name!r}: width {n.width} m is wider than paper {n.paper} "
                                       f"({self.papers[n.paper].width} m)")
            if n.crease != "half" and float(n.crease) > self.papers[n.paper].length + 1e-12:
                raise _KeyedError(key, f"{n.name!r}: crease C = {n.crease} m is longer than paper {n.paper}")
        return self

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON-able values (lists for tuples), every default filled in."""
        return self.model_dump(mode="json")


class _KeyedError(ValueError):
    """A cross-section error that knows which key it is about (pydantic reports it at the model's root)."""

    def __init__(self, key: str, msg: str):
        super().__init__(f"{key}: {msg}")
        self.key, self.msg = key, msg


def _loc(loc: tuple) -> str:
    out = ""
    for p in loc:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def _model_at(model: type[BaseModel], loc: tuple) -> type[BaseModel] | None:
    """The section model that holds the key at ``loc`` (for the allowed keys of a typo)."""
    cur: Any = model
    for p in loc[:-1]:
        if isinstance(p, int) or not (isinstance(cur, type) and issubclass(cur, BaseModel)):
            continue
        f = cur.model_fields.get(p)
        if f is None:
            return None
        ann = f.annotation
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            cur = ann
        elif getattr(ann, "__origin__", None) is dict:
            cur = ann.__args__[1]
        else:
            return None
    return cur if isinstance(cur, type) and issubclass(cur, BaseModel) else None


def _messages(e: ValidationError, model: type[BaseModel], prefix: str) -> list[str]:
    lines = []
    for err in e.errors(include_url=False):
        loc = tuple(err["loc"])
        key = _loc(((prefix,) if prefix else ()) + loc)
        ctx_exc = (err.get("ctx") or {}).get("error")
        if isinstance(ctx_exc, _KeyedError):
            lines.append(f"config key {ctx_exc.key}: {ctx_exc.msg}")
            continue
        if err["type"] == "extra_forbidden":
            owner = _model_at(model, loc)
            allowed = sorted(owner.model_fields) if owner else []
            close = difflib.get_close_matches(str(loc[-1]), allowed, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            lines.append(f"config key {key}: unknown key{hint} (allowed: {', '.join(allowed)})")
        elif err["type"] == "missing":
            lines.append(f"config key {key}: required, missing")
        else:
            msg = err["msg"].removeprefix("Value error, ")
            seen = "" if err["type"] == "value_error" else f", got {_cut(repr(err['input']), 80)}"
            lines.append(f"config key {key or '(top level)'}: {msg}{seen}")
    return lines


def validate_section(model: type[BaseModel], data: Any, prefix: str = "", source: str = "config") -> Any:
    """``data`` validated as the section ``model`` (its defaults filled in), or one :class:`ConfigError` naming
    each wrong key (as ``prefix.key``) of ``source``."""
    try:
        return model.model_validate(data)
    except ValidationError as e:
        lines = _messages(e, model, prefix)
        raise ConfigError(f"{source}: invalid configuration\n  " + "\n  ".join(lines)) from None


def load_config(source: str | Path | dict | None = None, overlays: tuple = ()) -> Config:
    """The validated :class:`Config` of a YAML file, a dict (Snakemake's ``config``) or the defaults.

    ``overlays`` (more files or dicts) are merged over it section by section, as ``--configfile`` does.
    """
    def read(src) -> tuple[dict, str]:
        if isinstance(src, dict):
            return dict(src), "config"
        p = Path(src)
        if not p.is_file():
            raise ConfigError(f"{p}: no such config file")
        data = read_yaml(p) or {}
        if not isinstance(data, dict):
            raise ConfigError(f"{p}: a config is a mapping of sections, got {type(data).__name__}")
        return data, str(p)

    data, name = read(source) if source is not None else ({}, "defaults")
    for o in overlays:
        more, oname = read(o)
        for k, v in more.items():
            data[k] = {**data[k], **v} if isinstance(v, dict) and isinstance(data.get(k), dict) else v
        name = f"{name} + {oname}"
    return validate_section(Config, data, source=name)


def default_config() -> Config:
    """The config of the defaults above (what ``config.yaml`` states)."""
    return Config()


def paper_from_entry(name: str, entry) -> Paper:
    """The :class:`~paperfold.units.Paper` of a ``papers:`` entry (validated); its planning settings (e.g.
    ``start_m``) are not the paper's."""
    e = entry if isinstance(entry, PaperConfig) else PaperConfig.model_validate(dict(entry))
    return Paper(name, e.length, e.width, e.lgb, e.penalty_ls_bar)


def paper(name: str, papers: dict | None = None) -> Paper:
    """Look a paper up by name in ``papers`` (name -> :class:`~paperfold.units.Paper` or ``papers:`` entry;
    default: the papers of :func:`default_config`), with an error that lists the known ones."""
    table = default_config().papers if papers is None else papers
    try:
        entry = table[name]
    except KeyError:
        raise KeyError(f"unknown paper {name!r}; known papers: {', '.join(sorted(table))}") from None
    return entry if isinstance(entry, Paper) else paper_from_entry(name, entry)


def schema() -> dict:
    """The JSON schema of :class:`Config` (draft 2020-12), as the Snakefile validates against."""
    s = Config.model_json_schema()
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", **s}


def schema_text() -> str:
    head = ("# GENERATED from paperfold.config (the one config model) by `python -m paperfold.config --write-schema`;\n"
            "# do not edit: change src/paperfold/config.py and regenerate (tests/test_config.py checks they agree).\n")
    return head + yaml.safe_dump(schema(), sort_keys=False, width=120)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m paperfold.config", description=__doc__.splitlines()[0])
    ap.add_argument("--write-schema", type=Path, nargs="?", const=SCHEMA_PATH, help="write the JSON schema")
    ap.add_argument("--check", type=Path, nargs="*", help="validate config files (merged in order)")
    a = ap.parse_args(argv)
    if a.write_schema:
        a.write_schema.write_text(schema_text())
        print(f"wrote {a.write_schema}")
    if a.check:
        try:
            load_config(a.check[0], tuple(a.check[1:]))
        except ConfigError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        print("ok")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
