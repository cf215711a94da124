"""The project's exceptions.

Misuse of the API raises one of these; a QP that is infeasible or does not converge is *not* an
exception but a :class:`fpmpc.method.qp.SolveStatus` carried in the result.
"""

from __future__ import annotations


class FpmpcError(Exception):
    """Base class of every error raised by fpmpc."""


class ScenarioError(FpmpcError, ValueError):
    """A scenario file or mapping is malformed; the message names the offending field."""


class ParameterError(FpmpcError, ValueError):
    """A parameter (robot, controller, simulation) is out of its valid range."""


class ObservationError(FpmpcError, ValueError):
    """An observation passed to ``Controller.step`` has a wrong shape or non-finite values."""


class AnimationDependencyError(FpmpcError, ImportError):
    """A package needed to write an animation (``imageio-ffmpeg``) is not installed."""


class MissingDependencyError(FpmpcError, ImportError):
    """An optional package needed by one feature is not installed; the message names the extra."""
