"""Shooter policies: what decides the shooter's action from its sensor, for a whole batch at once.

:mod:`~asi_design.shooters.registry` holds the policies by name, :mod:`~asi_design.shooters.scripted`
the scripted baselines (``random``, ``greedy``), :mod:`~asi_design.shooters.insider` the
attacker who knows the plan and the starting rooms (``insider``), :mod:`~asi_design.shooters.oracle`
the full-information worst case (``oracle``) and :mod:`~asi_design.shooters.ppo` the learned
shooter, whose network runs in numpy (no torch).
"""

from asi_design.shooters.insider import InsiderShooter
from asi_design.shooters.oracle import OracleShooter
from asi_design.shooters.registry import (
    SHOOTERS,
    Shooter,
    check_shooter,
    get_shooter,
    register_shooter,
    shooter_from_spec,
    shooter_label,
)
from asi_design.shooters.scripted import GreedyShooter, NoShooter, RandomShooter

__all__ = [
    "SHOOTERS",
    "GreedyShooter",
    "InsiderShooter",
    "NoShooter",
    "OracleShooter",
    "RandomShooter",
    "Shooter",
    "check_shooter",
    "get_shooter",
    "register_shooter",
    "shooter_from_spec",
    "shooter_label",
]
