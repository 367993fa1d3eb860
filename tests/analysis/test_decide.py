"""``--decide``'s level spending: it adds up to alpha, and keeps ten looks at the runs honest.

The rounds themselves, their resumption after SIGKILL and the counts they reach are checked on
real runs in ``tests/cli/test_verdicts.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as sps

from asi_design.analysis.decide import spent


def test_spending_adds_up_to_alpha_and_keeps_sequential_looks_honest():
    looks = [spent(n, 500, 0.05) for n in range(50, 501, 50)]
    assert looks[-1] == 0.05 and all(b > a for a, b in zip(looks, looks[1:]))
    assert spent(50, 500, 0.05) == pytest.approx(0.05 * math.log(1 + (math.e - 1) * 0.1))
    # ten looks at nominal 5 % each would err about 20 % of the time; the spent levels keep it within 5 %
    rng = np.random.default_rng(9)
    trials, naive, spending = 1500, 0, 0
    for _ in range(trials):
        d = rng.normal(0, 7, 500)
        hit_naive = hit_spent = False
        before = 0.0
        for k, n in enumerate(range(50, 501, 50)):
            x = d[:n]
            p = 2 * sps.t.sf(abs(x.mean() / (x.std(ddof=1) / math.sqrt(n))), n - 1)
            hit_naive |= p <= 0.05
            hit_spent |= p <= looks[k] - before
            before = looks[k]
        naive += hit_naive
        spending += hit_spent
    assert naive / trials > 0.12
    assert spending / trials <= 0.05 + 3 * math.sqrt(0.05 * 0.95 / trials)
