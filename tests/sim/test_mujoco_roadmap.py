"""EE2's travelled roadmap (``sim.mujoco.roadmap``): nodes, travelled edges, shortest paths."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import lil_matrix
from scipy.sparse.csgraph import dijkstra

from heftkit.errors import InvalidValueError
from heftkit.sim.mujoco.roadmap import Roadmap


def _q(*values: float) -> np.ndarray:
    return np.array(values, dtype=float)


def test_configurations_within_same_rad_are_one_node() -> None:
    rm = Roadmap(1e-3)
    a = rm.node(_q(0.0, 0.0))
    assert rm.node(_q(5e-4, -9e-4)) == a  # the end of one motion, the start of the next
    b = rm.node(_q(2e-3, 0.0))
    assert b != a
    assert len(rm) == 2


def test_a_path_is_found_only_along_travelled_edges() -> None:
    rm = Roadmap(1e-3)
    rm.add_path([_q(0.0), _q(1.0), _q(2.0)])
    rm.add_path([_q(5.0), _q(6.0)])  # travelled, but never joined to the first path
    start, goal = rm.node(_q(0.0)), rm.node(_q(2.0))
    path = rm.shortest([start], goal)
    assert path is not None
    assert [float(rm.nodes[i][0]) for i in path] == [0.0, 1.0, 2.0]
    assert rm.shortest([start], rm.node(_q(6.0))) is None
    # edges are undirected: the way back is the same path
    back = rm.shortest([goal], start)
    assert back == path[::-1]


def test_a_removed_edge_is_not_travelled_again() -> None:
    rm = Roadmap(1e-3)
    rm.add_path([_q(0.0), _q(1.0), _q(2.0)])
    rm.add_path([_q(0.0), _q(3.0), _q(2.0)])
    a, b, goal = rm.node(_q(0.0)), rm.node(_q(1.0)), rm.node(_q(2.0))
    assert rm.shortest([a], goal) == [a, b, goal]  # cost 2 against 4 the other way
    rm.remove_edge(a, b)
    path = rm.shortest([a], goal)
    assert path is not None
    assert [float(rm.nodes[i][0]) for i in path] == [0.0, 3.0, 2.0]
    rm.clear()
    assert len(rm) == 0
    assert rm.nearest(_q(0.0), 3) == []


def test_nearest_orders_by_the_largest_joint_difference() -> None:
    rm = Roadmap(1e-3)
    rm.add_path([_q(0.0, 0.0), _q(0.1, 0.5), _q(0.3, 0.0)])
    # largest differences from (0, 0.1): 0.1, 0.4, 0.3
    assert rm.nearest(_q(0.0, 0.1), 2) == [0, 2]


def test_same_rad_must_be_positive() -> None:
    with pytest.raises(InvalidValueError, match="-1"):
        Roadmap(-1.0)


@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.lists(st.integers(0, 7), min_size=2, max_size=5),
        min_size=1,
        max_size=6,
    ),
    st.integers(0, 7),
    st.integers(0, 7),
)
def test_shortest_matches_dijkstra_on_the_travelled_graph(
    paths: list[list[int]], source: int, goal: int
) -> None:
    rng = np.random.default_rng(7)
    points = rng.uniform(-1.0, 1.0, (8, 3))
    rm = Roadmap(1e-9)
    for p in paths:
        rm.add_path([points[i] for i in p])
    for i in range(8):
        rm.node(points[i])  # every point a node, joined or not
    ids = [rm.node(points[i]) for i in range(8)]
    graph = lil_matrix((8, 8))
    for p in paths:
        for a, b in pairwise(p):
            if a != b:
                w = float(np.max(np.abs(points[a] - points[b])))
                graph[a, b] = graph[b, a] = w
    want = dijkstra(graph.tocsr(), directed=False, indices=source)[goal]
    path = rm.shortest([ids[source]], ids[goal])
    if not np.isfinite(want):
        assert path is None
        return
    assert path is not None
    assert path[0] == ids[source] and path[-1] == ids[goal]
    cost = sum(float(np.max(np.abs(rm.nodes[a] - rm.nodes[b]))) for a, b in pairwise(path))
    assert cost == pytest.approx(want, abs=1e-9)


def test_the_trail_joins_one_motion_to_the_next() -> None:
    """Ticks that move the reference between two recorded motions leave nodes every
    ``step_rad``, joined in order: the path from the first motion to the second exists
    only through them (seed-3 truss g0, session 16: ten unjoined pieces)."""

    def motions(joined: bool) -> Roadmap:
        rm = Roadmap(1e-3)
        rm.add_path([_q(0.0), _q(1.0)])  # an approach
        for x in np.linspace(1.0, 2.0, 101)[1:]:  # ticks of a back-off, 0.01 rad each
            rm.trail(_q(float(x)), 0.25)
        if joined:
            rm.trail(_q(2.5), 0.0)  # the next route's start, as ``routes._travel`` joins it
        rm.add_path([_q(2.5), _q(3.0)])
        return rm

    apart = motions(joined=False)
    assert apart.shortest([apart.node(_q(0.0))], apart.node(_q(3.0))) is None
    rm = motions(joined=True)
    path = rm.shortest([rm.node(_q(0.0))], rm.node(_q(3.0)))
    assert path is not None
    xs = [float(rm.nodes[i][0]) for i in path]
    # the approach, the ticks' nodes about every 0.25 rad, the join, the next route
    assert xs == pytest.approx([0.0, 1.0, 1.25, 1.5, 1.75, 2.0, 2.5, 3.0], abs=0.011)
    # ticks nearer than step_rad to the last node leave no node
    n = len(rm)
    rm.trail(_q(3.1), 0.25)
    assert len(rm) == n


def test_the_trail_starts_afresh_after_clear() -> None:
    rm = Roadmap(1e-3)
    rm.add_path([_q(0.0), _q(1.0)])
    rm.clear()
    rm.trail(_q(5.0), 0.1)  # EE1 moved: the first tick only records where the arm is
    rm.trail(_q(5.2), 0.1)
    assert len(rm) == 2
    assert rm.shortest([0], 1) == [0, 1]
    with pytest.raises(InvalidValueError, match=r"-0\.5"):
        rm.trail(_q(5.0), -0.5)
