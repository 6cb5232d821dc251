"""The 3D referee: the same trajectories executed on a MuJoCo flex shell sheet (docs/referee3d.md)."""
