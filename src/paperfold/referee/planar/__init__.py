"""The planar referee: the trajectories executed on the whole sheet of :mod:`paperfold.rod.sheet_simulator`
(a DER sheet on a table with Coulomb friction, gripped at one end and moved quasi-statically; docs/design.md
section 7)."""
