"""The horizon's kernels that are no term's (controllers.kernels)."""

import numpy as np
import pytest

from brachio.controllers.kernels import all_finite, clipped_step, total_and_largest, transposed_product


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("where", ["a", "b", "a_transposed"])
def test_all_finite_finds_one_bad_entry_anywhere(bad, where):
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(7, 5)), rng.normal(size=11)
    assert all_finite(a, b) and all_finite(a.T, b)  # C- and F-ordered
    if where == "a":
        a[6, 4] = bad
    elif where == "b":
        b[0] = bad
    else:
        a[3, 1] = bad
        a = a.T
    assert not all_finite(a, b)


def test_all_finite_takes_the_largest_finite_numbers_and_empty_arrays():
    big = np.full((2, 3), np.finfo(float).max)
    assert all_finite(big, -big.reshape(-1))
    assert all_finite(np.zeros((0, 3)), np.zeros(0))


def test_reductions_and_steps():
    assert total_and_largest(np.array([1.0, -3.0, 0.5])) == (-1.5, 3.0)
    us = np.array([[0.0, 1.0], [2.0, -2.0]])
    out = clipped_step(us, np.array([1.0, 1.0, 1.0, -1.0]), 0.5, np.array([-1.0, -1.0]), np.array([1.0, 1.0]))
    np.testing.assert_array_equal(out, [[0.5, 1.0], [1.0, -1.0]])
    A, P, out = np.arange(9.0).reshape(3, 3), np.eye(3) * 2, np.empty((3, 3))
    transposed_product(A, P, out)
    np.testing.assert_array_equal(out, A.T @ P)
