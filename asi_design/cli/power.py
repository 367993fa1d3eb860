"""``asi-design power``: how small a difference between designs a batch of runs can detect.

Before spending hours on a batch, an engineer should know whether K variants x N runs can tell
the designs apart at all. This prints the sensitivity analysis the study ran in G*Power: the
smallest Cohen's f (and the study's d = 2 f, and eta_p2) a one-way ANOVA detects with the given
alpha and power. ``--effect F`` turns it round and prints the power for that f instead.
"""

from __future__ import annotations

import argparse

from asi_design.analysis.stats import anova_power, effect_from_eta, sensitivity_f
from asi_design.cli._common import emit_json, positive_int

__all__ = ["register"]


def _probability(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not 0.0 < value < 1.0:
        raise argparse.ArgumentTypeError(f"must be strictly between 0 and 1, got {value}")
    return value


def _nonnegative(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not value >= 0.0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "power",
        help="smallest effect a batch can detect (ANOVA sensitivity)",
        description="Sensitivity analysis of a one-way ANOVA over K design variants with N runs each "
        "(noncentral F, as G*Power computes it). The study's 22 x 100 gives f = 0.099.",
    )
    p.add_argument("--groups", "-k", type=positive_int, required=True, metavar="K", help="number of variants compared")
    p.add_argument("--runs", "-n", type=positive_int, required=True, metavar="N", help="runs per variant (total N x K)")
    p.add_argument("--alpha", type=_probability, default=0.05, help="significance level (default 0.05)")
    p.add_argument("--power", type=_probability, default=0.8, help="required power (default 0.8)")
    p.add_argument(
        "--effect",
        type=_nonnegative,
        metavar="F",
        help="print the power to detect this Cohen's f instead of the detectable f",
    )
    p.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    k, n_total = args.groups, args.groups * args.runs
    out: dict = {
        "groups": k,
        "runs_per_group": args.runs,
        "n_total": n_total,
        "df_between": k - 1,
        "df_within": n_total - k,
        "alpha": args.alpha,
    }
    if args.effect is None:
        f = sensitivity_f(k, n_total, alpha=args.alpha, power=args.power)
        out["power"] = args.power
    else:
        f = args.effect
        out["power"] = anova_power(f, k, n_total, alpha=args.alpha)
    eta = f * f / (1.0 + f * f)
    out.update(f=f, d=effect_from_eta(eta)[1], eta_p2=eta)
    if args.json:
        emit_json(args, out)
        return 0
    if args.quiet:  # the one number asked for
        print(f"{f:.4f}" if args.effect is None else f"{out['power']:.4f}")
        return 0
    print(f"{k} groups x {args.runs} runs (N = {n_total}), alpha = {args.alpha:g}")
    if args.effect is None:
        print(f"detectable with power {args.power:g}: f = {f:.3f}, d = {out['d']:.3f}, eta_p2 = {eta:.4f}")
    else:
        print(f"power to detect f = {f:.3f} (d = {out['d']:.3f}, eta_p2 = {eta:.4f}): {out['power']:.3f}")
    return 0
