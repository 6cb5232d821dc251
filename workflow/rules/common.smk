# Helpers shared by the rules: the wildcards' patterns, the code versions (so that edits in src/paperfold rerun what
# they shape), each job's params (only the config values that shape its output) and the workflow's final outputs.
from pathlib import Path

from paperfold.provenance import code_version, script_code_version
from paperfold.experiments.grid import PLUGIN_MODULES, get_method
from paperfold.planning.scenarios import PlanningSettings, experiment_scenario

#: a paper's name and a crease (`half` or C in metres): a scenario is {paper}_{crease}. Of ASCII names these accept
#: what paperfold.config's SCENARIO_PATTERN accepts; `\d` also takes other scripts' digits (Python's re), which no
#: config can name
PAPER = r"[A-Za-z0-9]+"
CREASE = r"half|\d*\.?\d+"
SCENARIO = rf"{PAPER}_({CREASE})"


# one set of patterns for every rule: a {paper}_{crease} output never matches a baseline's or a sheet plan's file
# (`crease` holds no "_"), and a trajectory's {name} is a scenario with the suffix of its planner
wildcard_constraints:
    paper=PAPER,
    crease=CREASE,
    scenario=SCENARIO,
    name=rf"{SCENARIO}(_intuitive|_sota|_sheet)?",
    method=r"[a-z_]+",
    shard=r"shard_\d{3}",


#: the whole package's code version (for a rule whose code cannot be told apart; prefer stage_code)
CODE_VERSION = code_version()


def stage_code(script):
    """The code version of what the workflow script ``script`` runs: a hash of only the ``paperfold`` modules
    it imports, transitively (paperfold.provenance.module_closure). An edit of a figure module changes the
    figure rules' version and nothing upstream, so no shard or training job reruns."""
    return script_code_version(Path(workflow.basedir) / "workflow" / "scripts" / f"{script}.py")


def job_wildcards(wildcards):
    """A job's wildcards as a param. The output store keys a job by its script, params and inputs, not by its
    wildcards. A cached rule (``cache`` set to True) whose output depends on a wildcard must carry it in its
    params, or two of its jobs (A4_half, CB_half) would share one version."""
    return dict(wildcards.items())


def shard_ids():
    """Shard names of the config's sampling grid: shard_000, shard_001, ..."""
    return [f"shard_{i:03d}" for i in range(config["sampling"]["n_shards"])]


def shard_index(wildcards):
    return int(wildcards.shard.split("_")[1])


def penalty_levels():
    """The l_s penalty thresholds of the config's papers, labelled by the papers that use each."""
    levels = {}
    for name, p in config["papers"].items():
        levels.setdefault(float(p["penalty_ls_bar"]), []).append(name)  # filled in by paperfold.config
    return {", ".join(names): thr for thr, names in sorted(levels.items())}


def scenario_names():
    """The scenarios of the config (planning.scenarios): {paper}_{crease}."""
    return list(config["planning"]["scenarios"])


def half_fold_scenarios():
    """The config's half-fold scenarios (crease `half`), in the config's order."""
    return [s for s in scenario_names() if s.split("_", 1)[1] == "half"]


def verification_reports():
    """One physics re-check per trajectory: every scenario, the planner, both baselines and the sheet planner."""
    return [f"results/verification/{s}{m}.json" for s in scenario_names()
            for m in ("", "_intuitive", "_sota", "_sheet")]

def prediction_plans():
    """(scenario, trajectory) of the sliding prediction table: the paper's plan and the sheet plan of every scenario."""
    return [(s, f"results/trajectories/{s}{m}.csv") for s in config["planning"]["scenarios"] for m in ("", "_sheet")]


def narrow_strips():
    """The config's narrow strips (a default strip whose paper the config does not have is left out)."""
    return [n for n in config["experiments"]["narrow"] if n["paper"] in config["papers"]]


def experiment_scenarios():
    """The grid's scenarios: the config's (experiments.scenarios, else planning.scenarios), then the strips."""
    ex = config["experiments"]
    base = list(ex["scenarios"] or config["planning"]["scenarios"])
    return base + [f"{n['name']}_{n['crease']}" for n in narrow_strips()]


