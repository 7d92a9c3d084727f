"""The toolbox's version (``ifmdh_tf.__version__``), importable without the package face."""

__version__ = "0.1.0"
