"""What an insider knows, as a learned shooter's input: the rooms where people sat, and the way there.

The ``insider`` shooter (:mod:`asi_design.shooters.insider`) harms twice what the PPO shooter
does on the reference office because it knows the plan and the starting rooms: it walks to the
room with the most people per second of walking, never to one it has searched. The ray sensor
and the visit map give a learned policy neither. :class:`RoomMemory` gives it both, as nine
values per step (``MemoryMap.rooms``):

- for the **best** room not yet entered (the most people it held at the start per second of
  walking, ``people / (walk / speed + 1 s)``, as the insider scores them): the direction of the
  next leg of the walk there (ahead and right, a unit vector in the shooter's frame: toward the
  next node of the building graph on the way, or the room's own point once that node is the
  room), the walk's length (``room_range`` metres = 1, clipped) and the people it held
  (:data:`ROOM_PEOPLE` = 1, clipped). With ``portals`` (``MemoryMap.room_portals``) the
  direction aims along the walk instead: at the farthest of the next :data:`PORTAL_HOPS`
  openings on the way (:func:`asi_design.sim.rooms.room_portals`: doorways, where one corridor
  segment meets the next) and then the room's point that the shooter can walk to in a straight
  line (:func:`asi_design.sim.straight.segment_clear`), the first opening when it can walk to
  none. A node's point is often around a corner, so the old direction led into walls; the
  openings are where the walk passes;
- the same four for the **second best** (so the policy can weigh a near room against a full one);
- the fraction of the episode's starting occupants who sat in rooms it has not entered yet.

What it reads, and when: the plan (the building graph's rooms and the walking table of
:func:`asi_design.sim.rooms.room_graph`), and the occupants' **starting** cells once, at the
episode's first step, counted per room (the insider's "counts, not positions"). After that only
where the shooter stands: a room counts as entered once the shooter stands on one of its cells
(a corridor segment too). Rooms of zero people, doors, exits and hiding places never appear.
A room a walk cannot reach (a locked door is not known to it) stays in the table: the policy
learns that from its rays, as an insider would at the door.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from asi_design.sim.pool import LF_CELL, LF_X0, LF_Y0, LI_CELL_OFF, LI_NNODES, LI_NODE_OFF, LI_NX, LI_NY
from asi_design.sim.rooms import room_graph, room_portals
from asi_design.sim.straight import clearance, segment_clear

__all__ = ["PORTAL_HOPS", "PORTAL_SPACING", "ROOM_PEOPLE", "ROOM_VALUES", "RoomMemory"]

ROOM_VALUES = 9  # best room: ahead, right, walk, people; the second best the same; the share left
ROOM_PEOPLE = 10.0  # people in a room that read as 1
PORTAL_HOPS = 6  # openings along the walk the portal aim looks at (a room is cut into several nodes)
PORTAL_SPACING = 0.5  # cells between the samples of a straight walk to an opening (the corner rule holds at <= 1)
_NO_PORTALS = np.full(1, np.nan, np.float32)
_NO_CLOCK = np.zeros(1, np.float64)  # the kernel reads the time only for the portals' straight walks
_NO_CLEAR = np.zeros(1, np.uint8)  # nor the clearance (asi_design.sim.straight.clearance)


class RoomMemory:
    """Per env, the people each room held at the start and the rooms entered since (see the module docstring)."""

    def __init__(self, n_envs: int, room_range: float, *, portals: bool = False):
        self.n_envs = int(n_envs)
        self.room_range = float(room_range)
        self.portals = bool(portals)
        self._pool = None
        self.people = np.zeros((self.n_envs, 1), np.float32)
        self.entered = np.zeros((self.n_envs, 1), np.uint8)
        self.total = np.zeros(self.n_envs, np.float64)  # the episode's occupants in rooms

    def features_into(self, world, step: np.ndarray, out: np.ndarray) -> None:
        """Write the nine values of every env into ``out`` (float32 ``(n_envs, ROOM_VALUES)``)."""
        pool = world.pool
        graph = room_graph(pool)
        if pool is not self._pool:
            nodes = max(1, int(pool.lay_i[:, LI_NNODES].max()))
            self.people = np.zeros((self.n_envs, nodes), np.float32)
            self.entered = np.zeros((self.n_envs, nodes), np.uint8)
            self._pool = pool
        if self.portals:
            openings = room_portals(pool)
            px, py = openings.x, openings.y
            clear = clearance(pool)
        else:
            px = py = _NO_PORTALS
            clear = _NO_CLEAR
        tsec = np.asarray(step, np.float64) * float(world.config.dt) if self.portals else _NO_CLOCK
        _rooms_kernel(
            np.asarray(step, np.int64),
            np.asarray(world.shooter, np.float64),
            np.asarray(world.layout, np.int64),
            np.asarray(world.n_occupants, np.int64),
            world.occupant_x,
            world.occupant_y,
            pool.lay_i,
            np.asarray(pool.lay_f, np.float64),
            pool.cell_node,
            pool.node_x,
            pool.node_y,
            graph.table_off,
            graph.dist,
            graph.succ,
            graph.goal,
            px,
            py,
            pool.cell_flags,
            pool.cell_lock,
            clear,
            tsec,
            self.portals,
            PORTAL_HOPS,
            PORTAL_SPACING,
            self.people,
            self.entered,
            self.total,
            float(world.config.shooter_speed),
            self.room_range,
            ROOM_PEOPLE,
            out,
        )


@njit(cache=True, inline="always")
def _node_at(x, y, li, lay_i, lay_f, cell_node):
    """The layout-local building-graph node under floor point ``(x, y)`` of layout ``li``, -1 off the graph."""
    cell = lay_f[li, LF_CELL]
    nx = lay_i[li, LI_NX]
    ny = lay_i[li, LI_NY]
    c = np.int64(np.floor((x - lay_f[li, LF_X0]) / cell))
    r = np.int64(np.floor((y - lay_f[li, LF_Y0]) / cell))
    if r < 0 or r >= ny or c < 0 or c >= nx:
        return -1
    return np.int64(cell_node[lay_i[li, LI_CELL_OFF] + r * nx + c])


@njit(cache=True, nogil=True)
def _rooms_kernel(
    step,
    shooter,
    layout,
    n_occ,
    occ_x,
    occ_y,
    lay_i,
    lay_f,
    cell_node,
    node_x,
    node_y,
    table_off,
    dist,
    succ,
    goal,
    px,
    py,
    flags,
    lock,
    clear,
    tsec,
    portals,
    hops,
    spacing,
    people,
    entered,
    total,
    speed,
    room_range,
    room_people,
    out,
):  # pragma: no cover - compiled
    seen = np.zeros(1 + 3 * 2 * (hops + 1), np.float64)
    for e in range(shooter.shape[0]):
        for j in range(out.shape[1]):
            out[e, j] = 0.0
        li = layout[e]
        N = lay_i[li, LI_NNODES]
        noff = lay_i[li, LI_NODE_OFF]
        if step[e] == 0:  # a new episode: count where people sit, forget the rooms entered
            total[e] = 0.0
            for n in range(people.shape[1]):
                people[e, n] = 0.0
                entered[e, n] = 0
            for j in range(n_occ[e]):
                n = _node_at(np.float64(occ_x[e, j]), np.float64(occ_y[e, j]), li, lay_i, lay_f, cell_node)
                if n >= 0 and goal[noff + n] >= 0:
                    people[e, n] += 1.0
                    total[e] += 1.0
        x, y, h = shooter[e, 0], shooter[e, 1], shooter[e, 2]
        here = _node_at(x, y, li, lay_i, lay_f, cell_node)
        if here < 0 or N == 0:
            continue  # off the graph (never on a floor cell): nothing to say
        entered[e, here] = 1
        t0 = table_off[li] + here * N
        b1, b2 = -1, -1
        s1, s2 = 0.0, 0.0
        left = 0.0
        for n in range(N):
            p = people[e, n]
            if p <= 0.0 or entered[e, n]:
                continue
            left += p
            d = np.float64(dist[t0 + n])
            if not np.isfinite(d):
                continue
            s = p / (d / speed + 1.0)
            if s > s1:
                b2, s2 = b1, s1
                b1, s1 = n, s
            elif s > s2:
                b2, s2 = n, s
        c, sn = np.cos(h), np.sin(h)
        cell = lay_f[li, LF_CELL]
        nx = lay_i[li, LI_NX]
        seen[0] = 0.0  # this step's straight-walk checks, shared by the two rooms' walks
        for k in range(2):
            n = b1 if k == 0 else b2
            if n < 0:
                continue
            nxt = succ[t0 + n]
            if nxt == n:  # the next leg ends in the room: aim at its own point
                g = goal[noff + n]
                gr, gc = g // nx, g % nx
                tx = lay_f[li, LF_X0] + (gc + 0.5) * cell
                ty = lay_f[li, LF_Y0] + (gr + 0.5) * cell
            else:
                tx = np.float64(node_x[noff + nxt])
                ty = np.float64(node_y[noff + nxt])
            dx, dy = tx - x, ty - y
            leg = np.hypot(dx, dy)
            walk = leg + np.float64(dist[table_off[li] + nxt * N + n])
            if portals:
                dx, dy = _portal_aim(
                    x,
                    y,
                    li,
                    here,
                    n,
                    table_off,
                    succ,
                    goal,
                    px,
                    py,
                    flags,
                    lock,
                    clear,
                    tsec[e],
                    lay_i,
                    lay_f,
                    hops,
                    spacing,
                    tx,
                    ty,
                    seen,
                )
                leg = np.hypot(dx, dy)
            if leg > 1e-9:
                out[e, 4 * k] = (dx * c + dy * sn) / leg
                out[e, 4 * k + 1] = (dx * sn - dy * c) / leg
            out[e, 4 * k + 2] = min(walk / room_range, 1.0)
            out[e, 4 * k + 3] = min(people[e, n] / room_people, 1.0)
        if total[e] > 0.0:
            out[e, 8] = left / total[e]


@njit(cache=True)
def _portal_aim(
    x, y, li, here, n, table_off, succ, goal, px, py, flags, lock, clear, t, lay_i, lay_f, hops, spacing, tx, ty, seen
):  # pragma: no cover - compiled
    """From ``(x, y)`` in node ``here``, the step toward room ``n`` along the walk's openings (dx, dy).

    The first opening on the way always counts; each later one (and, once the walk reaches
    ``n``, the room's point) only while the shooter can walk to it in a straight line. Where
    the table has no opening on the way, ``(tx, ty)`` (the next node's point) stays the aim.
    ``seen`` keeps this step's answers (``seen[0]`` of them, then point x, y and the answer in
    threes), so the second room's walk, which often shares the first's openings, asks once.
    """
    cell = lay_f[li, LF_CELL]
    nx, ny = lay_i[li, LI_NX], lay_i[li, LI_NY]
    x0, y0 = lay_f[li, LF_X0], lay_f[li, LF_Y0]
    off = lay_i[li, LI_CELL_OFF]
    N, noff = lay_i[li, LI_NNODES], lay_i[li, LI_NODE_OFF]  # the layout's nodes, as the caller reads them
    base = table_off[li]
    cur = here
    nxt = here
    for hop in range(hops + 1):
        if cur == n:
            g = goal[noff + n]
            qx = x0 + (g % nx + 0.5) * cell
            qy = y0 + (g // nx + 0.5) * cell
        else:
            nxt = succ[base + cur * N + n]
            if nxt < 0:
                break
            qx = np.float64(px[base + cur * N + nxt])
            qy = np.float64(py[base + cur * N + nxt])
            if not np.isfinite(qx):
                break
        if hop > 0 and not _clear_once(x, y, qx, qy, flags, lock, clear, off, ny, nx, cell, x0, y0, t, spacing, seen):
            break
        tx, ty = qx, qy
        if cur == n:
            break
        cur = nxt
    return tx - x, ty - y


@njit(cache=True, inline="always")
def _clear_once(
    x, y, qx, qy, flags, lock, clear, off, ny, nx, cell, x0, y0, t, spacing, seen
):  # pragma: no cover - compiled
    """:func:`segment_clear` from the shooter to ``(qx, qy)``, asked once per step (see :func:`_portal_aim`)."""
    m = int(seen[0])
    for j in range(m):
        if seen[1 + 3 * j] == qx and seen[2 + 3 * j] == qy:
            return seen[3 + 3 * j] > 0.0
    ok = segment_clear(x, y, qx, qy, 0.0, flags, lock, off, ny, nx, cell, x0, y0, t, spacing, clear)
    if 4 + 3 * m <= seen.shape[0]:
        seen[1 + 3 * m] = qx
        seen[2 + 3 * m] = qy
        seen[3 + 3 * m] = 1.0 if ok else 0.0
        seen[0] = m + 1
    return ok
