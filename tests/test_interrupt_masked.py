"""A signal that lands inside an assembly: the clean-up on the way out fails with PETSc's own
error ("Cannot mix add values and insert values"); the run must still say it was interrupted,
not report that error as its failure."""

from __future__ import annotations

import pytest

pytest.importorskip("petsc4py")


def _masked() -> BaseException:
    try:
        try:
            raise KeyboardInterrupt
        finally:
            raise RuntimeError("error code 73: Cannot mix add values and insert values")
    except BaseException as err:    # noqa: BLE001 - the masking error, as analysis.run sees it
        return err


def test_the_interruption_behind_a_clean_up_error_is_found():
    from pmm.analysis import _interruption

    err = _masked()
    assert isinstance(err, RuntimeError)
    assert isinstance(_interruption(err), KeyboardInterrupt)


def test_an_error_without_an_interruption_stays_itself():
    from pmm.analysis import _interruption

    try:
        try:
            raise ValueError("first")
        finally:
            raise RuntimeError("second")
    except RuntimeError as err:
        assert _interruption(err) is err
