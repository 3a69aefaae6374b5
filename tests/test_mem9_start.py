"""What every process loads counts in full on every rank (docs/scaling.md, the start): pmm's
graph components, contact candidate pairs, nearest points and singular neighbourhoods are
computed without scipy.sparse.csgraph and scipy.spatial (which load scipy.linalg: about 20 MiB
of every process together), equal to what those give."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components as scipy_components
from scipy.spatial import cKDTree

from pmm.contact.search import within
from pmm.contact.warm import nearest
from pmm.graphs import connected_components
from pmm.small_strain import near_singular

ROOT = Path(__file__).resolve().parents[1]


def _scipy(rows, cols, n):
    graph = coo_matrix((np.ones(len(rows), np.int8), (rows, cols)), shape=(n, n))
    return scipy_components(graph, directed=False)


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("density", [0.0, 0.3, 0.9, 1.1, 3.0])
def test_components_equal_scipy_labels(seed, density):
    """The same number of components and the same label of every node (numbered by their
    lowest node), with isolated nodes, self-loops and repeated edges."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 3000))
    m = int(density * n)
    rows, cols = rng.integers(0, n, m), rng.integers(0, n, m)
    rows = np.r_[rows, rows[: m // 10]]
    cols = np.r_[cols, rows[: m // 10]]                 # self-loops
    k, label = connected_components(rows, cols, n)
    k_ref, label_ref = _scipy(rows, cols, n)
    assert k == k_ref
    np.testing.assert_array_equal(label, label_ref)


def test_components_of_a_scrambled_path_and_grid():
    """Long chains in a random numbering (many hooking rounds) and a bipartite piece-cover
    graph as pmm builds them."""
    rng = np.random.default_rng(1)
    n = 50_000
    p = rng.permutation(n)
    k, label = connected_components(p[:-1], p[1:], n)
    assert k == 1 and not label.any()
    m = 120
    idx = rng.permutation(m * m).reshape(m, m)
    rows = np.r_[idx[:-1, :].ravel(), idx[:, :-1].ravel()]
    cols = np.r_[idx[1:, :].ravel(), idx[:, 1:].ravel()]
    cut = rng.random(len(rows)) < 0.45                  # percolation: many components
    k, label = connected_components(rows[cut], cols[cut], m * m)
    k_ref, label_ref = _scipy(rows[cut], cols[cut], m * m)
    assert k == k_ref and k > 100
    np.testing.assert_array_equal(label, label_ref)


def test_components_empty_and_bad_input():
    assert connected_components(np.zeros(0, int), np.zeros(0, int), 0)[0] == 0
    k, label = connected_components(np.zeros(0, int), np.zeros(0, int), 4)
    assert k == 4 and label.tolist() == [0, 1, 2, 3]
    with pytest.raises(ValueError):
        connected_components(np.array([0, 5]), np.array([1, 2]), 5)


@pytest.mark.parametrize("seed", range(4))
def test_within_equals_kdtree_pairs(seed):
    rng = np.random.default_rng(seed)
    a = rng.random((700, 2)) * [10, 3]
    b = rng.random((400, 2)) * [10, 3]
    i, j = within(a, b, 0.25)
    ref = cKDTree(a).sparse_distance_matrix(cKDTree(b), 0.25, output_type="ndarray")
    order = np.lexsort((ref["j"], ref["i"]))
    assert len(i) > 100
    np.testing.assert_array_equal(i, ref["i"][order])
    np.testing.assert_array_equal(j, ref["j"][order])
    assert within(a[:0], b, 1.0)[0].size == 0


@pytest.mark.parametrize("seed", range(4))
def test_nearest_equals_kdtree_query(seed):
    rng = np.random.default_rng(seed)
    pts, q = rng.random((500, 2)), rng.random((300, 2)) * 1.4 - 0.2
    np.testing.assert_array_equal(nearest(pts, q), cKDTree(pts).query(q)[1])
    assert nearest(np.array([[0.0, 0.0], [2.0, 0.0]]), np.array([[1.0, 0.0]])).tolist() == [0]


def test_near_singular_equals_kdtree():
    rng = np.random.default_rng(3)
    centroid = rng.random((20_000, 2)) * [10, 40]
    disc = SimpleNamespace(pieces=SimpleNamespace(centroid=centroid))
    pieces = rng.choice(len(centroid), 12_000, replace=False)
    points = rng.random((25, 2)) * [10, 40]
    near = near_singular(disc, pieces, points, 0.8)
    d, _ = cKDTree(points).query(centroid[pieces], distance_upper_bound=0.8)
    assert 100 < near.sum() < len(pieces)
    np.testing.assert_array_equal(near, np.isfinite(d))
    assert not near_singular(disc, pieces, np.zeros((0, 2)), 0.8).any()


def test_the_slope_static_stage_loads_no_csgraph_spatial_or_linalg(tmp_path):
    """examples/slope.toml's static stage through three growth events (cracks, their faces'
    open-close iteration, re-cuts; stopped before the path cuts the mass off, whose rigid
    block's linear program needs scipy.optimize) loads neither scipy.sparse.csgraph nor
    scipy.spatial nor scipy.linalg."""
    text = (ROOT / "examples" / "slope.toml").read_text()
    text = text.replace("max_events = 30", "max_events = 3").replace('dynamic = "auto"',
                                                                    'dynamic = "off"')
    assert "max_events = 3" in text and 'dynamic = "off"' in text
    (tmp_path / "slope.toml").write_text(text)
    out = tmp_path / "out"
    code = ("import json, sys; from pmm import cli; "
            f"cli.main(['slope.toml', '--out', {str(out)!r}]); "
            "print(json.dumps(sorted(sys.modules)))")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=tmp_path, env=env)
    loaded = set(json.loads(run.stdout.strip().splitlines()[-1]))
    assert "pmm.graphs" in loaded and "pmm.static_stage" in loaded
    heavy = {m for m in loaded if m.startswith(("scipy.sparse.csgraph", "scipy.spatial",
                                                "scipy.linalg", "scipy.optimize"))}
    assert not heavy, sorted(heavy)[:5]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["static"]["events"] == 3
