"""The kernel's shortcuts against the plain computation they stand in for.

The step fuses the observation into its occupant pass, walks a live-occupant list instead of
every slot, reads byte-sized next-hop directions and, on power-of-two cells, multiplies where
it used to divide. Each shortcut is meant to change no number; these tests hold it to that.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from asi_design.shooters import get_shooter
from asi_design.sim import SimConfig, Simulator, run_episodes, simulator
from asi_design.sim import _state as K
from asi_design.sim.config import STUDY_OCCUPANTS
from asi_design.sim.pool import (
    LF_INV_CELL,
    LI_GOAL_OFF,
    LI_HIDE_OFF,
    LayoutPool,
    PoolArrays,
    _exact_inverse,
    _hop_directions,
)
from asi_design.world.ascii import demo_office


@pytest.fixture(scope="module")
def office():
    return demo_office(cell=0.5, occupants=60)


def _random_run(sim: Simulator, steps: int, seed: int = 0):
    """Step with random actions; yield after every step (for invariants)."""
    rng = np.random.default_rng(seed)
    sim.reset()
    for _ in range(steps):
        out = sim.step(rng.integers(0, 5, sim.n_envs))
        yield out


def test_the_kernel_takes_its_arrays_by_name(office):
    # the pool, the state and the outputs reach the kernel as NamedTuples of the simulator's own
    # arrays (views, no copies), so no stage depends on an argument order
    sim = Simulator(office, config=SimConfig(occupants=60), n_envs=2, seed=0)
    args = sim.pool.kernel_args()
    assert isinstance(args, PoolArrays)
    assert all(getattr(args, name) is getattr(sim.pool, name) for name in PoolArrays._fields)
    assert isinstance(sim._st, K.SimState) and isinstance(sim._out, K.StepOutput)
    assert all(getattr(sim._st, name) is getattr(sim, "_" + name) for name in K.SimState._fields)
    assert all(getattr(sim._out, name) is getattr(sim, "_" + name) for name in K.StepOutput._fields)
    assert sim._scratch.shape[1] == K.N_SC


@pytest.mark.parametrize("parallel", [False, True])
def test_every_build_hands_back_each_episodes_key(office, parallel):
    # the threaded builds get their NamedTuples from a serial entry point: built inside a
    # parallel=True function (numba 0.68), writes through them were lost, fin_key among them
    from asi_design.sim.simulator import run_key

    recs = run_episodes(
        office, get_shooter("greedy"), n_runs=6, seed=4, config=SimConfig(time_cap=10.0), n_envs=3, parallel=parallel
    )
    assert [r.episode_key for r in recs] == [K.episode_key(run_key(4), k) for k in range(6)]


def test_fused_observation_equals_one_computed_from_the_state(office):
    sim = Simulator(office, config=SimConfig(occupants=60), n_envs=16, seed=3)
    compared = saw_occupant = 0
    R = sim.config.n_rays
    for obs, _r, term, trunc in _random_run(sim, 150):
        fresh = sim.observe()  # the stand-alone path: rays and every live occupant from scratch
        running = ~(term | trunc)
        np.testing.assert_array_equal(obs[running], fresh[running])
        compared += int(running.sum())
        saw_occupant += int((obs[running, 2 : R * 5 : 5] > 0).sum())
    assert compared > 1000 and saw_occupant > 100


@pytest.mark.parametrize("occupant_model", ["study", "behavioural"])
def test_live_list_holds_exactly_the_occupants_still_in_play(office, occupant_model):
    # the study's occupants walk into hiding places at once; the product's hide only from a shooter
    # they know of, so a greedy shooter (which shoots) drives that run
    cfg = SimConfig(occupants=60, **(STUDY_OCCUPANTS if occupant_model == "study" else {}))
    sim = Simulator(office, config=cfg, n_envs=8, seed=5)
    dropped = seen_sheltered = 0
    greedy = get_shooter("greedy")
    rng = np.random.default_rng(1)
    obs = sim.reset()
    for _ in range(200 if occupant_model == "study" else 600):
        obs, *_ = sim.step(
            rng.integers(0, 5, sim.n_envs) if occupant_model == "study" else greedy.act(obs, sim.policy_state)
        )
        for i in range(sim.n_envs):
            n = int(sim._e_i[i, K.EI_NOCC])
            live = sim._olive[i, : sim._e_i[i, K.EI_NLIVE]]
            st = sim._ost[i, :n]
            t_next = sim._e_i[i, K.EI_STEP] * cfg.dt
            lay = sim.pool.lay_i[sim._e_i[i, K.EI_LAYOUT]]
            sheltered = st == K.ST_SHELTERED
            place = sim.pool.goal_target[lay[LI_GOAL_OFF] + sim._ogoal[i, :n][sheltered].astype(np.int64)]
            safe_from = np.full(n, np.inf)
            safe_from[sheltered] = sim.pool.hide_prot[lay[LI_HIDE_OFF] + place]
            in_play = (st == K.ST_ACTIVE) | (sheltered & (t_next < safe_from))
            seen_sheltered += int(sheltered.sum())
            assert live.tolist() == np.flatnonzero(in_play).tolist()  # same set, slot order
            dropped += n - live.size
    assert dropped > 0  # evacuations and harm did happen
    assert seen_sheltered > 0


def test_multiplying_by_an_exact_inverse_changes_no_record(office, monkeypatch):
    cfg = SimConfig(time_cap=60.0)
    ref = run_episodes(office, get_shooter("greedy"), n_runs=12, seed=2, config=cfg)
    assert LayoutPool.build([office]).lay_f[0, LF_INV_CELL] == 2.0  # 0.5 m cells: the multiply path
    build = LayoutPool.build.__func__

    def division_path(cls, worlds):
        pool = build(cls, worlds)
        pool.lay_f[:, LF_INV_CELL] = 0.0  # force the division path on the same world
        return pool

    monkeypatch.setattr(LayoutPool, "build", classmethod(division_path))
    monkeypatch.setattr(simulator, "_POOLS", {})  # the pools kept for this world would skip the patched build
    got = run_episodes(office, get_shooter("greedy"), n_runs=12, seed=2, config=cfg)
    assert Simulator(office, config=cfg).pool.lay_f[0, LF_INV_CELL] == 0.0
    assert [json.dumps(r.to_dict(), sort_keys=True) for r in got] == [
        json.dumps(r.to_dict(), sort_keys=True) for r in ref
    ]


@pytest.mark.parametrize(
    "cell, inverse", [(0.25, 4.0), (0.5, 2.0), (1.0, 1.0), (2.0, 0.5), (0.3, 0.0), (0.1, 0.0), (0.05, 0.0)]
)
def test_exact_inverse_only_for_powers_of_two(cell, inverse):
    assert _exact_inverse(cell) == inverse


def test_hop_directions_decode_to_the_next_hop_cells(office):
    _grid, nav = office
    hop = nav.next_hop
    G, ny, nx = hop.shape
    codes = _hop_directions(hop).reshape(G, ny * nx).astype(np.int64)
    here = np.arange(ny * nx)
    ok = hop.reshape(G, -1) >= 0
    assert (codes[~ok] == -1).all()
    d_row, d_col = codes // 3 - 1, codes % 3 - 1
    decoded = (here // nx + d_row) * nx + here % nx + d_col
    np.testing.assert_array_equal(decoded[ok], hop.reshape(G, -1)[ok])
    assert (codes[ok & (hop.reshape(G, -1) == here)] == K.DIR_SELF).all()
    assert ok.sum() > 1000


def test_a_hop_that_is_not_a_neighbour_is_refused():
    hop = np.full((1, 3, 3), -1, np.int64)
    hop[0, 0, 0] = 8  # (0, 0) -> (2, 2): two cells away
    from asi_design.core.errors import SimulationError

    with pytest.raises(SimulationError, match="not a neighbouring cell"):
        _hop_directions(hop)


def test_near_exit_flag_marks_exit_cells_and_their_eight_neighbours(office):
    from asi_design.sim.pool import F_NEAR_EXIT

    grid, _nav = office
    pool = LayoutPool.build([office])
    near = (pool.cell_flags[: grid.ny * grid.nx] & F_NEAR_EXIT).reshape(grid.ny, grid.nx) > 0
    exits = np.argwhere(grid.exit_id >= 0)
    assert len(exits) > 0
    rows, cols = np.indices(grid.shape)
    cheb = np.full(grid.shape, np.inf)
    for r, c in exits:
        cheb = np.minimum(cheb, np.maximum(abs(rows - r), abs(cols - c)))
    np.testing.assert_array_equal(near, cheb <= 1)


@pytest.mark.parametrize(
    "given, expect",
    [
        ({}, {"GOMP_SPINCOUNT": "30000", "KMP_BLOCKTIME": "1", "OMP_WAIT_POLICY": None}),
        ({"OMP_WAIT_POLICY": "PASSIVE"}, {"GOMP_SPINCOUNT": None, "KMP_BLOCKTIME": None, "OMP_WAIT_POLICY": "PASSIVE"}),
        ({"KMP_BLOCKTIME": "0"}, {"GOMP_SPINCOUNT": None, "KMP_BLOCKTIME": "0", "OMP_WAIT_POLICY": None}),
    ],
)
def test_openmp_waiting_is_bounded_unless_the_user_chose(given, expect):
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k not in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT", "KMP_BLOCKTIME")}
    code = (
        "import json, os, asi_design.sim.kernel; "
        "print(json.dumps({k: os.environ.get(k) for k in ('GOMP_SPINCOUNT', 'KMP_BLOCKTIME', 'OMP_WAIT_POLICY')}))"
    )
    out = subprocess.run([sys.executable, "-c", code], env={**env, **given}, capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == expect
