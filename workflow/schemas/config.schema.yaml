# GENERATED from paperfold.config (the one config model) by `python -m paperfold.config --write-schema`;
# do not edit: change src/paperfold/config.py and regenerate (tests/test_config.py checks they agree).
$schema: https://json-schema.org/draft/2020-12/schema
$defs:
  CalibrationConfig:
    additionalProperties: false
    description: The hanging-test curve eps(lbar) (results/calibration/lgb_curve.parquet).
    properties:
      n_edges:
        default: 400
        maximum: 100000
        minimum: 50
        title: N Edges
        type: integer
      lbar_min:
        default: 0.1
        exclusiveMinimum: 0
        title: Lbar Min
        type: number
      lbar_max:
        default: 10.0
        exclusiveMinimum: 0
        maximum: 12
        title: Lbar Max
        type: number
      n_points:
        default: 100
        maximum: 100000
        minimum: 2
        title: N Points
        type: integer
    title: CalibrationConfig
    type: object
  EvaluationConfig:
    additionalProperties: false
    properties:
      holdout_every:
        default: 4
        description: every n-th mid-grid l_s family is held out
        minimum: 1
        title: Holdout Every
        type: integer
    title: EvaluationConfig
    type: object
  ExperimentsConfig:
    additionalProperties: false
    description: The simulated experiments of paper Sec. VI (workflow/rules/experiments.smk, paperfold.experiments.grid).
    properties:
      trials:
        default: 10
        description: 'trials per scenario and method (the paper: 10)'
        maximum: 10000
        minimum: 1
        title: Trials
        type: integer
      seed:
        default: 0
        description: trial k of a scenario draws from (seed, scenario, k)
        maximum: 4294967295
        minimum: 0
        title: Seed
        type: integer
      methods:
        default:
        - intuitive
        - sota
        - nfm_open
        - closed_loop
        - sheet_open
        - sheet_closed
        description: the paper's four (Sec. VI-B) and the sheet planner's plan open loop and closed loop (docs/planning.md)
        items:
          enum:
          - intuitive
          - sota
          - nfm_open
          - closed_loop
          - sheet_open
          - sheet_closed
          type: string
        minItems: 1
        title: Methods
        type: array
      scenarios:
        anyOf:
        - items:
            type: string
          type: array
        - type: 'null'
        default: null
        description: 'null: planning.scenarios'
        title: Scenarios
      narrow:
        items:
          $ref: '#/$defs/NarrowStripConfig'
        title: Narrow
        type: array
      mu_s:
        default: 0.12
        description: the table's static friction (the paper's measured value)
        minimum: 0
        title: Mu S
        type: number
      mu_k:
        default: 0.12
        description: the table's kinetic friction
        minimum: 0
        title: Mu K
        type: number
      spread:
        $ref: '#/$defs/PerturbationSpreadConfig'
        default:
          mu_rel: 0.05
          lgb_rel: 0.035
          jitter_m: 0.0001
          jitter_deg: 0.2
      resolution:
        $ref: '#/$defs/SheetResolutionConfig'
        default:
          min_edges: null
          max_edge_m: null
      simulator:
        $ref: '#/$defs/SimulatorStepConfig'
        default:
          max_step: null
          max_turn: null
          snap_jump: null
          max_bisections: null
      figure_instants:
        default: 5
        description: side views per method in the execution figures
        maximum: 12
        minimum: 2
        title: Figure Instants
        type: integer
      friction_sweep:
        default:
        - 0.08
        - 0.12
        - 0.18
        - 0.25
        - 0.35
        description: 'table friction coefficients (mu_k = mu_s) of the friction-sensitivity report: one unperturbed execution
          per scenario, open-loop method and coefficient (a report, not a fit: the grid keeps mu_s)'
        items:
          minimum: 0
          type: number
        minItems: 1
        title: Friction Sweep
        type: array
      input_perturbation_rel:
        default: 0.0
        description: 'every trial''s inputs (waypoints, drawn perturbation, the sheet''s length and width) scaled by 1 + rel
          * u, u uniform in [-1, 1] per value (paperfold.experiments.grid.nudge_inputs); 0: the nominal grid'
        maximum: 0.001
        minimum: 0
        title: Input Perturbation Rel
        type: number
      sensitivity_rel:
        default: 1.0e-12
        description: 'the nudge every incomplete trial of the grid is run again with (fold_results marks it sensitive where
          its status changes), and that of the grid_sensitivity rule''s second grid (results/tables/grid_sensitivity.md):
          a trial whose status changes under it sits at a knife''s edge'
        exclusiveMinimum: 0
        maximum: 0.001
        title: Sensitivity Rel
        type: number
    title: ExperimentsConfig
    type: object
  HeightPenaltyConfig:
    additionalProperties: false
    description: Soft cost ``weight * max(0, 1 - z / z_min)`` that keeps the gripper off the table; off by default.
    properties:
      z_min_m:
        default: 0.0
        description: '[m]'
        minimum: 0
        title: Z Min M
        type: number
      weight:
        default: 0.0
        minimum: 0
        title: Weight
        type: number
    title: HeightPenaltyConfig
    type: object
  JawConfig:
    additionalProperties: false
    description: 'The gripper''s jaw as a body: a rigid segment of ``depth_m`` continuing the sheet''s tangent beyond the
      grip,

      along ``(-cos alpha, sin alpha)`` (the simulated clamp''s ghost edge); its thickness is neglected, like the

      sheet''s. Its tip stays on or above the table (``z + depth_m sin alpha >= 0``), and ``clearance_m`` above it

      where the jaw points down (``alpha > pi``). The defaults are an assumption, not a measurement of the paper''s

      robot: 20 mm is the length of sheet a parallel gripper''s finger pad holds, 2 mm a margin of the arm''s

      repeatability and the table''s flatness.'
    properties:
      depth_m:
        default: 0.02
        description: '[m] length of the jaw beyond the grip'
        minimum: 0
        title: Depth M
        type: number
      clearance_m:
        default: 0.002
        description: '[m] the jaw tip''s margin above the table where alpha > pi'
        minimum: 0
        title: Clearance M
        type: number
    title: JawConfig
    type: object
  LgbSweepConfig:
    additionalProperties: false
    description: 'Paper Fig. 5(d): one paper and crease planned with each of several L_gb between the same start and goal.'
    properties:
      paper:
        default: A4
        title: Paper
        type: string
      crease:
        default: '0.25'
        title: Crease
        type: string
      lgb_m:
        default:
        - 0.03
        - 0.04
        - 0.048
        - 0.06
        - 0.075
        items:
          type: number
        minItems: 1
        title: Lgb M
        type: array
    title: LgbSweepConfig
    type: object
  NarrowStripConfig:
    additionalProperties: false
    description: 'A narrow strip of a paper (Table II): the wide paper''s trajectory, executed on a sheet of ``width``.


      Its scenario is ``{name}_{crease}`` (``A4n_half``); it reuses ``{paper}_{crease}``''s trajectories, since the

      plan depends on ``L_gb`` and the length, not on the width.'
    properties:
      name:
        description: the strip's paper name in scenario names (A4n)
        pattern: ^[A-Za-z0-9]+$
        title: Name
        type: string
      paper:
        description: 'the paper of papers: it is cut from'
        title: Paper
        type: string
      width:
        description: the strip's width [m]
        exclusiveMinimum: 0
        title: Width
        type: number
      crease:
        default: half
        description: '''half'' or C [m]'
        pattern: ^(half|[0-9]*\.?[0-9]+)$
        title: Crease
        type: string
      camera_height_m:
        anyOf:
        - exclusiveMinimum: 0
          type: number
        - type: 'null'
        default: null
        description: 'the closed loop''s camera height for this strip [m] (null: online.camera''s); at 0.6 m a 2.5 cm strip
          is 25 px wide, too narrow for perception''s two far corners'
        title: Camera Height M
    required:
    - name
    - paper
    - width
    title: NarrowStripConfig
    type: object
  OnlineCameraConfig:
    additionalProperties: false
    description: 'The camera: a calibrated camera file (``calibration``, any pose), else the inline straight-down one

      (RealSense D435 colour stream): pinhole intrinsics [px], distortion, pose [m].'
    properties:
      resolution:
        default:
        - 640
        - 480
        maxItems: 2
        minItems: 2
        prefixItems:
        - maximum: 4096
          minimum: 16
          type: integer
        - maximum: 4096
          minimum: 16
          type: integer
        title: Resolution
        type: array
      fx:
        default: 615.0
        exclusiveMinimum: 0
        title: Fx
        type: number
      fy:
        default: 615.0
        exclusiveMinimum: 0
        title: Fy
        type: number
      cx:
        default: 319.5
        title: Cx
        type: number
      cy:
        default: 239.5
        title: Cy
        type: number
      distortion:
        default:
        - 0.06
        - -0.12
        - 0.0005
        - -0.0004
        - 0.04
        maxItems: 5
        minItems: 5
        prefixItems:
        - type: number
        - type: number
        - type: number
        - type: number
        - type: number
        title: Distortion
        type: array
      distort:
        default: false
        title: Distort
        type: boolean
      height_m:
        default: 0.6
        exclusiveMinimum: 0
        title: Height M
        type: number
      position_m:
        default:
        - 0.2
        - 0.0
        maxItems: 2
        minItems: 2
        prefixItems:
        - type: number
        - type: number
        title: Position M
        type: array
      calibration:
        anyOf:
        - type: string
        - type: 'null'
        default: null
        description: a camera file of `paperfold calibrate-camera` (any pose); when set it replaces the inline keys above
        title: Calibration
    title: OnlineCameraConfig
    type: object
  OnlineConfig:
    additionalProperties: false
    description: 'The online module (src/paperfold/online/): camera, rendering, perception, closed-loop MPC.'
    properties:
      camera:
        $ref: '#/$defs/OnlineCameraConfig'
        default:
          resolution:
          - 640
          - 480
          fx: 615.0
          fy: 615.0
          cx: 319.5
          cy: 239.5
          distortion:
          - 0.06
          - -0.12
          - 0.0005
          - -0.0004
          - 0.04
          distort: false
          height_m: 0.6
          position_m:
          - 0.2
          - 0.0
          calibration: null
      render:
        $ref: '#/$defs/OnlineRenderConfig'
        default:
          supersample: 4
          noise_sigma: 2.0
          gradient: 0.15
          gradient_deg: 30.0
          vignette: 0.25
          table_bgr:
          - 70
          - 45
          - 20
          paper_bgr:
          - 235
          - 238
          - 240
      perception:
        $ref: '#/$defs/OnlinePerceptionConfig'
        default:
          hsv_lower:
          - 0
          - 0
          - 110
          hsv_upper:
          - 180
          - 80
          - 255
          dark_value: 20.0
          min_area_px: 2000
      mpc:
        $ref: '#/$defs/OnlineMPCConfig'
        default:
          n_parts: 5
          max_start_shift_m: 0.005
          window_margin_m: 0.03
    title: OnlineConfig
    type: object
  OnlineMPCConfig:
    additionalProperties: false
    properties:
      n_parts:
        default: 5
        maximum: 1000
        minimum: 1
        title: N Parts
        type: integer
      max_start_shift_m:
        default: 0.005
        minimum: 0
        title: Max Start Shift M
        type: number
      window_margin_m:
        default: 0.03
        exclusiveMinimum: 0
        title: Window Margin M
        type: number
    title: OnlineMPCConfig
    type: object
  OnlinePerceptionConfig:
    additionalProperties: false
    properties:
      hsv_lower:
        default:
        - 0
        - 0
        - 110
        maxItems: 3
        minItems: 3
        prefixItems:
        - maximum: 255
          minimum: 0
          type: integer
        - maximum: 255
          minimum: 0
          type: integer
        - maximum: 255
          minimum: 0
          type: integer
        title: Hsv Lower
        type: array
      hsv_upper:
        default:
        - 180
        - 80
        - 255
        maxItems: 3
        minItems: 3
        prefixItems:
        - maximum: 255
          minimum: 0
          type: integer
        - maximum: 255
          minimum: 0
          type: integer
        - maximum: 255
          minimum: 0
          type: integer
        title: Hsv Upper
        type: array
      dark_value:
        default: 20.0
        minimum: 0
        title: Dark Value
        type: number
      min_area_px:
        default: 2000
        minimum: 1
        title: Min Area Px
        type: integer
    title: OnlinePerceptionConfig
    type: object
  OnlineRenderConfig:
    additionalProperties: false
    properties:
      supersample:
        default: 4
        maximum: 8
        minimum: 1
        title: Supersample
        type: integer
      noise_sigma:
        default: 2.0
        minimum: 0
        title: Noise Sigma
        type: number
      gradient:
        default: 0.15
        exclusiveMaximum: 1
        minimum: 0
        title: Gradient
        type: number
      gradient_deg:
        default: 30.0
        title: Gradient Deg
        type: number
      vignette:
        default: 0.25
        exclusiveMaximum: 1
        minimum: 0
        title: Vignette
        type: number
      table_bgr:
        default:
        - 70
        - 45
        - 20
        maxItems: 3
        minItems: 3
        prefixItems:
        - maximum: 255
          minimum: 0
          type: integer
        - maximum: 255
          minimum: 0
          type: integer
        - maximum: 255
          minimum: 0
          type: integer
        title: Table Bgr
        type: array
      paper_bgr:
        default:
        - 235
        - 238
        - 240
        maxItems: 3
        minItems: 3
        prefixItems:
        - maximum: 255
          minimum: 0
          type: integer
        - maximum: 255
          minimum: 0
          type: integer
        - maximum: 255
          minimum: 0
          type: integer
        title: Paper Bgr
        type: array
    title: OnlineRenderConfig
    type: object
  PaperConfig:
    additionalProperties: false
    description: A sheet of the experiments (``papers:``).
    properties:
      length:
        description: length along the fold direction [m]
        exclusiveMinimum: 0
        title: Length
        type: number
      width:
        description: width [m]
        exclusiveMinimum: 0
        title: Width
        type: number
      lgb:
        description: gravito-bending length L_gb [m] (paperfold measure-lgb)
        exclusiveMinimum: 0
        title: Lgb
        type: number
      penalty_ls_bar:
        default: 0.958
        description: l_s/L_gb below which cells are penalised [-]
        minimum: 0
        title: Penalty Ls Bar
        type: number
      start_m:
        anyOf:
        - maxItems: 2
          minItems: 2
          prefixItems:
          - type: number
          - type: number
          type: array
        - type: 'null'
        default: null
        description: this paper's own start (x, z) [m]
        title: Start M
      thickness:
        anyOf:
        - exclusiveMinimum: 0
          type: number
        - type: 'null'
        default: null
        description: '[m] the sheet''s thickness (the sheet planner''s bending limit r_min = thickness / (2 yield strain))'
        title: Thickness
      r_min_m:
        anyOf:
        - exclusiveMinimum: 0
          type: number
        - type: 'null'
        default: null
        description: '[m] the sheet planner''s smallest bending radius (null: from thickness and planning.sheet.yield_strain)'
        title: R Min M
    required:
    - length
    - width
    - lgb
    title: PaperConfig
    type: object
  PerturbationSpreadConfig:
    additionalProperties: false
    description: Spreads of a trial's perturbation (paperfold.referee.core.draw_perturbation says where each comes from).
    properties:
      mu_rel:
        default: 0.05
        description: relative sigma of each half's friction [-]
        maximum: 0.5
        minimum: 0
        title: Mu Rel
        type: number
      lgb_rel:
        default: 0.035
        description: relative sigma of the true L_gb vs the planner's [-]
        maximum: 0.2
        minimum: 0
        title: Lgb Rel
        type: number
      jitter_m:
        default: 0.0001
        description: sigma of the gripper's position error per waypoint [m]
        minimum: 0
        title: Jitter M
        type: number
      jitter_deg:
        default: 0.2
        description: sigma of the gripper's angle error per waypoint [deg]
        minimum: 0
        title: Jitter Deg
        type: number
    title: PerturbationSpreadConfig
    type: object
  PlanningConfig:
    additionalProperties: false
    description: Planning over the neural force manifold (docs/design.md section 4).
    properties:
      delta_m:
        default: 0.002
        description: cell size [m]
        minimum: 0.0001
        title: Delta M
        type: number
      start_m:
        default:
        - 0.01
        - 0.03
        description: start (x, z) [m]
        maxItems: 2
        minItems: 2
        prefixItems:
        - type: number
        - type: number
        title: Start M
        type: array
      goal_offset_m:
        default:
        - 0.01
        - 0.03
        description: goal = (C - [0], [1]) [m]
        maxItems: 2
        minItems: 2
        prefixItems:
        - type: number
        - type: number
        title: Goal Offset M
        type: array
      n_points:
        default: 240
        maximum: 100000
        minimum: 2
        title: N Points
        type: integer
      mu_s:
        default: 0.12
        description: the table's static friction
        minimum: 0
        title: Mu S
        type: number
      grid_spacing_bar:
        default: 0.01
        description: tabulation spacing of the network [L_gb]
        minimum: 0.001
        title: Grid Spacing Bar
        type: number
      search:
        default: dijkstra
        enum:
        - dijkstra
        - ucs
        title: Search
        type: string
      height_penalty:
        $ref: '#/$defs/HeightPenaltyConfig'
        default:
          z_min_m: 0.0
          weight: 0.0
      snap_start:
        default: true
        description: a start in the penalty region or outside W moves to the nearest valid cell centre of the trained network
          (logged)
        title: Snap Start
        type: boolean
      length_margin_m:
        default: 0.01
        description: 'the plan keeps l_s <= l - this [m]: a flat part on the table, which the network''s model assumes'
        minimum: 0
        title: Length Margin M
        type: number
      scenarios:
        default:
        - A4_0.25
        - A4_half
        - US_0.20
        - US_half
        - CB_0.20
        - CB_half
        - OR_0.30
        description: the trajectories `rule all` builds
        items:
          type: string
        title: Scenarios
        type: array
      lgb_sweep:
        $ref: '#/$defs/LgbSweepConfig'
        default:
          paper: A4
          crease: '0.25'
          lgb_m:
          - 0.03
          - 0.04
          - 0.048
          - 0.06
          - 0.075
      sheet:
        $ref: '#/$defs/SheetPlanningConfig'
        default:
          margin: 0.02
          yield_strain: 0.005
          goal_z_m:
          - 0.01
          - 0.15
          step_weight: 0.01
          spacing_bar: 0.01
          flip_radius_bar: 1.5
          flip_ls_fraction:
          - 0.5
          - 0.6
          - 0.7
          - 0.8
          - 0.9
          flip_spacing_bar: 0.1
          flip_demand_cap: 1.0
          standup_max_length_bar: 3.0
          standup_ls_fraction: 0.93
          standup_height_fraction: 0.9
          standup_alpha: 1.55
          standup_entry_demand: 0.05
    title: PlanningConfig
    type: object
  RobotConfig:
    additionalProperties: false
    description: 'Where the paper frame sits in the robot''s base frame: ``p_base = R p_paper + base_position``; the jaw;
      the

      sheet''s friction on itself.


      ``mu_pp`` is the paper-on-paper friction coefficient of the simulated sheet''s self-contact (one layer resting on

      another, paperfold.rod.selfcontact; null: the layers pass through each other). Paper-on-paper static friction is

      measured by the inclined-plane and horizontal-plane methods of TAPPI T 815 and ISO 15359; office and copy

      papers typically give 0.4-0.7. The default 0.5 is such a typical value, assumed, not measured for the papers of

      the experiments (the paper reports none).'
    properties:
      jaw:
        $ref: '#/$defs/JawConfig'
        default:
          depth_m: 0.02
          clearance_m: 0.002
      mu_pp:
        anyOf:
        - minimum: 0
          type: number
        - type: 'null'
        default: 0.5
        description: 'paper-on-paper friction of the sheet''s self-contact (null: none)'
        title: Mu Pp
      base_position:
        default:
        - 0.45
        - 0.0
        - 0.0
        description: '[m]'
        maxItems: 3
        minItems: 3
        prefixItems:
        - type: number
        - type: number
        - type: number
        title: Base Position
        type: array
      base_rotation_deg:
        default:
        - 0.0
        - 0.0
        - 0.0
        description: extrinsic Euler [deg]
        maxItems: 3
        minItems: 3
        prefixItems:
        - type: number
        - type: number
        - type: number
        title: Base Rotation Deg
        type: array
      euler_order:
        default: xyz
        pattern: ^[xyzXYZ]{3}$
        title: Euler Order
        type: string
    title: RobotConfig
    type: object
  RodConfig:
    additionalProperties: false
    properties:
      n_edges:
        default: 100
        description: DER edges of a rod
        maximum: 100000
        minimum: 10
        title: N Edges
        type: integer
    title: RodConfig
    type: object
  SamplingConfig:
    additionalProperties: false
    description: 'Force-manifold samples: one family per l_s of ls_min:ls_step:ls_max, in nondimensional units.'
    properties:
      ls_min:
        default: 0.3
        exclusiveMinimum: 0
        title: Ls Min
        type: number
      ls_max:
        default: 6.84
        exclusiveMinimum: 0
        maximum: 6.84
        title: Ls Max
        type: number
      ls_step:
        default: 0.05
        minimum: 0.001
        title: Ls Step
        type: number
      step:
        default: 0.06
        description: spacing of samples along a family [L_gb]
        maximum: 0.5
        minimum: 0.001
        title: Step
        type: number
      dl:
        default: 0.0125
        description: DER edge length [L_gb]
        maximum: 0.1
        minimum: 0.0001
        title: Dl
        type: number
      min_edges:
        default: 80
        maximum: 100000
        minimum: 8
        title: Min Edges
        type: integer
      n_shards:
        default: 8
        maximum: 1000
        minimum: 1
        title: N Shards
        type: integer
    title: SamplingConfig
    type: object
  SheetPlanningConfig:
    additionalProperties: false
    description: 'The sheet planner (``paperfold plan --objective sheet``, docs/planning.md): the whole sheet''s friction
      demand,

      from the flat grasp, the peak demand minimised first.'
    properties:
      margin:
        default: 0.02
        description: the plan's peak demand should stay this far below planning.mu_s
        minimum: 0
        title: Margin
        type: number
      yield_strain:
        default: 0.005
        description: 'surface strain of the sheet''s elastic limit: r_min = thickness / (2 yield_strain)'
        exclusiveMaximum: 1
        exclusiveMinimum: 0
        title: Yield Strain
        type: number
      goal_z_m:
        default:
        - 0.01
        - 0.15
        description: '[m] the goal height range above the crease line'
        maxItems: 2
        minItems: 2
        prefixItems:
        - type: number
        - type: number
        title: Goal Z M
        type: array
      step_weight:
        default: 0.01
        description: the sum stage's cost of a cell entered, beside its demand
        minimum: 0
        title: Step Weight
        type: number
      spacing_bar:
        default: 0.01
        description: tabulation spacing of the dataset's fields [L_gb]
        minimum: 0.001
        title: Spacing Bar
        type: number
      flip_radius_bar:
        default: 1.5
        description: '[L_gb] a flip''s entry lies this near the grasp (0: no flip, the lift curve only)'
        minimum: 0
        title: Flip Radius Bar
        type: number
      flip_ls_fraction:
        default:
        - 0.5
        - 0.6
        - 0.7
        - 0.8
        - 0.9
        description: 'where on the lift curve a flip may start: l_s as a share of the sheet''s limit (each one solved by the
          DER, once per paper: rule sheet_liftoff)'
        items:
          type: number
        title: Flip Ls Fraction
        type: array
      flip_spacing_bar:
        default: 0.1
        description: '[L_gb] the lattice of the flips'' entries (each start x each entry is one DER solve of the lift-off
          library)'
        minimum: 0.001
        title: Flip Spacing Bar
        type: number
      flip_demand_cap:
        default: 1.0
        description: a flip's move is abandoned where its demand passes this (no table the planner serves has mu_s near 1)
        exclusiveMinimum: 0
        title: Flip Demand Cap
        type: number
      standup_max_length_bar:
        default: 3.0
        description: '[L_gb] a paper no longer than this gets stand-ups in its lift-off library (a sheet a few L_gb long stands
          on its far edge like a plank; a longer one folds over under its own weight, and its flips serve it); 0: none'
        minimum: 0
        title: Standup Max Length Bar
        type: number
      standup_ls_fraction:
        default: 0.93
        description: the stand-up leaves the lift curve at l_s = this share of the sheet's limit
        exclusiveMinimum: 0
        maximum: 1
        title: Standup Ls Fraction
        type: number
      standup_height_fraction:
        default: 0.9
        description: 'the stand''s grip height: this share of the sheet''s length'
        exclusiveMinimum: 0
        maximum: 1
        title: Standup Height Fraction
        type: number
      standup_alpha:
        default: 1.55
        description: '[rad] the stand''s grip angle (pi/2: the sheet leaves the grip straight down)'
        exclusiveMaximum: 3.1416
        exclusiveMinimum: 0
        title: Standup Alpha
        type: number
      standup_entry_demand:
        default: 0.05
        description: a stand-up enters the dataset's manifold at each point of the flip lattice where its D is at most this
          (where the sheet needs hardly any horizontal force)
        exclusiveMinimum: 0
        title: Standup Entry Demand
        type: number
    title: SheetPlanningConfig
    type: object
  SheetResolutionConfig:
    additionalProperties: false
    description: The simulated sheet's rod (paperfold.rod.sheet.SheetSpec); null = the simulator's own default.
    properties:
      min_edges:
        anyOf:
        - maximum: 100000
          minimum: 4
          type: integer
        - type: 'null'
        default: null
        description: at least this many edges (simulator default 100)
        title: Min Edges
      max_edge_m:
        anyOf:
        - minimum: 1.0e-05
          type: number
        - type: 'null'
        default: null
        description: edges no longer than this [m] (default 0.002)
        title: Max Edge M
    title: SheetResolutionConfig
    type: object
  SimulationConfig:
    additionalProperties: false
    description: The paper the force-manifold simulation stands for.
    properties:
      lgb:
        default: 0.0365
        description: L_gb of the dimensional columns [m]
        exclusiveMinimum: 0
        title: Lgb
        type: number
      thickness:
        default: 0.0001
        description: '[m]; sets k_s / (rho g A L_gb) = 24 (L_gb / h)^2'
        exclusiveMinimum: 0
        title: Thickness
        type: number
      density:
        default: 800.0
        description: '[kg/m^3]'
        exclusiveMinimum: 0
        title: Density
        type: number
      width:
        default: 0.21
        description: '[m]'
        exclusiveMinimum: 0
        title: Width
        type: number
    title: SimulationConfig
    type: object
  SimulatorStepConfig:
    additionalProperties: false
    description: Load stepping of the simulated robot (paperfold.rod.sheet_simulator.SheetSimulator); null = its default.
    properties:
      max_step:
        anyOf:
        - minimum: 1.0e-05
          type: number
        - type: 'null'
        default: null
        description: longest gripper step [L_gb] (default 0.05)
        title: Max Step
      max_turn:
        anyOf:
        - minimum: 1.0e-05
          type: number
        - type: 'null'
        default: null
        description: largest grip turn per step [rad] (default 3 deg)
        title: Max Turn
      snap_jump:
        anyOf:
        - exclusiveMinimum: 0
          type: number
        - type: 'null'
        default: null
        description: node jump that triggers bisection [L_gb] (default 0.1)
        title: Snap Jump
      max_bisections:
        anyOf:
        - maximum: 30
          minimum: 0
          type: integer
        - type: 'null'
        default: null
        description: step bisections before giving up (default 6)
        title: Max Bisections
    title: SimulatorStepConfig
    type: object
  TrainingConfig:
    additionalProperties: false
    description: The training of the neural force manifold (paperfold.nfm.train; the network of paper Sec. IV-B).
    properties:
      seed:
        default: 0
        title: Seed
        type: integer
      hidden:
        default:
        - 192
        - 192
        - 192
        description: hidden layer widths
        items:
          maximum: 4096
          minimum: 1
          type: integer
        maxItems: 16
        minItems: 1
        title: Hidden
        type: array
      activation:
        default: silu
        enum:
        - relu
        - silu
        - tanh
        - gelu
        title: Activation
        type: string
      features:
        default: cartesian
        description: 'inputs: x_bar, z_bar (cartesian), and r_bar, theta about the origin (polar)'
        enum:
        - cartesian
        - polar
        title: Features
        type: string
      val_fraction:
        default: 0.2
        exclusiveMaximum: 1
        exclusiveMinimum: 0
        title: Val Fraction
        type: number
      batch_start:
        default: 256
        description: the split phase's first mini-batch (doubles up to batch_max)
        maximum: 10000000
        minimum: 1
        title: Batch Start
        type: integer
      batch_max:
        default: 2048
        maximum: 10000000
        minimum: 1
        title: Batch Max
        type: integer
      lr_adam:
        default: 0.003
        description: Adam's peak rate (one-cycle schedule)
        exclusiveMinimum: 0
        title: Lr Adam
        type: number
      epochs:
        default: 250
        description: Adam epochs on the split (train on 80 %, validate on 20 %)
        maximum: 10000000
        minimum: 1
        title: Epochs
        type: integer
      patience:
        default: 250
        description: epochs without a 1 % better validation error end the split phase
        maximum: 10000000
        minimum: 1
        title: Patience
        type: integer
      final_epochs:
        default: 50
        description: 'the phase on the whole dataset: Adam epochs or L-BFGS iterations'
        maximum: 10000000
        minimum: 0
        title: Final Epochs
        type: integer
      final_optimizer:
        default: adam
        description: 'adam: batch_max, rate final_lr cosine-annealed; lbfgs: full-batch, pseudo-Huber loss'
        enum:
        - adam
        - lbfgs
        title: Final Optimizer
        type: string
      final_lr:
        default: 0.0003
        description: the Adam full phase's first rate
        exclusiveMinimum: 0
        title: Final Lr
        type: number
      final_float64:
        default: true
        description: the L-BFGS phase in float64
        title: Final Float64
        type: boolean
      lbfgs_history:
        default: 50
        description: L-BFGS memory (pairs of steps)
        maximum: 1000
        minimum: 1
        title: Lbfgs History
        type: integer
      huber_delta:
        default: 0.1
        description: 'L-BFGS loss: pseudo-Huber scale, in tolerance units'
        exclusiveMinimum: 0
        title: Huber Delta
        type: number
      threads:
        default: 1
        description: torch threads (the weights depend on the count)
        maximum: 1024
        minimum: 1
        title: Threads
        type: integer
      tolerance:
        default:
        - 0.0015
        - 0.001
        - 0.005
        - 0.006
        description: accuracy targets of psi [rad], alpha [rad], ls_bar, fn_log = log(1 + fn_bar) (a relative error of 1 +
          F_n)
        maxItems: 4
        minItems: 4
        prefixItems:
        - type: number
        - type: number
        - type: number
        - type: number
        title: Tolerance
        type: array
    title: TrainingConfig
    type: object
  VerificationConfig:
    additionalProperties: false
    description: Physics re-check of every trajectory (rule verify_trajectory, `paperfold verify`).
    properties:
      points:
        default: 16
        description: DER re-solves (simulate-point) along each trajectory
        maximum: 100000
        minimum: 2
        title: Points
        type: integer
    title: VerificationConfig
    type: object
additionalProperties: false
description: 'The whole experiment (``config.yaml``). Add a section: one :class:`Section` class and one field here.'
properties:
  papers:
    additionalProperties:
      $ref: '#/$defs/PaperConfig'
    minProperties: 1
    title: Papers
    type: object
  rod:
    $ref: '#/$defs/RodConfig'
    default:
      n_edges: 100
  calibration:
    $ref: '#/$defs/CalibrationConfig'
    default:
      n_edges: 400
      lbar_min: 0.1
      lbar_max: 10.0
      n_points: 100
  simulation:
    $ref: '#/$defs/SimulationConfig'
    default:
      lgb: 0.0365
      thickness: 0.0001
      density: 800.0
      width: 0.21
  sampling:
    $ref: '#/$defs/SamplingConfig'
    default:
      ls_min: 0.3
      ls_max: 6.84
      ls_step: 0.05
      step: 0.06
      dl: 0.0125
      min_edges: 80
      n_shards: 8
  evaluation:
    $ref: '#/$defs/EvaluationConfig'
    default:
      holdout_every: 4
  training:
    $ref: '#/$defs/TrainingConfig'
    default:
      seed: 0
      hidden:
      - 192
      - 192
      - 192
      activation: silu
      features: cartesian
      val_fraction: 0.2
      batch_start: 256
      batch_max: 2048
      lr_adam: 0.003
      epochs: 250
      patience: 250
      final_epochs: 50
      final_optimizer: adam
      final_lr: 0.0003
      final_float64: true
      lbfgs_history: 50
      huber_delta: 0.1
      threads: 1
      tolerance:
      - 0.0015
      - 0.001
      - 0.005
      - 0.006
  planning:
    $ref: '#/$defs/PlanningConfig'
    default:
      delta_m: 0.002
      start_m:
      - 0.01
      - 0.03
      goal_offset_m:
      - 0.01
      - 0.03
      n_points: 240
      mu_s: 0.12
      grid_spacing_bar: 0.01
      search: dijkstra
      height_penalty:
        weight: 0.0
        z_min_m: 0.0
      snap_start: true
      length_margin_m: 0.01
      scenarios:
      - A4_0.25
      - A4_half
      - US_0.20
      - US_half
      - CB_0.20
      - CB_half
      - OR_0.30
      lgb_sweep:
        crease: '0.25'
        lgb_m:
        - 0.03
        - 0.04
        - 0.048
        - 0.06
        - 0.075
        paper: A4
      sheet:
        flip_demand_cap: 1.0
        flip_ls_fraction:
        - 0.5
        - 0.6
        - 0.7
        - 0.8
        - 0.9
        flip_radius_bar: 1.5
        flip_spacing_bar: 0.1
        goal_z_m:
        - 0.01
        - 0.15
        margin: 0.02
        spacing_bar: 0.01
        standup_alpha: 1.55
        standup_entry_demand: 0.05
        standup_height_fraction: 0.9
        standup_ls_fraction: 0.93
        standup_max_length_bar: 3.0
        step_weight: 0.01
        yield_strain: 0.005
  robot:
    $ref: '#/$defs/RobotConfig'
    default:
      jaw:
        clearance_m: 0.002
        depth_m: 0.02
      mu_pp: 0.5
      base_position:
      - 0.45
      - 0.0
      - 0.0
      base_rotation_deg:
      - 0.0
      - 0.0
      - 0.0
      euler_order: xyz
  verification:
    $ref: '#/$defs/VerificationConfig'
    default:
      points: 16
  experiments:
    $ref: '#/$defs/ExperimentsConfig'
    default:
      trials: 10
      seed: 0
      methods:
      - intuitive
      - sota
      - nfm_open
      - closed_loop
      - sheet_open
      - sheet_closed
      scenarios: null
      narrow:
      - camera_height_m: 0.45
        crease: half
        name: A4n
        paper: A4
        width: 0.025
      - camera_height_m: 0.45
        crease: half
        name: CBn
        paper: CB
        width: 0.025
      mu_s: 0.12
      mu_k: 0.12
      spread:
        jitter_deg: 0.2
        jitter_m: 0.0001
        lgb_rel: 0.035
        mu_rel: 0.05
      resolution:
        max_edge_m: null
        min_edges: null
      simulator:
        max_bisections: null
        max_step: null
        max_turn: null
        snap_jump: null
      figure_instants: 5
      friction_sweep:
      - 0.08
      - 0.12
      - 0.18
      - 0.25
      - 0.35
      input_perturbation_rel: 0.0
      sensitivity_rel: 1.0e-12
  online:
    $ref: '#/$defs/OnlineConfig'
    default:
      camera:
        calibration: null
        cx: 319.5
        cy: 239.5
        distort: false
        distortion:
        - 0.06
        - -0.12
        - 0.0005
        - -0.0004
        - 0.04
        fx: 615.0
        fy: 615.0
        height_m: 0.6
        position_m:
        - 0.2
        - 0.0
        resolution:
        - 640
        - 480
      render:
        gradient: 0.15
        gradient_deg: 30.0
        noise_sigma: 2.0
        paper_bgr:
        - 235
        - 238
        - 240
        supersample: 4
        table_bgr:
        - 70
        - 45
        - 20
        vignette: 0.25
      perception:
        dark_value: 20.0
        hsv_lower:
        - 0
        - 0
        - 110
        hsv_upper:
        - 180
        - 80
        - 255
        min_area_px: 2000
      mpc:
        max_start_shift_m: 0.005
        n_parts: 5
        window_margin_m: 0.03
title: Config
type: object
