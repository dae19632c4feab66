"""The package version, ``kac_gym.__version__``: a module of its own so the agents can read it without a circle.

(``kac_gym/__init__.py`` imports the agents; a model file records the
version it was written by, :mod:`kac_gym.agents.api.persistence`.)
"""

__version__ = "0.1.0"
