"""A study folder's files: names that cannot collide (issue 20)."""

from __future__ import annotations

from pathlib import Path

import pytest

from granjam.study.storage import batch_path, checkpoint_path, gamma_name, part_path


@pytest.mark.parametrize("gamma", [1.0, 1.0000001, 0.173, 0.1234567, 1.414, 1e-7, 0.30000000000000004])
def test_a_gamma_name_reads_back_as_the_same_gamma(gamma):
    assert float(gamma_name(gamma)[1:]) == gamma


def test_gammas_that_agree_to_six_digits_get_their_own_files():
    a, b = 1.0, 1.0000001
    folder = Path("study")
    assert gamma_name(a) == "g1" and gamma_name(0.173) == "g0.173"  # the names studies have always had
    assert checkpoint_path(folder, a, 0) != checkpoint_path(folder, b, 0)
    assert part_path(folder, "series", a, 0, 0, 5) != part_path(folder, "series", b, 0, 0, 5)
    assert batch_path(folder, a, 0, 5) != batch_path(folder, b, 0, 5)
