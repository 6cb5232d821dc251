"""The neural force manifold (paper Sec. IV-B): network, checkpoint, training, evaluation and figures."""

from paperfold.nfm.model import CHECKPOINT_FORMAT, NFM, OUTPUTS, CheckpointError

__all__ = ["NFM", "OUTPUTS", "CHECKPOINT_FORMAT", "CheckpointError"]
