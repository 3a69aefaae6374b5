"""The in-place splice of a piece table (pmm.geometry.pieces.Splice.apply with in_place):
the same table as a splice into new arrays, written into the array the old table is a view of
(no fresh memory) when it has room, into a new array with room otherwise."""

import numpy as np
import pytest

from pmm.geometry.pieces import Splice, copy_with_room, rows_for, with_room


def _splice(rng, n_old: int, n_tris: int) -> tuple[Splice, int]:
    """A random splice of a table of n_old rows: n_tris re-cut triangles (each 0-3 rows
    before, 0-3 after)."""
    lo = np.sort(rng.choice(n_old, size=n_tris, replace=False))
    width = np.minimum(rng.integers(0, 4, n_tris), np.diff(np.concatenate([lo, [n_old]])))
    hi = lo + width
    count = rng.integers(0, 4, n_tris)
    start = lo + np.concatenate([[0], np.cumsum(count - width)[:-1]])
    n_new = n_old + int(count.sum() - width.sum())
    return Splice(np.arange(n_tris) * 7, lo, hi, count, start, n_old, n_new), int(count.sum())


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("shape,dtype", [((), np.int64), ((3,), np.int64), ((2,), float),
                                         ((), bool), ((), object)])
def test_in_place_splice_equals_new_arrays(seed, shape, dtype):
    rng = np.random.default_rng(seed)
    n_old = int(rng.integers(1, 300))
    splice, n_add = _splice(rng, n_old, int(rng.integers(1, min(n_old, 9) + 1)))
    raw = rng.integers(0, 1000, (n_old,) + shape)
    new_raw = rng.integers(1000, 2000, (n_add,) + shape)
    old = raw.astype(dtype) if dtype is not object else np.array(
        [f"p{x}" for x in raw.ravel()], dtype=object).reshape(raw.shape)
    new = new_raw.astype(dtype) if dtype is not object else np.array(
        [f"n{x}" for x in new_raw.ravel()], dtype=object).reshape(new_raw.shape)
    expected = splice.apply(old, new)
    roomy = with_room(old, n_before=int(rng.integers(0, 8)))     # little room before: moves
    base = roomy.base
    got = splice.apply(roomy, new, in_place=True)
    assert np.array_equal(got, expected)
    if got.base is base:                          # written into the old array
        assert got.ctypes.data >= base.ctypes.data
    # no room (a plain array): a new array with room, the old one left alone
    plain = old.copy()
    got2 = splice.apply(plain, new, in_place=True)
    assert np.array_equal(got2, expected) and np.array_equal(plain, old)
    assert got2.base is not None and len(got2.base) > len(got2)


def test_in_place_splice_writes_no_new_array():
    """With room, the new table is a view of the old table's array."""
    rng = np.random.default_rng(5)
    old = with_room(np.arange(5000, dtype=np.int64))
    splice, n_add = _splice(rng, 5000, 6)
    got = splice.apply(old, np.full(n_add, -1, np.int64), in_place=True)
    assert got.base is old.base
    assert np.array_equal(got, splice.apply(np.arange(5000), np.full(n_add, -1)))


def test_old_ranges_from_the_new_table():
    """The old piece range of a triangle, from its new range and the splice, is what a
    search of the old table finds."""
    rng = np.random.default_rng(1)
    old_tri = np.sort(rng.integers(0, 400, 600))
    affected = np.unique(rng.choice(old_tri, 9))
    lo, hi = (np.searchsorted(old_tri, affected, side=s) for s in ("left", "right"))
    count = rng.integers(0, 4, len(affected))
    start = lo + np.concatenate([[0], np.cumsum(count - (hi - lo))[:-1]])
    splice = Splice(affected, lo, hi, count, start, len(old_tri),
                    len(old_tri) + int(count.sum() - (hi - lo).sum()))
    new_tri = splice.apply(old_tri, np.repeat(affected, count))
    near = np.arange(0, 401)
    nlo, nhi = (np.searchsorted(new_tri, near, side=s) for s in ("left", "right"))
    olo, ohi = splice.old_ranges(near, nlo, nhi)
    assert np.array_equal(olo, np.searchsorted(old_tri, near, side="left"))
    assert np.array_equal(ohi, np.searchsorted(old_tri, near, side="right"))


def test_rows_for_and_copy_keep_the_room():
    a = with_room(np.arange(30).reshape(10, 3))
    c = copy_with_room(a)
    assert np.array_equal(c, a) and c.base is not a.base and len(c.base) == len(a.base)
    out = rows_for(a, 12, in_place=True)
    assert out.base is a.base and out.ctypes.data == a.ctypes.data
    fresh = rows_for(a, 12, in_place=False)
    assert fresh.base is not a.base and fresh.shape == (12, 3)
