"""Path planning over the neural force manifold (paper Sec. IV-C/D, Algorithm 1), nondimensional.

``tabulation``: a manifold function tabulated on a grid and the planner's ``δ̄``-grid; ``search``: least-cost cell
paths (uniform cost search and ``scipy.sparse.csgraph``); ``smooth``: resampling and smoothing that keeps the path
valid; ``planner``: :func:`~paperfold.planning.planner.plan`, the whole pipeline; ``sheet`` and ``liftoff``: the
sheet planner on the whole sheet's friction demand and its lift-off library; ``scenarios``: the configured
scenarios planned and written. The planner takes any manifold function ``f(x_bar, z_bar) -> {"lambda", "alpha",
"ls_bar"}`` and the workspace ``W`` of :mod:`paperfold.manifold.workspace`.
"""
