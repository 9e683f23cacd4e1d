"""A wall-time budget for one run (brachio.robustness.budget)."""

import time

import pytest

from brachio import BrachioError
from brachio.robustness.budget import BudgetExceeded, call_with_budget


def _square(x):
    return x * x


def _sleep(seconds):
    time.sleep(seconds)
    return seconds


def _fail(_):
    raise RuntimeError("boom")


def test_a_call_within_budget_returns_its_result():
    """The child's result comes back to the parent."""
    assert call_with_budget(_square, 7, 10.0) == 49


def test_a_call_over_budget_is_killed():
    """A call that outlives its budget raises BudgetExceeded, well before it would have ended."""
    start = time.monotonic()
    with pytest.raises(BudgetExceeded, match="0.3 s"):
        call_with_budget(_sleep, 30.0, 0.3)
    assert time.monotonic() - start < 10.0


def test_an_exception_in_the_child_names_itself():
    """An exception in the child comes back as a BrachioError naming its type and message."""
    with pytest.raises(BrachioError, match="RuntimeError: boom"):
        call_with_budget(_fail, None, 10.0)
