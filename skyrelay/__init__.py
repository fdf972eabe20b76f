"""skyrelay: the composition root. The ``skyrelay`` command and the demo live here, nothing else."""

__all__ = ["__version__"]
__version__ = "0.1.0"
