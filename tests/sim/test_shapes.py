"""Tests of the generated furniture-like objects (heftkit.sim.shapes)."""

from __future__ import annotations

import numpy as np
import pytest

from heftkit.errors import ConfigError
from heftkit.sim.shapes import FAMILIES, dev_and_held_out, generated_object, generated_objects


def test_every_family_gives_a_closed_object_with_thin_members() -> None:
    objs = generated_objects(len(FAMILIES))
    assert [o.name.rsplit("-", 1)[0] for o in objs] == list(FAMILIES)
    for o in objs:
        assert o.mesh.is_watertight and o.mesh.volume > 0
        assert 0.3 < o.bbox_diagonal_m < 1.6
        # the exact part membership agrees with the union mesh
        pts = np.random.default_rng(0).uniform(*o.mesh.bounds, size=(300, 3))
        agree = np.mean(o.contains(pts) == o.mesh.contains(pts))
        assert agree > 0.97, o.name


def test_objects_are_seeded_and_split() -> None:
    a, b = generated_object(5, seed=1), generated_object(5, seed=1)
    assert a.parts == b.parts
    assert generated_object(5, seed=2).parts != a.parts
    dev, held = dev_and_held_out(generated_objects(8, seed=1))
    assert [o.name for o in held] == ["open_frame-3", "shelf-7"]
    assert len(dev) == 6 and not {o.name for o in dev} & {o.name for o in held}
    with pytest.raises(ConfigError, match="-1"):
        generated_object(-1)
