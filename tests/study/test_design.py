"""Tests of the study design: Table I (L9), the full factorial, orthogonality."""

from __future__ import annotations

import pytest

from guide_diagram.study import design as study_design


def test_l9_design_is_table_i():
    design = study_design.l9_design()
    assert [t.test for t in design] == list(range(1, 10))
    assert [t.label for t in design] == [
        "A0B0C0", "A0B1C1", "A0B2C2", "A1B1C0", "A1B2C1",
        "A1B0C2", "A2B2C0", "A2B0C1", "A2B1C2",
    ]
    # Table I, test 4: curve, constant stiffness, damping eq. 3 (increasing downhill).
    t4 = design[3]
    assert (t4.path_name, t4.stiffness_policy, t4.damping_policy) == ("curve", "N", "D")
    # Test 7: uphill, stiffness eq. 2 (increasing uphill), damping eq. 3.
    t7 = design[6]
    assert (t7.path_name, t7.stiffness_policy, t7.damping_policy) == ("uphill", "U", "D")
    assert [t.path_name for t in design[:3]] == ["downhill"] * 3


def test_designs_are_orthogonal_and_full_factorial_is_complete():
    assert study_design.check_orthogonal(study_design.l9_design())
    full = study_design.full_factorial_design()
    assert len(full) == 27
    assert len({t.label for t in full}) == 27
    assert [t.test for t in full] == list(range(1, 28))
    assert study_design.check_orthogonal(full)


def test_check_orthogonal_rejects_unbalanced_designs():
    broken = study_design.design_matrix(study_design.l9_design())
    broken[0, 2] = 1  # test 1 becomes A0B0C1: the (A0, C1) pair now appears twice
    assert not study_design.check_orthogonal(broken)
    assert not study_design.check_orthogonal(study_design.full_factorial_design()[:9])  # A0


def test_design_tests_names_the_two_designs():
    assert study_design.design_tests("l9") == study_design.l9_design()
    assert study_design.design_tests("full") == study_design.full_factorial_design()
    assert study_design.DESIGNS == ("l9", "full")
    with pytest.raises(ValueError, match="design must be one of"):
        study_design.design_tests("l27")


def test_levels_name_their_policies_and_labels():
    t = study_design.StudyTest(test=1, path=2, stiffness=0, damping=1)
    assert (t.label, t.path_name, t.stiffness_policy, t.damping_policy) == (
        "A2B0C1", "uphill", "D", "N")
    assert [t.level(f) for f in study_design.FACTORS] == [2, 0, 1]
    assert study_design.level_labels("damping") == ("C0", "C1", "C2")
    with pytest.raises(ValueError, match="factor must be one of"):
        t.level("speed")
