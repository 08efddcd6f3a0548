"""semiotics: sign-based world models, inference over them, and transfer semiotics.learning.

The reference implementation of "Agent-Space Transfer Learning for Sign-Based
World Model" (M.A. Rovbo).
"""

from semiotics.errors import (
    ConfigurationError,
    DataError,
    ErrorGroup,
    LogicError,
    SemioticsError,
    SignReferenceError,
    SignSyntaxError,
)
from semiotics.model import Model, load
from semiotics.model.specs import ArmSpec, ExperimentSpec, Fact, InitSpec, LearnerSpec, Sign, WorldSpec
from semiotics.version import package_version as _package_version

__all__ = [
    "load",
    "Model",
    "Sign",
    "Fact",
    "WorldSpec",
    "LearnerSpec",
    "InitSpec",
    "ArmSpec",
    "ExperimentSpec",
    "SemioticsError",
    "SignSyntaxError",
    "SignReferenceError",
    "LogicError",
    "ConfigurationError",
    "DataError",
    "ErrorGroup",
    "__version__",
]


def __getattr__(name: str) -> str:
    if name == "__version__":  # read on first use (see semiotics.version)
        return _package_version()
    raise AttributeError(f"module 'semiotics' has no attribute '{name}'")
