"""paperfold: neural force manifolds for single-arm robotic paper folding (Choi, Tong et al. 2024)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("paperfold")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
