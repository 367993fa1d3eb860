"""Occupants' trajectories as the run store's blobs: float32 positions and int8 states, zlib-compressed.

The store (:mod:`asi_design.runs.store`) keeps one row per recorded run; these two functions
are the whole format of its ``xy`` and ``state`` columns, so a reader in another language needs
only this: ``xy`` is little-endian float32 ``(frames, occupants, 2)``, ``state`` int8
``(frames, occupants)``, each compressed with zlib.
"""

from __future__ import annotations

import zlib

import numpy as np

from asi_design.sim.records import OccupantTrajectory

__all__ = ["decode_trajectory", "encode_trajectory"]


def encode_trajectory(t: OccupantTrajectory) -> tuple[float, int, int, bytes, bytes]:
    """``(frame_dt, frames, occupants, xy, state)`` of ``t``.

    Raises:
        ValueError: its arrays disagree in shape.
    """
    xy = np.stack([np.asarray(t.x, "<f4"), np.asarray(t.y, "<f4")], axis=-1)
    state = np.asarray(t.state, np.int8)
    if state.ndim != 2 or xy.shape[:2] != state.shape:
        raise ValueError(f"trajectory arrays disagree in shape ({xy.shape[:2]} and {state.shape})")
    return (
        float(t.frame_dt),
        int(state.shape[0]),
        int(state.shape[1]),
        zlib.compress(np.ascontiguousarray(xy).tobytes(), 6),
        zlib.compress(state.tobytes(), 6),
    )


def decode_trajectory(
    run_index: int, frame_dt: float, frames: int, occupants: int, xy: bytes, state: bytes
) -> OccupantTrajectory:
    """The :class:`OccupantTrajectory` of one stored row.

    Raises:
        ValueError: a blob does not decompress to the shape the row states (zlib's error included).
    """
    try:
        a = np.frombuffer(zlib.decompress(xy), "<f4").reshape(frames, occupants, 2)
        s = np.frombuffer(zlib.decompress(state), np.int8).reshape(frames, occupants)
    except zlib.error as exc:
        raise ValueError(str(exc)) from None
    return OccupantTrajectory(
        run_index=int(run_index),
        frame_dt=float(frame_dt),
        x=a[:, :, 0].astype(np.float32),
        y=a[:, :, 1].astype(np.float32),
        state=s.copy(),
    )
