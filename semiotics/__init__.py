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
from semiotics.version import __version__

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
