import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.planning.liftoff import build_liftoff, build_standups, standup_entries
from paperfold.planning.scenarios import PlanningSettings, scenario
from paperfold.planning.sheet import SHEET_CODE, SheetManifold, liftoff_paper, sheet_cells, sheet_limits
from paperfold.provenance import file_sha256, provenance_record, write_sidecar

redirect(snakemake)
planning = dict(snakemake.params.planning)
settings = PlanningSettings.from_dict(planning)
papers = {k: dict(v) for k, v in dict(snakemake.params.papers).items()}
paper = snakemake.wildcards.paper
sheet = dict(planning["sheet"])
# the limits of the paper's half fold: they depend on the paper (length, L_gb, thickness) and the jaw, not the crease
sc = scenario(paper, "half", papers, settings)
lim, info = sheet_limits(sc, papers[paper], sheet, dict(snakemake.params.jaw))
sm = SheetManifold.load(snakemake.input.manifold)
lib = build_liftoff(sm, lim, liftoff_paper(sc, papers[paper]), radius_bar=float(sheet["flip_radius_bar"]),
                    ls_from=[float(f) * lim.ls_max_bar for f in sheet["flip_ls_fraction"]],
                    spacing_bar=float(sheet["flip_spacing_bar"]), demand_cap=float(sheet["flip_demand_cap"]),
                    log=print)
# a short, stiff sheet: the stand-ups (stood up on its far edge like a plank, rolled over at zero horizontal force)
if 0 < lim.length_bar <= float(sheet["standup_max_length_bar"]):
    ent = standup_entries(sm, lim, float(sheet["flip_spacing_bar"]), float(sheet["standup_entry_demand"]))
    lib.standup = build_standups(sm, lim, liftoff_paper(sc, papers[paper]),
                                 ls_from=float(sheet["standup_ls_fraction"]) * lim.ls_max_bar,
                                 stand=(float(sheet["standup_height_fraction"]) * lim.length_bar,
                                        float(sheet["standup_alpha"])),
                                 entries=ent, demand_cap=float(sheet["flip_demand_cap"]), log=print)
    lib.metadata["cpu_seconds"] += lib.standup.pop("cpu_seconds")
prov = provenance_record({"paper": paper, "paper_entry": papers[paper], "sheet": sheet,
                          "length_margin_m": planning.get("length_margin_m"), "jaw": dict(snakemake.params.jaw)},
                         inputs=[snakemake.input.manifold], code=SHEET_CODE, kind="sheet_liftoff")
# the paper's planner cells and their reach from the grasp through these flips (the search's bottleneck stage)
lib.cells = sheet_cells(sm, lim, settings.delta_m / sc.lgb, lib)
cpu = lib.metadata.pop("cpu_seconds")  # a timing: the sidecar's, so that the library's bytes are reproducible
lib.metadata["provenance"] = {"library_version": prov["version"], "code_version": prov["code_version"],
                              "sheet_manifold_sha256": file_sha256(snakemake.input.manifold)}
lib.save(snakemake.output.library)
n_su = 0 if lib.standup is None else len(lib.standup["entry"])
write_sidecar(snakemake.output.library, prov | {"limits": info, "flips": int(len(lib.start)),
                                                "within_limits": int(lib.within.sum()), "standups": int(n_su),
                                                "standups_within_limits": int(lib.standup_admissible(lim).sum())},
              cpu_seconds=cpu)
print(f"lift-off library of {paper}: {len(lib.start)} flips ({int(lib.within.sum())} within the limits) from "
      f"{len(lib.ls_from)} starts, {n_su} stand-ups ({int(lib.standup_admissible(lim).sum())} within the limits) in "
      f"{cpu:.1f} CPU-s")
