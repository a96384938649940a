"""fist: hierarchical few-shot imitation with skill transition models (FIST), from Python.

The compiled library (fist._fist) re-exported: datasets as dicts of NumPy arrays, every task's
environment (make_env), the trained policy (Policy, Policy.load), the exported networks
(SkillNetworks), and the command line's work as functions. `import fist.gymnasium` registers the
environments with Gymnasium when it is installed. docs/python.md has the whole tour.
"""
from fist import _fist
from fist._fist import *  # noqa: F401,F403

__version__ = _fist.__version__
__doc__ = _fist.__doc__
Error.__module__ = "fist"  # noqa: F405
