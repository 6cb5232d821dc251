# Trajectories over the neural force manifold, one per {paper}_{crease} (docs/design.md section 4), and figures.


rule manifold_grid:
    input:
        model="results/model/nfm.pt",
    output:
        grid="results/model/manifold_grid.npz",
        prov="results/model/manifold_grid.prov.json",
    params:
        spacing=config["planning"]["grid_spacing_bar"],
        model_code=stage_code("train_nfm"),
        code=stage_code("manifold_grid"),
    # versioned in the output store (SNAKEMAKE_OUTPUT_CACHE, ./store by default): see docs/provenance.md
    cache: True
    log:
        "results/logs/manifold_grid.log",
    threads: 2
    resources:
        mem_mb=3000,
        runtime=10,
    script:
        "../scripts/manifold_grid.py"


rule plan_trajectory:
    input:
        model="results/model/nfm.pt",
        grid="results/model/manifold_grid.npz",
    output:
        trajectory="results/trajectories/{paper}_{crease}.csv",
        sidecar="results/trajectories/{paper}_{crease}.json",
    params:
        wildcards=job_wildcards,
        papers=paper_entry,
        planning=planner_settings(),
        robot=robot_frame(),
        model_code=stage_code("train_nfm"),
        code=stage_code("plan_trajectory"),
    # versioned in the output store (SNAKEMAKE_OUTPUT_CACHE, ./store by default): see docs/provenance.md
    cache: True
    log:
        "results/logs/plan/{paper}_{crease}.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    script:
        "../scripts/plan_trajectory.py"


rule trajectory_figure:
    input:
        model="results/model/nfm.pt",
        grid="results/model/manifold_grid.npz",
        trajectory="results/trajectories/{paper}_{crease}.csv",
    output:
        figure=report("results/figures/trajectories/{paper}_{crease}.png", caption="../report/trajectory_figure.rst", category="Planning", subcategory="Trajectories"),
    params:
        code=stage_code("trajectory_figure"),
    log:
        "results/logs/plan/{paper}_{crease}_figure.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    script:
        "../scripts/trajectory_figure.py"


rule trajectory_overview:
    input:
        model="results/model/nfm.pt",
        grid="results/model/manifold_grid.npz",
        half=expand("results/trajectories/{s}.csv", s=half_fold_scenarios()),
    output:
        manifolds=report("results/figures/trajectories_half_manifolds.png", caption="../report/half_manifolds.rst", category="Planning"),
        lgb_sweep=report("results/figures/trajectories_lgb_sweep.png", caption="../report/lgb_sweep.rst", category="Planning"),
    params:
        papers=sweep_paper(),
        planning=planner_settings(),
        sweep=config["planning"]["lgb_sweep"],
        code=stage_code("trajectory_overview"),
    log:
        "results/logs/plan/overview.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    script:
        "../scripts/trajectory_overview.py"


# The sheet planner (docs/planning.md): the network's forces tabulated for the whole sheet's friction demand, the lift
# curve from the flat grasp, and one trajectory per scenario, results/trajectories/{paper}_{crease}_sheet.csv.
rule sheet_manifold:
    input:
        dataset="results/dataset/nfm_dataset.parquet",
        workspace="results/dataset/workspace.json",
        model="results/model/nfm.pt",
    output:
        manifold="results/dataset/sheet_manifold.npz",
    params:
        spacing=config["planning"]["sheet"]["spacing_bar"],
        model_code=stage_code("train_nfm"),
        code=stage_code("sheet_manifold"),
    log:
        "results/logs/sheet_manifold.log",
    threads: 1
    resources:
        mem_mb=3000,
        runtime=10,
    script:
        "../scripts/sheet_manifold.py"


# Per paper, not per crease: every flip of the sheet planner, and a short sheet's stand-ups, solved by the whole
# sheet's DER (one to six minutes per paper), which the planner reads as departures (paperfold.planning.liftoff).
rule sheet_liftoff:
    input:
        manifold="results/dataset/sheet_manifold.npz",
    output:
        library="results/planning/{paper}_liftoff.npz",
    params:
        wildcards=job_wildcards,
        papers=paper_entry,
        planning=planner_settings("sheet"),
        jaw=config["robot"]["jaw"],
        code=stage_code("sheet_liftoff"),
    # versioned in the output store (SNAKEMAKE_OUTPUT_CACHE, ./store by default): see docs/provenance.md
    cache: True
    log:
        "results/logs/plan/{paper}_liftoff.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    script:
        "../scripts/sheet_liftoff.py"


rule plan_sheet_trajectory:
    input:
        manifold="results/dataset/sheet_manifold.npz",
        library="results/planning/{paper}_liftoff.npz",
    output:
        trajectory="results/trajectories/{paper}_{crease}_sheet.csv",
        sidecar="results/trajectories/{paper}_{crease}_sheet.json",
    params:
        wildcards=job_wildcards,
        papers=paper_entry,
        planning=planner_settings("sheet"),
        robot=robot_frame("jaw"),
        code=stage_code("plan_sheet_trajectory"),
    log:
        "results/logs/plan/{paper}_{crease}_sheet.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    script:
        "../scripts/plan_sheet_trajectory.py"


# Each plan's predicted peak whole-sheet demand beside the sliding the simulated robot measures (docs/planning.md):
# the paper's objective and the sheet objective on every scenario, executed unperturbed.
rule sliding_prediction:
    input:
        manifold="results/dataset/sheet_manifold.npz",
        trajectories=[p for _, p in prediction_plans()],
    output:
        table="results/tables/sliding_prediction.md",
        csv="results/tables/sliding_prediction.csv",
    params:
        scenarios=[s for s, _ in prediction_plans()],
        papers=config["papers"],
        mu_s=config["experiments"]["mu_s"],
        mu_k=config["experiments"]["mu_k"],
        code=stage_code("sliding_prediction"),
    log:
        "results/logs/tables/sliding_prediction.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=60,
    script:
        "../scripts/sliding_prediction.py"
