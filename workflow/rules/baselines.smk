# The paper's baselines through the planner's trajectory format, and the offline-time table (paper Table I).
# results/trajectories/{paper}_{crease}_{method}.csv (+ .json): method intuitive (half circle) or sota (Petrik
# et al.); a method that cannot fold a scenario leaves a header-only CSV and a sidecar with "status": "failed".
# The planner's own {paper}_{crease}.csv comes from plan.smk: its `crease` cannot contain "_", so the two
# output patterns never match the same file.


rule baseline_trajectory:
    output:
        trajectory="results/trajectories/{paper}_{crease}_{method}.csv",
        sidecar="results/trajectories/{paper}_{crease}_{method}.json",
    # the baselines' methods: narrower than the global `method` (the experiment grid's), so that a sheet plan
    # ({paper}_{crease}_sheet.csv) is not taken for a baseline's
    wildcard_constraints:
        method=r"intuitive|sota",
    params:
        wildcards=job_wildcards,
        papers=paper_entry,
        planning=planner_settings(),
        robot=robot_frame(),
        code=stage_code("baseline_trajectory"),
    # versioned in the output store (SNAKEMAKE_OUTPUT_CACHE, ./store by default): see docs/provenance.md
    cache: True
    log:
        "results/logs/baselines/{paper}_{crease}_{method}.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=15,
    script:
        "../scripts/baseline_trajectory.py"


rule offline_times:
    input:
        model="results/model/nfm.pt",
        grid="results/model/manifold_grid.npz",
        sheet_manifold="results/dataset/sheet_manifold.npz",
        liftoff=sorted({f"results/planning/{s.split('_')[0]}_liftoff.npz" for s in config["planning"]["scenarios"]}),
    output:
        table="results/tables/offline_times.md",
        csv=report("results/tables/offline_times.csv", caption="../report/offline_times.rst", category="Tables"),
    params:
        papers=config["papers"],
        planning=config["planning"],
        jaw=config["robot"]["jaw"],
        code=stage_code("offline_times"),
    log:
        "results/logs/tables/offline_times.log",
    # all the cores snakemake has, so no other job runs beside the timings; the timing itself uses one thread
    threads: workflow.cores
    resources:
        mem_mb=3000,
        runtime=20,
    script:
        "../scripts/offline_times.py"


rule method_figure:
    input:
        model="results/model/nfm.pt",
        nfm="results/trajectories/{paper}_{crease}.csv",
        sota="results/trajectories/{paper}_{crease}_sota.csv",
        intuitive="results/trajectories/{paper}_{crease}_intuitive.csv",
    output:
        figure=report("results/figures/methods/{paper}_{crease}.png", caption="../report/method_figure.rst", category="Baselines"),
    params:
        mu_s=config["planning"]["mu_s"],
        code=stage_code("method_figure"),
    log:
        "results/logs/baselines/{paper}_{crease}_figure.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    script:
        "../scripts/method_figure.py"
