"""Geometry over the ranks, without MPI: the windows of several would-be ranks, each cut on its
own, give exactly the whole build's pieces and, numbered by the scan of their owned cover
counts, exactly its cover numbering (pmm.geometry.window)."""

from __future__ import annotations

import numpy as np
import pytest

from pmm.geometry.covers import build_covers
from pmm.geometry.grid import grid_covering
from pmm.geometry.pieces import build_pieces
from pmm.geometry.window import HALO, node_rows, row_split, window, window_covers
from pmm.problem import body_polygon

SQ3 = np.sqrt(3.0)


def _slope_and_block():
    slope = body_polygon([(0, 0), (20, 0), (20, 3), (14, 3), (9, 12), (0, 12)],
                         [[(3, 4), (5, 4), (5, 7), (3, 7)]])
    block = body_polygon([(21.5, 0), (25, 0), (25, 6), (21.5, 6)])
    return [slope, block], (0.011, 0.023)


def _slivers():
    """Sides 1e-4 h off the grid's 60-degree lines: slivers on every row."""
    e, y0 = 1e-4 * 0.5, 1e-3
    c = [(e + y0 / SQ3, y0), (e + y0 / SQ3 + 6.0, y0), (e + 12.0 / SQ3 + 6.0, 12.0),
         (e + 12.0 / SQ3, 12.0)]
    return [body_polygon(c)], (0.0, 0.0)


