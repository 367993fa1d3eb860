"""RunStore.numbers: a numeric metric read by SQLite, the same values as decoding every row."""

from __future__ import annotations

import math

from asi_design.runs.store import RunStore


def test_numbers_match_the_decoded_metric_and_respect_the_range(tmp_path):
    store = RunStore(tmp_path / "runs.sqlite")
    store.open_batch({"kind": "t"})
    store.add_variant("v", config={"a": 1})
    rows = [
        {"run_index": i, "seed": i, "metrics": {"harm_rate": i / 7, "t90": None if i == 3 else 10.0 + i, "flag": True}}
        for i in (0, 1, 2, 3, 5, 6)
    ]
    rows.append({"run_index": 4, "seed": 4, "metrics": {"harm_rate": math.nan, "t90": 1.5, "flag": False}})
    store.add_runs("v", rows)
    assert store.numbers("v", "harm_rate")[:4] == [0.0, 1 / 7, 2 / 7, 3 / 7]
    assert store.numbers("v", "harm_rate")[4] is None  # NaN is stored as null
    assert store.numbers("v", "t90") == [x if isinstance(x, float) else None for x in store.metric("v", "t90")]
    assert store.numbers("v", "t90", start=2, stop=5) == [12.0, None, 1.5]
    assert store.numbers("v", "flag") == [None] * 7  # not a number
    assert store.numbers("v", "missing") == [None] * 7
    assert store.numbers("other", "harm_rate") == []
    store.close()
