"""``quiet_heap``: what exists on entry is out of the collector's sight, and back on exit."""

from __future__ import annotations

import gc
import inspect

import pytest

from asi_design.analysis.report import evaluate_report
from asi_design.core.heap import quiet_heap, quietly


def test_the_heap_is_frozen_inside_and_given_back_after():
    assert gc.get_freeze_count() == 0
    with quiet_heap():
        frozen = gc.get_freeze_count()
        assert frozen > 1000  # the imported libraries' objects, at least
    assert gc.get_freeze_count() == 0
    with pytest.raises(ValueError), quiet_heap():
        raise ValueError("given back on an error too")
    assert gc.get_freeze_count() == 0


def test_a_quiet_function_keeps_its_name_signature_and_result():
    @quietly
    def f(a, *, b=2):
        """Doc."""
        return a + b + gc.get_freeze_count() * 0

    assert f(1) == 3 and f.__name__ == "f" and f.__doc__ == "Doc."
    assert list(inspect.signature(f).parameters) == ["a", "b"]
    assert "batch" in inspect.signature(evaluate_report).parameters
