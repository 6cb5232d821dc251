"""The simulated robot: a whole sheet on a table with Coulomb friction, gripped at one end and moved
quasi-statically through any trajectory of the project's format (docs/design.md section 7)."""
