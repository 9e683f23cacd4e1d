"""Specification of brachio.placement: a base is a finite planar point and a hand, 0 or 1."""

from __future__ import annotations

import math

import pytest

from brachio import ParamsError
from brachio.placement import Base


def test_base_defaults_to_the_origin_and_the_support_hand():
    assert Base() == Base(0.0, 0.0, 0) and Base().at_origin and not Base(0.0, 1e-9).at_origin


@pytest.mark.parametrize(
    "fields, field",
    [({"x": math.nan}, "base.x"), ({"y": math.inf}, "base.y"), ({"x": "1"}, "base.x"), ({"hand": 2}, "base.hand"),
     ({"hand": True}, "base.hand")],
)  # fmt: skip
def test_bad_base_names_the_field_and_the_value(fields, field):
    with pytest.raises(ParamsError, match=field):
        Base(**fields)
