"""The online module: the closed loop of paper Sec. V-B/C (Algorithm 2), apart from the offline pipeline.

``interfaces``: the :class:`~paperfold.online.interfaces.Robot` and :class:`~paperfold.online.interfaces.Camera`
protocols and a camera's :class:`~paperfold.online.interfaces.Frame`; ``camera_model``: the camera's geometry
(intrinsics, pose, pixels to the table) and its camera file; ``camera``: the simulated camera at any pose (a pure
renderer ``sheet state -> image``); ``charuco``: the camera's intrinsics and pose from a ChArUco board;
``perception``: ``image -> far edge and sliding`` (OpenCV); ``mpc``: the model-predictive controller that replans
after each part of the trajectory; ``sheet_loop``: the same loop replanning with the sheet objective; ``simulated``:
the simulated robot; ``trial``: one whole trial on the simulated robot and camera
(:func:`~paperfold.online.trial.fold_trial`, what ``paperfold fold`` and the experiment grid's closed-loop method
run) and its annotated frames. Nothing in the offline pipeline imports this package.
"""
