"""The online module: the closed loop of paper Sec. V-B/C (Algorithm 2), apart from the offline pipeline.

``interfaces``: the :class:`Robot` and :class:`Camera` protocols and the camera's geometry; ``camera``: the
simulated top-down camera (a pure renderer ``sheet state -> image``); ``perception``: ``image -> far edge
and sliding`` (OpenCV); ``mpc``: the model-predictive controller that replans after each part of the
trajectory. Nothing in the offline pipeline imports this package.
"""

from paperfold.online.interfaces import Camera, CameraModel, Frame, Intrinsics, Robot

__all__ = ["Camera", "CameraModel", "Frame", "Intrinsics", "Robot"]
