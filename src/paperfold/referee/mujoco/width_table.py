"""The table of the width study on both engines (docs/referee3d.md, "The width study in 3D"): the planar grid's
trials and the 3D trials of :mod:`paperfold.referee.mujoco.width`, summarised per paper, width and method beside the
paper's Table II."""

from __future__ import annotations

__all__ = ["width_study_3d", "write_width_study_3d"]


def width_study_3d(planar, mujoco, reference: dict | None = None):
    """Table II's width study with both engines: per paper, width and method of ``mujoco`` (the 3D trial rows)
    the fold length and spin error of the planar grid's trials (``planar``), of the 3D trials and of the paper.
    Returns ``(DataFrame, markdown)``."""
    from paperfold.experiments.tables import _pm, summarise, width_study

    p, _ = width_study(planar, reference)
    q, _ = width_study(mujoco, reference)
    keys = ["paper", "width_cm", "method"]
    q = q[q["n_trials"] > 0]  # the cells the 3D trials ran
    cols = ["n_trials", "n_failed", "n_no_fold", "n_infeasible", "sim_fold_mean_cm", "sim_fold_std_cm",
            "sim_spin_mean_deg", "sim_spin_std_deg"]
    out = p.merge(q[keys + cols], on=keys, how="inner", suffixes=("_planar", "_3d"))
    for df, tag in ((planar, "planar"), (mujoco, "3d")):  # the far edge's sliding over the trials that folded
        sm = summarise(df)[["scenario", "method", "sliding_mean", "sliding_std"]]
        out = out.merge(sm.rename(columns={"sliding_mean": f"sliding_{tag}_mean_m",
                                           "sliding_std": f"sliding_{tag}_std_m"}), on=["scenario", "method"],
                        how="left")
    head = ("| paper | w [cm] | method | 3D trials (failed) | fold planar [cm] | fold 3D [cm] | fold paper [cm] | "
            "spin planar [deg] | spin 3D [deg] | spin paper [deg] | sliding planar [mm] | sliding 3D [mm] |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in out.itertuples():
        ran_s = f"{r.n_trials_3d} ({r.n_failed_3d})"
        if r.n_no_fold_3d or r.n_infeasible_3d:
            ran_s += f": {r.n_no_fold_3d} no fold, {r.n_infeasible_3d} infeasible"
        lines.append(
            f"| {r.paper} | {r.width_cm:g} | {r.label} | {ran_s} | "
            f"{_pm(r.sim_fold_mean_cm_planar, r.sim_fold_std_cm_planar, 1, 2)} | "
            f"{_pm(r.sim_fold_mean_cm_3d, r.sim_fold_std_cm_3d, 1, 2)} | "
            f"{_pm(r.paper_fold_mean_cm, r.paper_fold_std_cm, 1, 2)} | "
            f"{_pm(r.sim_spin_mean_deg_planar, r.sim_spin_std_deg_planar, 1, 2)} | "
            f"{_pm(r.sim_spin_mean_deg_3d, r.sim_spin_std_deg_3d, 1, 2)} | "
            f"{_pm(r.paper_spin_mean_deg, r.paper_spin_std_deg, 1, 2)} | "
            f"{_pm(r.sliding_planar_mean_m, r.sliding_planar_std_m, 1e3, 2)} | "
            f"{_pm(r.sliding_3d_mean_m, r.sliding_3d_std_m, 1e3, 2)} |")
    notes = ["", "- Planar: the grid's trials (results/experiments/trials.parquet). 3D: the same trials (seeds, "
             "frictions per half, true L_gb, jitter) on the MuJoCo sheet of the true width (docs/referee3d.md, "
             "\"The width study in 3D\"). Paper: Choi, Tong et al., IEEE T-ASE 2024, Table II (real robot). "
             "Mean ± sample σ over the trials that folded.",
             "- The closed-loop methods run on the planar engine only; they are not in this table."]
    return out, "\n".join(lines + notes) + "\n"


def write_width_study_3d(planar, mujoco, md_path, csv_path, provenance: dict | None = None):
    """:func:`width_study_3d` as markdown and csv, each written atomically, ``provenance`` in the markdown's last
    line and the csv's sidecar."""
    from paperfold.referee.mujoco.tables import write_md_csv

    out, md = width_study_3d(planar, mujoco)
    write_md_csv(out, md_path, csv_path,
                 "# Influence of the paper's width (Table II) on both engines: planar rod and 3D sheet\n\n" + md,
                 provenance)
    return out
