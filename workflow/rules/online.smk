# The closed loop of the online module (src/paperfold/online/, paper Sec. V-C, Algorithm 2) on the simulated
# robot and camera: open against closed loop per scenario, unperturbed and one seeded trial (the draw of
# `paperfold fold --seed {seed}`), and the figure of the sliding and the fold error per feedback step.
# Not part of `all` (the cardboard trials take minutes): `snakemake -j2 closed_loop_figures`.


# the table's friction of the experiments (config experiments.mu_s/mu_k; the config model fills in the defaults)
ONLINE_FRICTION = {"mu_s": float(config["experiments"]["mu_s"]), "mu_k": float(config["experiments"]["mu_k"])}


rule closed_loop_figure:
    input:
        unpack(camera_inputs),  # online.camera.calibration's file, where one is set
        model="results/model/nfm.pt",
        grid="results/model/manifold_grid.npz",
        trajectory="results/trajectories/{paper}_{crease}.csv",
    output:
        figure=report("results/figures/closed_loop/{paper}_{crease}.png", caption="../report/closed_loop_figure.rst", category="Online", subcategory="Closed loop"),
        trials="results/figures/closed_loop/{paper}_{crease}.json",
    params:
        scenario=job_wildcards,
        papers=paper_entry,
        planning=planner_settings(),
        online=config["online"],
        friction=ONLINE_FRICTION,
        seed=0,
        model_code=stage_code("train_nfm"),
        code=stage_code("closed_loop_figure"),
    log:
        "results/logs/online/{paper}_{crease}.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    script:
        "../scripts/closed_loop_figure.py"


rule closed_loop_figures:
    input:
        closed_loop_outputs(),