def _place(whole_tri: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Index in the whole build of each windowed piece (same triangle, same place in it)."""
    return np.searchsorted(whole_tri, tri) + np.arange(len(tri)) - np.searchsorted(tri, tri)


@pytest.mark.parametrize("scene", [_slope_and_block, _slivers])
@pytest.mark.parametrize("size", [2, 3, 7])
def test_windows_give_the_whole_build_and_its_numbering(scene, size):
    bodies, origin = scene()
    xmin = min(b.bounds[0] for b in bodies)
    bounds = (xmin, min(b.bounds[1] for b in bodies), max(b.bounds[2] for b in bodies),
              max(b.bounds[3] for b in bodies))
    grid = grid_covering(bounds, 0.5, origin)
    whole = build_pieces(grid, bodies, [])
    covers = build_covers(grid, whole)
    rows = row_split(np.ones(grid.ny - 1), size)
    rows[-1] = grid.ny
    windows = [window(grid, int(rows[r]), int(rows[r + 1]), HALO) for r in range(size)]
    parts = [build_pieces(grid, bodies, [], strips=(w.s0, w.s1)) for w in windows]
    wcs = [window_covers(grid, build_covers(grid, p), w) for p, w in zip(parts, windows)]
    offsets = np.concatenate([[0], np.cumsum([wc.n_owned for wc in wcs])])
    assert offsets[-1] == covers.n                      # every cover owned exactly once
    owned_pieces = 0
    for r, (p, w, wc) in enumerate(zip(parts, windows, wcs)):
        at = _place(whole.tri, p.tri)
        assert np.array_equal(whole.tri[at], p.tri)
        assert np.array_equal(whole.area[at], p.area)   # cut alone, the same to the last bit
        assert np.array_equal(whole.centroid[at], p.centroid)
        assert np.array_equal(whole.cut[at], p.cut)
        pc = wc.global_ids(int(offsets[r]))[wc.local.piece_covers]
        known = pc >= 0
        assert np.array_equal(pc[known], covers.piece_covers[at][known])
        # the owned pieces (their lowest node on an owned row) know all their covers
        low = node_rows(grid, p.nodes.min(axis=1))
        mine = (low >= w.r0) & (low < w.r1)
        assert known[mine].all()
        owned_pieces += int(mine.sum())
        # the owned covers are the rank's range of the global numbering
        assert np.array_equal(wc.global_ids(int(offsets[r]))[wc.owned],
                              np.arange(offsets[r], offsets[r + 1]))
        # and a halo of HALO strips on either side holds every owned piece's neighbours
        assert w.s0 == max(w.r0 - HALO, 0) and w.s1 == min(w.r1 + HALO, grid.ny - 1)
    assert owned_pieces == len(whole)


def test_row_split_balances_weights():
    w = np.array([0, 0, 5, 5, 5, 5, 1, 1, 0, 0], float)
    b = row_split(w, 3)
    assert b[0] == 0 and b[-1] == len(w) and np.all(np.diff(b) >= 0)
    share = [w[b[k]:b[k + 1]].sum() for k in range(3)]
    assert max(share) <= 10 and min(share) >= 5
    assert np.array_equal(row_split(np.zeros(4), 2), [0, 2, 4])


def test_a_window_beyond_the_material_is_empty():
    bodies, origin = _slivers()
    grid = grid_covering(bodies[0].bounds, 0.5, origin)
    p = build_pieces(grid, bodies, [], strips=(grid.ny + 5, grid.ny + 9))
    assert len(p) == 0 and len(build_covers(grid, p).node) == 0


def test_a_run_of_pieces_keeps_its_rings():
    from pmm.geometry.pieces import piece_range
    bodies, origin = _slope_and_block()
    grid = grid_covering((0, 0, 25, 12), 0.5, origin)
    whole = build_pieces(grid, bodies, [])
    q0, q1 = len(whole) // 3, 2 * len(whole) // 3
    run = piece_range(whole, q0, q1)
    assert run.cut.any() and len(run) == q1 - q0
    pts, off = whole.outer_rings()
    rpts, roff = run.outer_rings()
    assert np.array_equal(rpts, pts[off[q0]:off[q1]])
    assert np.array_equal(roff, off[q0:q1 + 1] - off[q0])
    piece, xy = whole.edges(only_cut=False, of=np.arange(q0, q1))
    rpiece, rxy = run.edges(only_cut=False)
    assert np.array_equal(rpiece + q0, piece) and np.array_equal(rxy, xy)


def _cracked_slope():
    bodies, origin = _slope_and_block()
    cracks = [np.array([[6.0, 12.0], [7.1, 9.2], [7.3, 6.4]]),     # from the crest, down
              np.array([[15.0, 1.0], [17.5, 2.2]])]                  # inside the toe
    return bodies, origin, cracks


@pytest.mark.parametrize("size", [2, 3])
def test_windows_with_cracks_and_their_recut_give_the_whole_build(size):
    """Cut with the cracks, then re-cut after a crack grows, window by window (recut and
    update_covers on each window's own table): the windows' pieces are the whole re-cut's bit
    for bit and their covers, numbered by the scan, its numbering."""
    from pmm.geometry.covers import update_covers
    from pmm.geometry.pieces import piece_subset, recut
    bodies, origin, cracks = _cracked_slope()
    grid = grid_covering((0, 0, 25, 12), 0.5, origin)
    new = np.array([[7.3, 6.4], [7.6, 3.9]])                       # crosses the ranks' rows
    grown = [np.vstack([cracks[0], new[1:]]), cracks[1]]
    whole = build_pieces(grid, bodies, cracks)
    whole, affected, splice = recut(grid, whole, bodies, grown, [new])
    covers, _ = update_covers(grid, whole, build_covers(grid, build_pieces(grid, bodies, cracks)),
                              splice, affected)
    rows = row_split(np.ones(grid.ny - 1), size)
    rows[-1] = grid.ny
    offset = recut_somewhere = 0
    for r in range(size):
        w = window(grid, int(rows[r]), int(rows[r + 1]), HALO)
        p = build_pieces(grid, bodies, cracks, strips=(w.s0, w.s1))
        p2, aff, spl = recut(grid, p, bodies, grown, [new], strips=(w.s0, w.s1))
        strip = (aff // 2) // (grid.nx - 1)
        assert np.all((strip >= w.s0) & (strip < w.s1))
        recut_somewhere += len(aff)
        c2, _ = update_covers(grid, p2, build_covers(grid, p), spl, aff)
        at = _place(whole.tri, p2.tri)
        for key in ("tri", "area", "centroid", "cut", "body"):
            assert np.array_equal(getattr(whole, key)[at], getattr(p2, key)), key
        assert np.array_equal(piece_subset(whole, at).ring_xy, p2.ring_xy)
        wc = window_covers(grid, c2, w)
        pc = wc.global_ids(offset)[wc.local.piece_covers]
        known = pc >= 0
        assert np.array_equal(pc[known], covers.piece_covers[at][known])
        offset += wc.n_owned
    assert offset == covers.n and recut_somewhere >= len(affected)


def test_a_subset_of_pieces_and_their_concatenation_keep_the_rings():
    from pmm.geometry.pieces import concat_pieces, piece_subset
    bodies, origin, cracks = _cracked_slope()
    grid = grid_covering((0, 0, 25, 12), 0.5, origin)
    whole = build_pieces(grid, bodies, cracks)
    ids = np.flatnonzero(whole.cut)[::3]
    a, b = ids[:len(ids) // 2], ids[len(ids) // 2:]
    joined = concat_pieces([piece_subset(whole, a), piece_subset(whole, b)], grid)
    sub = piece_subset(whole, ids)
    for key in ("tri", "area", "centroid", "cut", "nodes", "ring_xy", "ring_start",
                "ring_piece", "ring_outer"):
        assert np.array_equal(getattr(joined, key), getattr(sub, key)), key
    pts, off = whole.outer_rings()
    spts, soff = sub.outer_rings()
    assert np.array_equal(spts, np.concatenate([pts[off[i]:off[i + 1]] for i in ids]))
    piece, xy = whole.edges(only_cut=True, of=ids)
    spiece, sxy = sub.edges(only_cut=True)
    assert np.array_equal(ids[spiece], piece) and np.array_equal(sxy, xy)


WET_CRACK = """
[scene]
name = "wet"
gravity = 9.81
[mesh]
size = 0.2
origin = [0.013, 0.021]
[material]
young = 1.0e7
poisson = 0.3
unit_weight = 2.0e4
tensile_strength = 1.0e3
[domain]
boundary = [[0, 0], [6, 0], [6, 6], [0, 6]]
[[cracks]]
points = [[3.1, 6.0], [3.1, 4.6]]
[water]
level = 6.0
[joints]
friction_angle = 30.0
[[supports]]
side = "bottom"
fix = "xy"
[[probes]]
name = "mouth"
point = [2.95, 5.9]
[[probes]]
name = "low"
point = [4.5, 1.0]
[fracture]
method = "sampled_stress"
r0 = 0.3
growth_length = 1.0
max_events = 2
[analysis]
dynamic = "off"
"""


def test_a_growing_wet_crack_in_contact_on_two_ranks_gives_one_rank_run(tmp_path):
    """The command line on 1 and 2 ranks: a water-filled crack in contact grows twice, across
    the ranks' rows; on 2 ranks the geometry is shared (windows), and the events, tips,
    contact states, probes and counts are one rank's."""
    import json

    from runner import run_cli
    scene = tmp_path / "wet.toml"
    scene.write_text(WET_CRACK)
    runs = {}
    for ranks in (1, 2):
        out = tmp_path / f"out{ranks}"
        r = run_cli([str(scene), "--out", str(out), "--quiet"], tmp_path, ranks=ranks)
        assert r.returncode == 0, r.stderr
        runs[ranks] = json.loads((out / "summary.json").read_text())
    one, two = runs[1], runs[2]
    assert one["geometry"] == "whole" and two["geometry"] == "windows"
    assert one["mesh"] == two["mesh"] and one["static"] == two["static"]
    assert one["contact"] == two["contact"] and len(one["events"]) == 2
    for a, b in zip(one["events"], two["events"]):
        np.testing.assert_allclose(a["to"], b["to"], rtol=0, atol=1e-9)
        assert a["K_I"] == pytest.approx(b["K_I"], rel=1e-8)
    assert [t["grows"] for t in one["tips"]] == [t["grows"] for t in two["tips"]]
    for name in ("mouth", "low"):
        for a, b in zip(one["probes"][name], two["probes"][name], strict=True):
            scale = np.abs(a["stress"]).max()
            np.testing.assert_allclose(a["stress"], b["stress"], rtol=0, atol=1e-8 * scale)
