"""The exception hierarchy of heftkit.

Every error the library raises on purpose is a :class:`HeftkitError`, so callers can catch
one type. The children also derive from the matching builtin (``ValueError``...) so code that
already catches those keeps working. The CLI turns any :class:`HeftkitError` into exit code 2
and one line naming the problem.
"""

from __future__ import annotations

__all__ = [
    "CapacityError",
    "CollisionError",
    "ConfigError",
    "DataFormatError",
    "ForceLimitError",
    "HeftkitError",
    "ImplausibleEstimateError",
    "InsufficientDataError",
    "InvalidValueError",
    "KernelRangeError",
    "NotFittedError",
    "NumericalError",
    "PlausibilityError",
    "ReachLimitError",
    "RobotError",
    "ShapeError",
]


class HeftkitError(Exception):
    """Base class of every error heftkit raises on purpose."""


class ConfigError(HeftkitError, ValueError):
    """A configuration field has an invalid value (the message names the field and value)."""


class ShapeError(HeftkitError, ValueError):
    """An array argument has the wrong shape (the message gives expected and actual shape)."""


class InvalidValueError(HeftkitError, ValueError):
    """An argument holds an invalid value: NaN, infinite, out of range, non-unit quaternion."""


class PlausibilityError(InvalidValueError):
    """Well-formed input that cannot be physically right: a payload beyond the hands' force
    limits, a gravity vector unlike the estimate's, contacts that do not lie around the grasp
    (e.g. given in the wrong frame)."""


class DataFormatError(HeftkitError, ValueError):
    """An input file does not follow its documented format (missing column, bad number...)."""


class InsufficientDataError(HeftkitError, ValueError):
    """Too little usable data to compute the requested result."""


class NotFittedError(HeftkitError, AttributeError):
    """A fitted attribute or query was used before ``fit``/``update`` was called."""


class NumericalError(HeftkitError, ArithmeticError):
    """A numerical procedure failed (e.g. a Cholesky factor lost positive definiteness)."""


class CapacityError(HeftkitError, ValueError):
    """The input would need more memory than the configured bound (the message gives the
    sizes, the bound and the setting that raises it)."""


class KernelRangeError(HeftkitError, ValueError):
    """A compactly supported kernel was evaluated beyond the range where it is a covariance."""


class RobotError(HeftkitError, RuntimeError):
    """A robot could not do what the behaviour asked (raised by a driver; see
    ``docs/robot-interface.md``). The robot is left in a safe, settled state."""


class ReachLimitError(RobotError):
    """A commanded pose or point lies outside the arm's reach or joint limits; nothing moved
    (or the arm stopped at the last reachable pose, which the message says)."""


class CollisionError(RobotError):
    """A commanded motion would start in, or run into, a collision other than the guarded
    contact it looks for (e.g. a guarded move that starts inside the object)."""


class ForceLimitError(RobotError):
    """A commanded force exceeds the limit the robot reports for that hand; nothing moved."""


class ImplausibleEstimateError(HeftkitError, ValueError):
    """A fit gave a physically impossible payload (mass ≤ 0, a COM out of reach, dwells
    that cannot be one rigid body); the message says what is likely wrong with the log
    (sign, units, quaternion order or direction, an empty gripper) in one line. The limits
    are :class:`heftkit.estimation.PlausibilityConfig`."""
