# paperfold experiment configuration. The one model of it, with every default, bound and unit, is
# src/paperfold/config.py (the schema workflow/schemas/config.schema.yaml is generated from it); a key left out
# takes its default there. Lengths in metres. Add a paper by its L_gb (from `paperfold measure-lgb`) and its size.

# thickness [m]: the sheet planner's bending limit r_min = thickness / (2 planning.sheet.yield_strain) (or r_min_m).
# Not measured by the paper: typical calipers of 80 g/m^2 copy paper and 20 lb bond (0.1 mm), of 250-300 g/m^2
# cardstock (0.3 mm) and of kami origami paper (0.07 mm)
papers:
  A4: {length: 0.297, width: 0.210, lgb: 0.048, thickness: 1.0e-4}
  US: {length: 0.2794, width: 0.2159, lgb: 0.060, thickness: 1.0e-4}
  # cardboard, US Letter size. The common start (0.01, 0.03) m lies in its l_s penalty region (l_s_bar = 0.58 <
  # 0.958 at L_gb = 0.132 m); planning.snap_start moves it to the nearest valid cell of the trained network
  # at run time (logged, and recorded in the trajectory's sidecar as start_snapped)
  CB: {length: 0.2794, width: 0.2159, lgb: 0.132, thickness: 3.0e-4}
  # square origami paper folded along its diagonal; `length` is the diagonal of a 26 cm square
  OR: {length: 0.3677, width: 0.3677, lgb: 0.043, penalty_ls_bar: 1.137, thickness: 7.0e-5}
  # penalty_ls_bar: a paper's own l_s penalty threshold (default 0.958; 0: no penalty region)

# planar DER resolution for the simulations
rod:
  n_edges: 100

# hanging-test calibration curve eps(lbar) (results/calibration/lgb_curve.parquet)
calibration:
  n_edges: 400
  lbar_min: 0.1
  lbar_max: 10.0
  n_points: 100

# the paper the force-manifold simulation stands for (the dimensional columns of the dataset are at its
# L_gb; the paper trained at L_gb = 0.0365 m). Its thickness sets the stretching stiffness
# k_s / (rho g A L_gb) = 24 (L_gb / h)^2; everything else is nondimensional.
simulation:
  lgb: 0.0365
  thickness: 1.0e-4
  density: 800.0
  width: 0.21

# force-manifold samples (docs/design.md section 2): one family of equilibria per suspended length on the
# grid ls_min:ls_step:ls_max, traced with spacing `step` in the (x_bar, z_bar) plane; DER edges of about
# `dl` (at least `min_edges`). Shards are contiguous blocks of the grid.
# The `paper` profile (profiles/paper.yaml) makes >= 95,796 samples.
sampling:
  ls_min: 0.3
  ls_max: 6.84
  ls_step: 0.05
  step: 0.06
  dl: 0.0125
  min_edges: 80
  n_shards: 8

# held-out DER families for the network's accuracy (results/dataset/holdout.parquet): l_s half-way between
# the training grid's, every `holdout_every`-th
evaluation:
  holdout_every: 4

# neural force manifold training (src/paperfold/nfm/train.py, docs/physics.md): 3 x 128 SiLU, MAE loss in tolerance
# units; `epochs` of Adam (one-cycle rate, batch 256 doubling to 2048) on an 80/20 split by l_s family (no family on
# both sides), then `final_epochs` on the whole dataset (Adam at the largest batch, rate annealed; or full-batch
# L-BFGS with final_optimizer: lbfgs). Seeded; the same bytes for the same config, dataset and thread count.
training:
  seed: 0
  hidden: [192, 192, 192]
  activation: silu
  epochs: 250
  final_epochs: 50
  final_optimizer: adam
  patience: 250
  # each output's error is measured in units of its tolerance (psi [rad], alpha [rad], l_s / L_gb,
  # log(1 + F_n / (rho g A L_gb)): a relative error of 1 + F_n) in the loss
  tolerance: [0.0015, 0.001, 0.005, 0.006]
  # one thread: within about 10 % of two threads on an idle machine (these matrices are small), far faster
  # when other jobs share the cores, and it leaves the other core to them
  threads: 1

