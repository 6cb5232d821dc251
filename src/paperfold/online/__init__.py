"""The online module: the closed loop of paper Sec. V-B/C (Algorithm 2), apart from the offline pipeline.

``interfaces``: the :class:`Robot` and :class:`Camera` protocols and the camera's geometry; ``camera``: the
simulated camera at any pose (a pure renderer ``sheet state -> image``); ``calibrate``: the camera's
intrinsics and pose from a ChArUco board, and its camera file; ``perception``: ``image -> far edge
and sliding`` (OpenCV); ``mpc``: the model-predictive controller that replans after each part of the
trajectory; ``trial``: one whole trial on the simulated robot and camera
(:func:`~paperfold.online.trial.fold_trial`, what ``paperfold fold`` and the experiment grid's closed-loop
method run) and its annotated frames; ``figures``: the closed-loop figures. Nothing in the offline pipeline
imports this package.
"""

from paperfold.online.interfaces import Camera, CameraModel, Frame, Intrinsics, Robot, RobotError

__all__ = ["Camera", "CameraModel", "Frame", "Intrinsics", "Robot", "RobotError"]
