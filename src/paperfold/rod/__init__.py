"""Planar discrete elastic rod: energies (paper eqs. 4-6, :mod:`.energy`), the rod and its boundary conditions
(:mod:`.model`), static solves (:mod:`.statics`, :mod:`.continuation`), the table's contact (:mod:`.contact`,
:mod:`.selfcontact`), the heavy elastica's BVP (:mod:`.elastica`) and the whole sheet on the table (:mod:`.sheet`,
:mod:`.sheet_simulator`)."""
