"""heftkit: weight, centre of mass and shape of a held object from proprioception.

A robot holds a bulky object in one hand (EE1, the frame of everything below). From the
wrist force/torque sensor and touches of the other hand (EE2) heftkit estimates the object's
mass, centre of mass (COM) and the sensor's bias, builds a Gaussian-process implicit
surface of its shape, and plans where EE2 should push so the hands share the load.

Where to start
--------------
Command line
    ``heftkit reproduce`` (the paper's experiment), ``heftkit estimate LOG.csv``,
    ``heftkit plan EST.json CONTACTS.csv --gravity=gx,gy,gz``; ``heftkit --help``.
Estimation
    ``heftkit.estimation.JointPayloadEstimator().fit(samples).estimate_`` → a
    ``PayloadEstimate`` (mass, COM, bias, covariances); ``propose_from_estimate`` for the
    next wrist pose.
Shape
    ``heftkit.shape.GPIS().fit(contacts_m, normals, free_m=...)``; ``extract_mesh``,
    ``next_touches``.
Planning
    ``heftkit.planning.SupportPlanner().plan(estimate, gpis, g_ee1, workspace, ...)`` → a
    ``SupportPlan`` whose ``action`` says what to do next (PLAN.json).
Behaviour
    ``heftkit.behaviour.run_behaviour(robot)``: the whole Fig. 8 loop on any
    ``heftkit.behaviour.Robot`` (``heftkit.sim.StaticsRobot`` for a simulated one).
Files
    ``heftkit.io``: ``read_wrench_log``, ``read_contacts``, ``read_estimate_json``, ...

Conventions: SI units, frames in names (``T_world_ee1``, ``com_m`` in EE1), quaternions
(w, x, y, z). Every error raised on purpose is a ``HeftkitError`` (exported here with its
children, beside ``Transform``, ``Wrench`` and ``adjoint``). Documentation: the README,
docs/getting-started.md and the API reference (``mkdocs build``).
"""

from heftkit.errors import (
    ConfigError,
    DataFormatError,
    HeftkitError,
    InsufficientDataError,
    InvalidValueError,
    KernelRangeError,
    NotFittedError,
    NumericalError,
    PlausibilityError,
    ShapeError,
)
from heftkit.spatial import Transform, Wrench, adjoint, transform_wrench

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "DataFormatError",
    "HeftkitError",
    "InsufficientDataError",
    "InvalidValueError",
    "KernelRangeError",
    "NotFittedError",
    "NumericalError",
    "PlausibilityError",
    "ShapeError",
    "Transform",
    "Wrench",
    "__version__",
    "adjoint",
    "transform_wrench",
]
