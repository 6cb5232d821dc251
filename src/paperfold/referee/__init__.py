"""The two referees that execute a plan on a simulated sheet: ``planar`` (the planar DER sheet on a table with
Coulomb friction) and ``mujoco`` (a MuJoCo shell sheet in 3D), siblings over ``core`` (what both share: the
statuses, the fold judgement, the jaw check, the perturbation)."""
