"""Trial specifications: which object, from which grasp, with which seed, policy and slip.

A sweep is a list of :class:`TrialSpec`, built by :func:`plan_trials` in a fixed order
(object, grasp, policy), so the same arguments always give the same trials, the same slip
injections and the same row order in ``trials.csv``.
"""

from __future__ import annotations

import zlib
from collections.abc import Sequence
from dataclasses import dataclass

from heftkit.errors import ConfigError

__all__ = [
    "MIN_GRASPS_FOR_SLIP",
    "POLICIES",
    "ObjectSource",
    "TrialSpec",
    "plan_trials",
    "slip_grasp",
]

#: Behaviour policies a sweep can run: heftkit's planner and the paper's Sec. VI baseline.
POLICIES: tuple[str, ...] = ("heftkit", "symmetric")


@dataclass(frozen=True)
class ObjectSource:
    """An object a sweep runs: a built-in name or an object file, and its grasp count."""

    name: str
    """Object name (the built-in name, or the ``name`` field of an object file)."""
    n_grasps: int
    """Number of operator grasp locations the object has (≥ 1)."""
    file: str | None = None
    """Path of the object file (``docs/formats-object.md``); None for a built-in object."""

    def __post_init__(self) -> None:
        if not self.name:
            raise ConfigError("ObjectSource.name must not be empty")
        if self.n_grasps < 1:
            raise ConfigError(
                f"object {self.name!r} has no grasp locations (n_grasps={self.n_grasps})"
            )


@dataclass(frozen=True)
class TrialSpec:
    """One trial: an object held at one operator grasp, run by one policy with one seed."""

    object: str
    """Object name."""
    grasp: int
    """Index of the operator grasp location (0-based)."""
    seed: int
    """Seed of the trial's simulator and behaviour."""
    policy: str
    """``"heftkit"`` or ``"symmetric"`` (:data:`POLICIES`)."""
    slip_injected: bool
    """Whether the simulator makes the object slip in the hand during the trial."""
    object_file: str | None = None
    """Object file to load the object from; None for a built-in object."""
    render: bool = False
    """Whether the trial writes offscreen frames of its scene beside its event log
    (``frames/<trial>/``; simulators with a scene to render, i.e. MuJoCo)."""

    def __post_init__(self) -> None:
        if self.policy not in POLICIES:
            raise ConfigError(f"policy must be one of {POLICIES}, got {self.policy!r}")
        if self.grasp < 0:
            raise ConfigError(f"grasp index must be >= 0, got {self.grasp}")

    @property
    def key(self) -> tuple[str, int, int, str]:
        """(object, grasp, seed, policy): what makes a trial, and a ``trials.csv`` row, unique."""
        return (self.object, self.grasp, self.seed, self.policy)

    @property
    def name(self) -> str:
        """File stem of the trial's event log: ``<object>_g<grasp>_s<seed>_<policy>``."""
        return f"{self.object}_g{self.grasp}_s{self.seed}_{self.policy}"


#: An object gets an injected-slip grasp only when at least this many of its grasps run, so
#: every object keeps a clean trial whose support is measured.
MIN_GRASPS_FOR_SLIP = 2


def slip_grasp(object_name: str, n_grasps: int, seed: int) -> int:
    """The grasp index whose trials get an injected slip: one per object, from the seed.

    A stable hash of the name (CRC-32, not Python's salted ``hash``) plus the seed, modulo
    the grasp count, so every process and every run picks the same grasp.
    """
    if n_grasps < 1:
        raise ConfigError(f"n_grasps must be >= 1, got {n_grasps}")
    return (zlib.crc32(object_name.encode("utf-8")) + seed) % n_grasps


def plan_trials(
    objects: Sequence[ObjectSource],
    *,
    seed: int = 0,
    policies: Sequence[str] = POLICIES,
    max_grasps: int | None = None,
    inject_slip: bool = True,
    render: bool = False,
) -> list[TrialSpec]:
    """Every object from every grasp (capped at ``max_grasps``) under every policy.

    Parameters
    ----------
    objects
        The objects to run, in order; names must be unique.
    seed
        Seed shared by every trial (each trial's randomness also depends on its grasp).
    policies
        Policies to run on the very same trials, a subset of :data:`POLICIES`.
    max_grasps
        Run only the first ``max_grasps`` grasps of each object (None: all).
    inject_slip
        Make one grasp per object (:func:`slip_grasp`, among those run) slip in the hand,
        under every policy, when at least :data:`MIN_GRASPS_FOR_SLIP` grasps of it run (a
        one-grasp sweep measures the support, not only the slip).

    Raises
    ------
    ConfigError
        Duplicate object names, no policy, an unknown policy or ``max_grasps`` < 1.
    """
    if max_grasps is not None and max_grasps < 1:
        raise ConfigError(f"--grasps must be >= 1, got {max_grasps}")
    if not policies:
        raise ConfigError(f"at least one policy is needed; valid: {', '.join(POLICIES)}")
    for policy in policies:
        if policy not in POLICIES:
            raise ConfigError(f"unknown policy {policy!r}; valid: {', '.join(POLICIES)}")
    names = [o.name for o in objects]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise ConfigError(f"object names must be unique, got {', '.join(dupes)} twice")
    specs: list[TrialSpec] = []
    for obj in objects:
        n = obj.n_grasps if max_grasps is None else min(obj.n_grasps, max_grasps)
        slipping = slip_grasp(obj.name, n, seed) if inject_slip and n >= MIN_GRASPS_FOR_SLIP else -1
        for grasp in range(n):
            for policy in dict.fromkeys(policies):
                specs.append(
                    TrialSpec(
                        object=obj.name,
                        grasp=grasp,
                        seed=seed,
                        policy=policy,
                        slip_injected=grasp == slipping,
                        object_file=obj.file,
                        render=render,
                    )
                )
    return specs