def experiment_base_scenarios():
    """The grid's scenarios that are papers of their own (the execution figures; a strip folds like its paper)."""
    ex = config["experiments"]
    return list(ex["scenarios"] or config["planning"]["scenarios"])


def experiment_spec(name):
    """The grid's scenario ``name`` (a paper's, or a narrow strip's), as the plan stage planned it."""
    return experiment_scenario(name, config["papers"], narrow_strips(), PlanningSettings.from_dict(config["planning"]))


def experiment_inputs(wildcards):
    """The trajectory (and sidecar) a job executes, and its method's further inputs."""
    m = get_method(wildcards.method)
    plan = experiment_spec(wildcards.scenario).plan
    traj = str(m.trajectory_path(plan))
    cam = camera_inputs(wildcards) if "online" in m.config_sections else {}
    return {"trajectory": traj, "sidecar": traj[: -len(".csv")] + ".json", **m.input_paths(plan), **cam}


def camera_inputs(wildcards=None):
    """The calibrated camera file (online.camera.calibration), an input of the jobs that use the camera, so a new
    calibration reruns them; none for the inline straight-down camera."""
    path = (config["online"].get("camera") or {}).get("calibration")
    return {"camera": str(path)} if path else {}


def experiment_shards():
    return [f"results/experiments/shards/{s}/{m}.parquet" for s in experiment_scenarios()
            for m in config["experiments"]["methods"]]


def execution_figure_inputs(wildcards):
    out = {}
    for m in config["experiments"]["methods"]:
        meth = get_method(m)
        if meth.open_loop:  # a side view is the open-loop execution of a trajectory file
            out[m] = str(meth.trajectory_path(experiment_spec(wildcards.scenario).plan))
    return out


#: the keys of `experiments` that shape a trial's row (not which scenarios or methods the grid lists, nor figures)
TRIAL_KEYS = ("trials", "seed", "mu_s", "mu_k", "spread", "resolution", "simulator", "input_perturbation_rel",
              "sensitivity_rel")


def trial_settings():
    """The trial-shaping keys of `experiments`, and the gripper jaw's depth (robot.jaw) every execution checks."""
    return {k: config["experiments"][k] for k in TRIAL_KEYS} | {"jaw_depth_m": config["robot"]["jaw"]["depth_m"],
                                                                "mu_pp": config["robot"]["mu_pp"]}


def sensitivity_settings():
    """The trial settings of the grid_sensitivity rule's second grid: the grid's, nudged by experiments.sensitivity_rel."""
    return trial_settings() | {"input_perturbation_rel": config["experiments"]["sensitivity_rel"]}


def sensitivity_shards():
    return [f"results/experiments/sensitivity/{s}/{m}.parquet" for s in experiment_scenarios()
            for m in config["experiments"]["methods"]]


def method_code(wildcards):
    """The code version of a plug-in method's module (the closed loop's, and what it
    imports), which the trial script imports only by name: without it an edit of the MPC would rerun nothing."""
    plugin = PLUGIN_MODULES.get(wildcards.method)
    return code_version(plugin) if plugin else ""


def method_config(wildcards):
    """The config sections a method's runner reads (paperfold.experiments.grid.Method.config_sections)."""
    return {k: config[k] for k in get_method(wildcards.method).config_sections}


def friction_methods():
    """The grid's open-loop methods (a trajectory file executed as it is)."""
    return [m for m in config["experiments"]["methods"] if get_method(m).open_loop]


def friction_inputs(wildcards):
    plan = experiment_spec(wildcards.scenario).plan
    out = {}
    for m in friction_methods():
        traj = str(get_method(m).trajectory_path(plan))
        out[m] = traj
        out[f"{m}_sidecar"] = traj[: -len(".csv")] + ".json"
    return out


def referee_scenarios():
    """The grid's base scenarios of rectangles (the 3D strip meshes no diagonal square)."""
    return [s for s in experiment_base_scenarios() if experiment_spec(s).profile == "uniform"]


def width3d_scenarios():
    """The 3D width study's scenarios: each narrow strip and the paper it is cut from, at the strip's crease
    (A4n_half, A4_half, CBn_half, CB_half)."""
    out = []
    for n in narrow_strips():
        for s in (f"{n['name']}_{n['crease']}", f"{n['paper']}_{n['crease']}"):
            if s not in out:
                out.append(s)
    return out


