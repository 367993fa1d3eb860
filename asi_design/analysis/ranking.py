"""Which of several designs can be told apart, and how likely each is the safest.

A bare ranking of means invites reading the order as a finding, although designs a point apart
swap places from seed to seed. For a batch or a study this module gives, per rate:

- a **compact letter display** (Piepho, *An algorithm for a letter-based representation of
  all-pairwise comparisons*, J. Comput. Graph. Stat. 2004): designs that share a letter cannot
  be told apart by the pairwise tests (paired t with Holm's correction in a paired batch, Tukey
  HSD for independent groups); designs with no letter in common differ;
- the **probability that each design is the safest** (lowest harm, highest evacuation), by
  bootstrap over the runs: the runs of a paired batch are resampled together (run ``i`` of every
  design at once, keeping the pairing), those of independent groups design by design. It says
  how sure the top of the ranking is: 0.3 for the "best" design means the runs cannot single one out.

>>> letters_from_pairs(["a", "b", "c"], {("a", "c")})
{'a': 'a', 'b': 'ab', 'c': 'b'}
"""

from __future__ import annotations

import math
import string
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from asi_design.analysis import paired as pr
from asi_design.analysis import stats as st
from asi_design.analysis.summary import VariantRuns, common_runs, metric_values, shared_values
from asi_design.analysis.verdicts import VerdictRules

__all__ = ["BOOTSTRAP_DRAWS", "letters_from_pairs", "prob_best", "ranking"]

BOOTSTRAP_DRAWS = 2000
"""Bootstrap resamples behind each probability of being the safest (its Monte Carlo SE is at most 1.1 points)."""


def letters_from_pairs(names: Sequence[str], differ: Iterable[tuple[str, str]]) -> dict[str, str]:
    """Piepho's insert-and-absorb letters: names in ``differ`` pairs get no common letter.

    ``names`` in display order (best first): letters are handed out in that order, so the first
    design's group is ``a``.
    """
    order = {n: k for k, n in enumerate(names)}
    groups: list[set[str]] = [set(names)]
    for a, b in differ:
        nxt: list[set[str]] = []
        for g in groups:
            if a in g and b in g:
                nxt += [g - {a}, g - {b}]
            else:
                nxt.append(g)
        # absorb: drop a group contained in another (and duplicates)
        nxt = [g for g in nxt if g]
        kept: list[set[str]] = []
        for g in sorted(nxt, key=len, reverse=True):
            if not any(g <= h for h in kept):
                kept.append(g)
        groups = kept
    groups.sort(key=lambda g: sorted(order[n] for n in g))  # letters follow the display order
    letters = _letter_names(len(groups))
    out: dict[str, list[str]] = {n: [] for n in names}
    for letter, g in zip(letters, groups):  # groups in letter order, so each name's letters come sorted
        for n in g:
            out[n].append(letter)
    return {n: "".join(out[n]) for n in names}


def _letter_names(k: int) -> list[str]:
    base = list(string.ascii_lowercase) + list(string.ascii_uppercase)
    if k <= len(base):
        return base[:k]
    return base + [f"{base[i // len(base)]}{base[i % len(base)]}" for i in range(k - len(base))]


def prob_best(
    values: Sequence[np.ndarray], *, paired: bool, lower_is_better: bool, seed: int = 0, draws: int = BOOTSTRAP_DRAWS
) -> list[float]:
    """P(each design has the best mean) by bootstrap over runs; ties share the win equally.

    Args:
        values: per design, its per-run values; in a paired batch of equal length, run ``i`` of each.
        paired: resample runs jointly (equal lengths needed), else each design on its own.
    """
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0xB357]))
    k = len(values)
    means = np.empty((draws, k))
    if paired:
        m = np.column_stack([np.asarray(v, float) for v in values])
        n = m.shape[0]
        for lo in range(0, draws, 250):  # a block at a time: draws x n x k floats would be large for big studies
            idx = rng.integers(0, n, size=(min(250, draws - lo), n))
            means[lo : lo + idx.shape[0]] = m[idx].mean(axis=1)
    else:
        for j, v in enumerate(values):
            v = np.asarray(v, float)
            means[:, j] = v[rng.integers(0, v.size, size=(draws, v.size))].mean(axis=1)
    best = means.min(axis=1, keepdims=True) if lower_is_better else means.max(axis=1, keepdims=True)
    wins = np.isclose(means, best, rtol=0, atol=1e-12)
    return (wins / wins.sum(axis=1, keepdims=True)).mean(axis=0).tolist()


