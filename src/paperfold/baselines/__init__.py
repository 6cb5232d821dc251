"""Baseline folding planners the paper compares against (paper Sec. VI-B, docs/design.md section 3).

``intuitive``: the half circle of radius ``C / 2`` (:mod:`paperfold.baselines.intuitive`).
``sota``: Petrik et al.'s static heavy-elastica planner, the paper's "SOTA baseline" (:mod:`.sota`).
:mod:`.run` puts either through the planner's trajectory format (CSV + sidecar).
"""
