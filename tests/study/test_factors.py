"""Factors from the command line, pyDOE3 designs and their alias structure."""

from __future__ import annotations

import numpy as np
import pytest

from guide_diagram.study import factors as fa
from guide_diagram.study.design import check_orthogonal


def test_parse_factors_canonical_levels():
    got = fa.parse_factors("path=A2,mixed stiffness=N,B2 k_nominal=20,80.0")
    assert got == {"path": ("A2", "mixed"), "stiffness": ("N", "U"), "k_nominal": ("20", "80")}
    assert fa.parse_factors("path=downhill,curve")["path"] == ("A0", "A1")
    for bad, match in (("path=A2", "2 distinct"), ("nope=1,2", "unknown factor"),
                       ("k_nominal=-1,2", "> 0"), ("stiffness=X,N", "D, N, U"),
                       ("path", "FACTOR=LEVEL"), ("yaw_stiffness=N,Q", "N, U, D, C")):
        with pytest.raises(ValueError, match=match):
            fa.parse_factors(bad)


def test_full_design_has_every_combination_and_no_aliases():
    d = fa.factor_design("full", fa.parse_factors("path=A2,mixed stiffness=N,U k_nominal=20,80"))
    assert len(d.codes) == 8 and len({tuple(r) for r in d.codes}) == 8
    assert d.runs()[0] == {**fa.DEFAULTS, "path": "A2", "stiffness": "N", "k_nominal": "20"}
    assert fa.alias_structure(d.codes, d.names) == []
    assert len(fa.testable_effects(d.codes, d.names)) == 6  # 3 mains + 3 two-ways


def test_l9_aliases_stiffness_with_path_by_damping():
    d = fa.factor_design("l9", fa.parse_factors("path=A0,A1,A2 stiffness=D,N,U damping=D,N,U"))
    assert check_orthogonal(d.codes)
    aliases = {tuple(a["effects"]): a["kind"] for a in fa.alias_structure(d.codes, d.names)}
    assert aliases[("stiffness", "path:damping")] == "confounded"
    assert aliases[("path", "stiffness:damping")] == "confounded"
    assert fa.testable_effects(d.codes, d.names) == [("path",), ("stiffness",), ("damping",)]
    assert "stiffness confounded with path:damping" in fa.describe_design(d)


def test_half_fraction_confounds_mains_with_two_ways():
    d = fa.factor_design("frac", fa.parse_factors("path=A2,mixed stiffness=N,U k_nominal=20,80"))
    assert len(d.codes) == 4 and check_orthogonal(d.codes)
    text = fa.describe_design(d)
    assert "k_nominal confounded with path:stiffness" in text and "a = bc" in text
    with pytest.raises(ValueError, match="2 levels"):
        fa.factor_design("frac", fa.parse_factors("path=A0,A1,A2 stiffness=N,U damping=N,U"))


def test_taguchi_picks_the_smallest_fitting_array():
    d = fa.factor_design("taguchi", fa.parse_factors(
        "path=A0,A1,A2 stiffness=D,N,U damping=D,N,U yaw_stiffness=N,C,U"))
    assert d.array == "L9(3^4)" and check_orthogonal(d.codes)
    d = fa.factor_design("taguchi", fa.parse_factors("stiffness=N,U damping=N,U alpha1=0.5,1"))
    assert d.array == "L4(2^3)"
    with pytest.raises(ValueError, match="design must be"):
        fa.factor_design("nope", {"path": ("A0", "A1")})


def test_partial_aliasing_is_reported():
    # Runs that are not orthogonal: an unbalanced two-factor design.
    codes = np.array([[0, 0], [0, 0], [0, 1], [1, 1]])
    aliases = fa.alias_structure(codes, ["x", "y"])
    kinds = {tuple(a["effects"]): a["kind"] for a in aliases}
    assert kinds[("x", "y")] == "partial"
