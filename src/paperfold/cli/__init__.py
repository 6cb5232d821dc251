"""The ``paperfold`` command line, one module per command family, each holding its commands' parsers, handlers and
printers (``add_parser`` puts them on the top-level parser; :mod:`paperfold.cli.main` holds the entry point).
The families group the commands by what they share:

- :mod:`~paperfold.cli.simulate`: ``hang``, ``measure-lgb``, ``simulate-point``: one solve each, no files;
- :mod:`~paperfold.cli.plan`: ``verify``, ``query``, ``plan``, ``baseline``: the trained network and the scenario
  of a paper and crease;
- :mod:`~paperfold.cli.execute`: ``execute``, ``fold``: a trajectory run on the simulated sheet, the table's
  friction and a trial's perturbation;
- :mod:`~paperfold.cli.camera`: ``calibrate-camera``, ``measure``: the camera file and OpenCV's images;
- :mod:`~paperfold.cli.store`: ``lineage``, ``versions``: the output store.

:mod:`~paperfold.cli.options` holds what they share: the option value types, the shared options and the error a
command raises for the user.
"""