# planning over the neural force manifold (docs/design.md section 4, src/paperfold/planning/): cells of
# delta_m [m] (delta_bar = delta_m / the paper's L_gb), start (x, z) [m], goal (C - goal_offset_m[0],
# goal_offset_m[1]) [m], a smoothed path of n_points; the network is tabulated once on a grid of
# grid_spacing_bar (results/model/manifold_grid.npz) and read bilinearly per cell. mu_s: the table's static
# friction, for the share of the path that asks for more. A paper may set its own `start_m`.
planning:
  delta_m: 0.002
  start_m: [0.01, 0.03]
  goal_offset_m: [0.01, 0.03]
  n_points: 240
  mu_s: 0.12
  grid_spacing_bar: 0.01
  search: dijkstra
  height_penalty: {z_min_m: 0.0, weight: 0.0}   # off; e.g. {z_min_m: 0.01, weight: 1.0} keeps off the table
  # a sheet of length l cannot lift more than l: the plan keeps l_s <= l - length_margin_m (a flat part on the
  # table, which the network's model assumes); a goal beyond that ends with a segment marked outside the model
  length_margin_m: 0.01
  snap_start: true   # a start outside W or in the penalty region: plan from the nearest valid cell (logged)
  # the trajectories `rule all` builds ({paper}_{crease}: crease `half` or C in metres)
  scenarios: [A4_0.25, A4_half, US_0.20, US_half, CB_0.20, CB_half, OR_0.30]
  # paper Fig. 5(d) (results/figures/trajectories_lgb_sweep.png): one paper of `papers` and crease, planned with
  # each of these L_gb [m] between the same real start and goal
  lgb_sweep: {paper: A4, crease: "0.25", lgb_m: [0.03, 0.04, 0.048, 0.06, 0.075]}
  # the sheet planner (paperfold plan --objective sheet, results/trajectories/{scenario}_sheet.csv): the whole
  # sheet's friction demand D = |F_x| / (F_n + weight on the table), from the flat grasp, peak D first
  sheet:
    margin: 0.02          # the peak D should stay this far below mu_s (a plan above it is written with a warning)
    yield_strain: 0.005   # paper's tensile curve leaves its linear part at about 0.3-0.5 % strain: r_min = h / (2 eps)
    goal_z_m: [0.01, 0.15]   # the goal: the line x = C - goal_offset_m[0], height chosen in this range [m]
    step_weight: 0.01     # the sum stage: cost of a cell entered = its D + this (a shorter path among equal peaks)
    spacing_bar: 0.01     # the dataset's fields tabulated on this grid [L_gb] (results/dataset/sheet_manifold.npz)
    # a flip: up the lift curve to l_s = a share flip_ls_fraction of the sheet's limit (l - length_margin_m), then a
    # straight move (grip angle turned with it) to an entry within flip_radius_bar [L_gb] of the grasp, on a lattice
    # of flip_spacing_bar; the DER of the whole sheet solves every flip once per paper (rule sheet_liftoff), and the
    # planner's search takes each one as a departure with its solved peak demand
    flip_radius_bar: 1.5
    flip_ls_fraction: [0.5, 0.6, 0.7, 0.8, 0.9]
    flip_spacing_bar: 0.1
    flip_demand_cap: 1.0  # a flip's move is abandoned where its demand passes this (it is of no use below mu_s)
    # a stand-up (a paper at most standup_max_length_bar L_gb long): up the lift curve to l_s = standup_ls_fraction of
    # the limit, stood up on its far edge like a plank to the grip height standup_height_fraction x its length at
    # angle standup_alpha [rad], then rolled over onto each point of the flip lattice where the manifold's D <=
    # standup_entry_demand; at every pose the grip's x keeps the horizontal force at zero (solved by the DER)
    standup_max_length_bar: 3.0
    standup_ls_fraction: 0.93
    standup_height_fraction: 0.9
    standup_alpha: 1.55
    standup_entry_demand: 0.05

# where the paper frame (origin at the initial grip, x towards the crease, z up) sits in the robot's base
# frame: p_base = R p_paper + base_position, R from extrinsic Euler angles [deg]
robot:
  # the gripper's jaw (paperfold.config.JawConfig, where the defaults come from): the segment of depth_m beyond the
  # grip along the sheet's tangent; its tip stays above the table, clearance_m where it points down
  jaw:
    depth_m: 0.02
    clearance_m: 0.002
  # paper-on-paper friction of the simulated sheet resting on itself (paperfold.rod.selfcontact; where 0.5 comes
  # from: paperfold.config.RobotConfig); null: the sheet's layers pass through each other
  mu_pp: 0.5
  base_position: [0.45, 0.0, 0.0]
  base_rotation_deg: [0.0, 0.0, 0.0]
  euler_order: xyz

# physics re-check of every planned and baseline trajectory (rule verify_trajectory, `paperfold verify`): the
# DER solved (simulate-point) at `points` grip positions evenly spread along each path
verification:
  points: 16

