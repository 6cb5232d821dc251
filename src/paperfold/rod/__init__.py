"""Planar discrete elastic rod: energies (paper eqs. 4-6), boundary conditions and static solves."""

from paperfold.rod.energy import BandMatrix, EnergyTerm, edge_strains, turning_angles
from paperfold.rod.model import Constraints, RodModel, clamp, fix, pin
from paperfold.rod.statics import (
    Equilibrium,
    SolveError,
    SolverOptions,
    solve_equilibrium,
    solve_path,
)

__all__ = [
    "BandMatrix",
    "Constraints",
    "EnergyTerm",
    "Equilibrium",
    "RodModel",
    "SolveError",
    "SolverOptions",
    "clamp",
    "edge_strains",
    "fix",
    "pin",
    "solve_equilibrium",
    "solve_path",
    "turning_angles",
]