def width3d_shards():
    return [f"results/experiments/width3d/{s}/{m}.parquet" for s in width3d_scenarios() for m in friction_methods()]


# -- params: the config values that shape one job's output, so that an edit reruns only the jobs it shapes ----------
#: the keys of `planning` the planner's settings read (paperfold.planning.scenarios.PlanningSettings): not which
#: scenarios the workflow plans, nor the figures' sweep, nor the sheet planner's own keys
PLANNER_KEYS = ("delta_m", "start_m", "goal_offset_m", "n_points", "mu_s", "grid_spacing_bar", "search",
                "height_penalty", "length_margin_m", "snap_start")

#: the keys of `robot` that place the paper frame in the robot's base frame (paperfold.trajectory.RobotFrame)
FRAME_KEYS = ("base_position", "base_rotation_deg", "euler_order")


def paper_entry(wildcards):
    """The job's paper (wildcard ``paper``) as ``{name: its config entry}``: a plan of one paper reads no other."""
    return {wildcards.paper: config["papers"][wildcards.paper]}


def planner_settings(*extra):
    """The planner's keys of `planning` (PLANNER_KEYS), and the keys ``extra`` of it (``"sheet"``)."""
    return {k: config["planning"][k] for k in (*PLANNER_KEYS, *extra)}


def robot_frame(*extra):
    """The robot frame's keys of `robot` (FRAME_KEYS), and the keys ``extra`` of it (``"jaw"``)."""
    return {k: config["robot"][k] for k in (*FRAME_KEYS, *extra)}


def sweep_paper():
    """The paper of the L_gb sweep figure (planning.lgb_sweep.paper), as ``{name: its config entry}``."""
    name = config["planning"]["lgb_sweep"]["paper"]
    return {name: config["papers"][name]}


# -- the final outputs ----------------------------------------------------------------------------------------------
def final_outputs():
    """The files of the target `all`: every stage's outputs for the config's scenarios (`make run TARGET=all`)."""
    scenarios = scenario_names()
    return [
        "results/calibration/lgb_curve.parquet",
        "results/figures/lgb_calibration.png",
        "results/dataset/nfm_dataset.parquet",
        "results/figures/dataset_coverage.png",
        "results/dataset/workspace.json",
        "results/figures/workspace.png",
        "results/model/nfm.pt",
        "results/model/accuracy.json",
        "results/figures/force_manifold.png",
        "results/figures/alpha_manifold.png",
        "results/figures/nfm_loss.png",
        *expand("results/trajectories/{s}.csv", s=scenarios),
        *expand("results/figures/trajectories/{s}.png", s=scenarios),
        "results/figures/trajectories_half_manifolds.png",
        "results/figures/trajectories_lgb_sweep.png",
        *expand("results/trajectories/{s}_{m}.csv", s=scenarios, m=["intuitive", "sota"]),
        *expand("results/trajectories/{s}_sheet.csv", s=scenarios),
        "results/tables/sliding_prediction.md",
        "results/tables/sliding_prediction.csv",
        *expand("results/figures/methods/{s}.png", s=scenarios),
        "results/tables/offline_times.md",
        "results/tables/offline_times.csv",
        "results/tables/path_verification.md",
        "results/tables/path_verification.csv",
        *experiment_outputs(),
    ]


def experiment_outputs():
    """The files of the target `experiments`, the grid's trials, tables and figures, and the friction report."""
    return [
        "results/experiments/trials.parquet",
        "results/tables/fold_results.md",
        "results/tables/fold_results.csv",
        "results/tables/width_study.md",
        "results/tables/width_study.csv",
        "results/figures/fold_boxplots.png",
        *expand("results/figures/executions/{s}.png", s=experiment_base_scenarios()),
        "results/tables/friction_sensitivity.md",
    ]


def closed_loop_outputs():
    """The files of the target `closed_loop_figures`, the closed loop's figure of every scenario."""
    return expand("results/figures/closed_loop/{s}.png", s=scenario_names())