# the online module (src/paperfold/online/, paper Sec. V-B/C, Algorithm 2): the top-down camera the simulated
# one renders (and a real driver reports), perception's thresholds and the closed-loop MPC. Frame of docs/design.md:
# x along the table towards the crease, y = z x x, z up, origin at the initial grip.
online:
  camera:
    # RealSense D435 colour stream at 640 x 480: pinhole intrinsics [px], distortion (k1, k2, p1, p2, k3);
    # `distort: false` renders and measures without it
    resolution: [640, 480]
    fx: 615.0
    fy: 615.0
    cx: 319.5
    cy: 239.5
    distortion: [0.06, -0.12, 0.0005, -0.0004, 0.04]
    distort: false
    # straight down from height_m [m] above the table, optical centre over (x, y) = position_m [m]: 0.62 x 0.47 m
    # of table, about 1 mm per pixel, the whole sheet (origami diagonal + 50 mm of sliding included) in view
    height_m: 0.6
    position_m: [0.2, 0.0]
    # a camera file written by `paperfold calibrate-camera` (a camera at any pose, calibrated from a ChArUco
    # board; docs/online.md): when set it replaces the keys above and is an input of every rule using the camera
    calibration: null
  render:
    supersample: 4          # the outline is drawn at 4 x 4 sub-pixels per pixel and averaged (anti-aliasing)
    noise_sigma: 2.0        # Gaussian sensor noise [grey levels]
    gradient: 0.15          # illumination falls linearly by this share across the image (direction gradient_deg)
    gradient_deg: 30.0
    vignette: 0.25          # and by this share at the image corners (quadratic in the radius)
    table_bgr: [70, 45, 20]     # dark blue table
    paper_bgr: [235, 238, 240]  # white paper
  perception:
    hsv_lower: [0, 0, 110]      # paper: low saturation, bright
    hsv_upper: [180, 80, 255]
    dark_value: 20              # a frame whose mean HSV value is below this is dark
    min_area_px: 2000
  mpc:
    n_parts: 5
    max_start_shift_m: 0.005    # a shifted start in L_s or outside W moves to the nearest valid cell within this
    window_margin_m: 0.03       # the replan's window: the part's start and goal box grown by this

# the simulated experiments of paper Sec. VI (workflow/rules/experiments.smk, src/paperfold/experiments/grid.py):
# every scenario x method x trial executed on the simulated sheet (src/paperfold/referee/planar/execute.py)
experiments:
  trials: 10            # per scenario and method: the paper ran 10 (7 scenarios x 4 methods x 10 = 280 trials)
  seed: 0               # trial k of a scenario draws its perturbation from (seed, scenario, k): every method meets it
  # the baselines, the open-loop plan, the MPC (paperfold.online); the sheet planner's plan, open loop and with the MPC
  # whose replans use the sheet objective (sheet_open, sheet_closed: docs/planning.md)
  methods: [intuitive, sota, nfm_open, closed_loop, sheet_open, sheet_closed]
  scenarios: null       # null: planning.scenarios (the paper's seven)
  # the narrow strips of Table II (w = 2.5 cm of A4 and cardboard, half fold): {name}_{crease} executes the
  # trajectories of {paper}_{crease} (a plan depends on L_gb and the length, not the width); camera_height_m: the
  # closed loop's camera for the strip (at online.camera's 0.6 m a 2.5 cm strip is 25 px wide, too narrow for
  # perception's two far corners)
  narrow:
    - {name: A4n, paper: A4, width: 0.025, crease: half, camera_height_m: 0.45}
    - {name: CBn, paper: CB, width: 0.025, crease: half, camera_height_m: 0.45}
  mu_s: 0.12            # the table's friction: the paper measured mu_s = 0.12 (Sec. VI, a slick table)
  mu_k: 0.12            # not measured in the paper: taken equal to mu_s
  # spreads (sigma) of each trial's perturbation, paperfold.referee.core.draw_perturbation:
  spread:
    mu_rel: 0.05        # each half's friction +-5 % around mu_s: an assumption (the paper blames an uneven table)
    lgb_rel: 0.035      # the true L_gb vs the planner's: what a 1 mm drop-reading error does to A4 (measure-lgb)
    jitter_m: 0.0001    # gripper position error per waypoint: the Sawyer arm's stated repeatability, 0.1 mm
    jitter_deg: 0.2     # gripper angle error per waypoint: an assumption
  # the simulated sheet's rod and load stepping; null = the simulator's own defaults (at least 100 edges, edges of
  # at most 2 mm; steps of 0.05 L_gb or 3 deg, bisection on a jump of 0.1 L_gb, 6 bisections). Coarser values
  # (e.g. min_edges: 40, max_edge_m: 0.05) are for quick development runs only.
  resolution: {min_edges: null, max_edge_m: null}
  simulator: {max_step: null, max_turn: null, snap_jump: null, max_bisections: null}
  figure_instants: 5    # side views per method in results/figures/executions/{scenario}.png
  # the friction-sensitivity report (results/tables/friction_sensitivity.md, docs/experiments.md): one unperturbed
  # execution per scenario, open-loop method and table friction mu (mu_k = mu_s); the grid above keeps mu_s
  friction_sweep: [0.08, 0.12, 0.18, 0.25, 0.35]
  # every trial's inputs (waypoints, drawn perturbation, the sheet's length and width) scaled by 1 + rel * u, u uniform
  # in [-1, 1] per value (paperfold.experiments.grid.nudge_inputs): 0 is the nominal grid
  input_perturbation_rel: 0.0
  # every incomplete trial of the grid is run a second time nudged by this much, and fold_results marks it sensitive
  # where its status then differs; the rule grid_sensitivity (not part of `all`) runs the whole grid a second time
  # nudged by this much and lists every trial whose status or fold changes (results/tables/grid_sensitivity.md,
  # docs/experiments.md)
  sensitivity_rel: 1.0e-12