def _pairwise_shared(runs: Sequence[VariantRuns], metric: str, *, alpha: float) -> tuple[list[dict], list[tuple]]:
    """Every pair by paired t-test over the runs both have (all of them, or fewer where ``--decide``
    stopped designs at different counts), Holm-adjusted over the pairs."""
    rows = []
    for i in range(len(runs)):
        for j in range(i + 1, len(runs)):
            a, b = shared_values(runs[i], runs[j], metric)
            p = pr.paired_difference(a, b).p if a.size >= 2 else float("nan")
            rows.append({"a": runs[i].name, "b": runs[j].name, "p": p})
    for row, adj in zip(rows, pr.holm([r["p"] for r in rows])):
        row["reject"] = bool(adj < alpha) if adj == adj else False
    return rows, [(r["a"], r["b"]) for r in rows if r["reject"]]


def ranking(
    runs: Sequence[VariantRuns], metric: str, *, paired: bool, seed: int = 0, alpha: float = 0.05
) -> dict[str, Any]:
    """Designs from safest to least safe on ``metric``, with letters and P(safest), as plain data.

    Paired batches compare run by run (paired t with Holm's correction over all pairs; where
    ``--decide`` stopped designs at different counts, each pair over the runs both have, and
    P(safest) over the runs all designs have, ``p_safest_runs``). Independent groups use Tukey HSD.
    """
    lower = VerdictRules.safer_sign(metric) < 0
    names = [vr.name for vr in runs]
    equal = len({tuple(vr.run_indices or range(vr.n)) for vr in runs}) == 1
    vals = [metric_values(vr, metric) for vr in runs]
    means = [float(v.mean()) for v in vals]
    order = sorted(range(len(runs)), key=lambda j: means[j] if lower else -means[j])
    if paired:
        pairs, differ = _pairwise_shared(runs, metric, alpha=alpha)
        test = "paired t-tests" + ("" if equal else " on the runs each pair shares") + ", Holm-adjusted over all pairs"
    else:
        pairs = st.tukey_hsd(dict(zip(names, vals)), alpha=alpha)
        differ = [(p.a, p.b) for p in pairs if p.reject]
        test = "Tukey HSD"
    letters = letters_from_pairs([names[j] for j in order], differ)
    if paired:  # resample the runs every design has, jointly, so the pairing stays
        keep = common_runs(runs)
        shared = [v[k] for v, k in zip(vals, keep)]
        best = (
            prob_best(shared, paired=True, lower_is_better=lower, seed=seed)
            if len(keep[0]) >= 2
            else [math.nan] * len(runs)
        )
    else:
        best = prob_best(vals, paired=False, lower_is_better=lower, seed=seed)
    best_runs = None if equal or not paired else len(keep[0])
    rows = [
        {
            "variant": names[j],
            "mean": means[j],
            "n": int(vals[j].size),
            "letters": letters[names[j]],
            "p_safest": best[j],
        }
        for j in order
    ]
    top = rows[0]["letters"]
    tied = [r["variant"] for r in rows if set(r["letters"]) & set(top)]
    return {
        "metric": metric,
        "test": test,
        "pairs": len(pairs),
        "pairs_differ": len(differ),
        "groups": len({ch for r in rows for ch in r["letters"]}),
        "rows": rows,
        "cannot_tell_from_safest": tied,
        "bootstrap_draws": BOOTSTRAP_DRAWS,
        "p_safest_runs": best_runs,
    }
