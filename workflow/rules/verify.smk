# Physics re-checks of every trajectory (planner and baselines): the DER solved again along each path, the
# network's errors there, and the table of all of them (src/paperfold/experiments/verification.py, `paperfold verify`).


rule verify_trajectory:
    input:
        model="results/model/nfm.pt",
        trajectory="results/trajectories/{name}.csv",
    output:
        report="results/verification/{name}.json",
    params:
        points=config["verification"]["points"],
        jaw=config["robot"]["jaw"],
        sampling=config["sampling"],
        simulation=config["simulation"],
        code=stage_code("verify_trajectory"),
    log:
        "results/logs/verification/{name}.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    script:
        "../scripts/verify_trajectory.py"


rule path_verification:
    input:
        reports=verification_reports(),
        accuracy="results/model/accuracy.json",
    output:
        table="results/tables/path_verification.md",
        csv="results/tables/path_verification.csv",
    params:
        code=stage_code("path_verification"),
    log:
        "results/logs/tables/path_verification.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    script:
        "../scripts/path_verification.py"
