"""The default solver by size: direct below DIRECT_MAX_UNKNOWNS, CG + GAMG from it on; the
command line and the scene's [solver] table still decide."""

from __future__ import annotations

import pytest
from petsc4py import PETSc

from pmm.solvers.options import (DEFAULTS, DIRECT_MAX_UNKNOWNS, GAMG_DEFAULTS, GAMG_PRODUCTS,
                                 ITERATIVE, apply_solver_options, choose_default_solver)

KEYS = {*DEFAULTS, *ITERATIVE, *GAMG_DEFAULTS, *GAMG_PRODUCTS, "pc_gamg_reuse_interpolation"}


@pytest.fixture
def options():
    opts = PETSc.Options()
    saved = {k: opts.getString(k) for k in KEYS if opts.hasName(k)}
    for k in KEYS:
        opts.delValue(k)
    yield opts
    for k in KEYS:
        opts.delValue(k)
    for k, v in saved.items():
        opts.setValue(k, v)


def test_small_system_is_solved_directly(options):
    choice = choose_default_solver(DIRECT_MAX_UNKNOWNS - 1, {})
    assert "direct" in choice
    assert apply_solver_options({})["pc_type"] == "lu"
    assert not options.hasName("mg_levels_ksp_max_it")


def test_large_system_gets_cg_and_gamg_for_elasticity(options):
    choice = choose_default_solver(DIRECT_MAX_UNKNOWNS, {})
    assert "GAMG" in choice
    got = apply_solver_options({})
    assert (got["ksp_type"], got["pc_type"]) == ("cg", "gamg")
    assert options.getString("ksp_norm_type") == "unpreconditioned"
    assert options.getString("mg_levels_ksp_type") == "chebyshev"


def test_large_unsymmetric_system_stays_direct(options):
    assert "not symmetric" in choose_default_solver(10 * DIRECT_MAX_UNKNOWNS, {}, symmetric=False)
    assert apply_solver_options({})["pc_type"] == "lu"


def test_user_choice_wins(options):
    options.setValue("pc_type", "gamg")                     # as if from the command line
    options.setValue("mg_levels_ksp_max_it", "5")
    assert choose_default_solver(10, {"ksp_type": "gmres"}).startswith("as given")
    assert options.getString("mg_levels_ksp_max_it") == "5"
    assert options.getString("mg_levels_pc_type") == "jacobi"     # filled: the user picked gamg
    assert apply_solver_options({"ksp_type": "gmres"})["ksp_type"] == "gmres"


def test_scene_table_beats_the_size_default(options):
    scene = {"ksp_rtol": "1e-12"}
    choose_default_solver(DIRECT_MAX_UNKNOWNS, scene)
    apply_solver_options(scene)
    assert options.getString("ksp_rtol") == "1e-12" and options.getString("pc_type") == "gamg"


def test_gamg_frees_its_intermediate_products_unless_the_user_says_otherwise(options):
    choose_default_solver(DIRECT_MAX_UNKNOWNS, {})
    assert options.getString("mat_product_clear") == "1"
    for key in KEYS:
        options.delValue(key)
    options.setValue("mat_product_clear", "0")              # the command line wins
    choose_default_solver(DIRECT_MAX_UNKNOWNS, {})
    assert options.getString("mat_product_clear") == "0"
    for key in KEYS:
        options.delValue(key)
    # re-using the interpolation forms the products again: they must stay
    choose_default_solver(DIRECT_MAX_UNKNOWNS, {"pc_gamg_reuse_interpolation": "true"})
    assert not options.hasName("mat_product_clear")
    for key in KEYS:
        options.delValue(key)
    assert "direct" in choose_default_solver(10, {})
    assert not options.hasName("mat_product_clear")
