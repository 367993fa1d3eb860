"""The actor network as one compiled pass over all environments, giving the numpy path's actions.

:meth:`ShooterModel.action_probs <asi_design.policy.model.ShooterModel.action_probs>` is the
reference: numpy evaluates it layer by layer in float64, and between the layers each
``np.tanh``, ``max``, ``exp`` and ``sum`` is a separate call over the whole batch. At the batch
widths an evaluation runs, those calls (numpy's table-driven ``tanh`` above all) and the float64
products cost several times what the simulator's own step does. :class:`CompiledActor` does the
work in one compiled call, in three tiers, each deciding the envs the one before could not:

1. **float32** for every env: the observation normaliser exactly as the reference computes it
   (it is float32 there too), then the dense layers in float32 with fused multiply-adds, 8
   lanes wide, ``tanh`` from a Pade approximant of ``exp``, the softmax in float64, the
   per-episode uniform (:func:`asi_design.core.streams.episode_uniforms`, the same bits) and
   the draw from the cumulative distribution. On the office's real observations these
   probabilities are within about 4e-7 of the reference's; an env whose uniform is within
   :data:`SCREEN` (over two thousand times that) of a cumulative probability goes on to
2. **float64**, the same steps on the float64 weights: the reference's own sums (every output
   summed in input order without fused multiply-adds, as :func:`~asi_design.policy.model._dense`
   does), with a ``tanh`` within 5 units in the last place of numpy's table, so within about
   1e-15 of the reference's probabilities (the ``tanh`` error times the weights' norms bounds
   it). An env whose uniform is within :data:`MARGIN` of a cumulative probability even so goes to
3. **the reference itself**, on that env's input (numpy's rows are independent of each other).

So every action is the reference's: a draw can only change where the uniform falls between a
tier's probability and the reference's, and each tier hands on the envs where it might, as long
as its error stays inside its margin (float64's is bounded; float32's is measured, thousands of
times inside). The same guard hands on near-ties of the deterministic policy's argmax and NaN
observations.
``tests/policy/test_actor.py`` checks the actions against the reference over whole office
incidents and the tiers' agreement on real observations.
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit
from numba.core import types
from numba.extending import intrinsic, overload

from asi_design.core.streams import SPLITMIX_GAMMA, SPLITMIX_M1, SPLITMIX_M2
from asi_design.policy._lanes import load8, mul8, muladd8, splat8, store8, sum8
from asi_design.policy.model import ShooterModel

__all__ = ["MARGIN", "PPO_STREAM", "SCREEN", "CompiledActor", "episode_uniform", "sample_actions"]

PPO_STREAM = 0x9907
"""The stream the PPO shooter draws its actions from (:mod:`asi_design.shooters.ppo`), apart from other
policies' streams; :mod:`asi_design.policy.imitate`'s student draws from it too, so it plays as that shooter."""

#: How close (in probability) the float32 tier lets a uniform come to a cumulative probability,
#: or the deterministic policy's two most likely actions to each other, before float64 decides.
SCREEN = 1e-3
#: The same for the float64 tier, before the reference decides.
MARGIN = 1e-9

_ROWS = 8  # envs per block: their activations stay in the L1 cache while a layer's weights stream past
# How the float32 tier multiplies a layer: in 4 x 16 tiles of sums held in registers (outputs a
# multiple of 16), as dot products 8 lanes wide (fewer outputs, inputs a multiple of 8: the last
# layer's 5 logits), or with plain loops (anything else).
_LOOPS, _TILES, _DOTS = 0, 1, 2

# episode_uniforms' constants, as module globals the compiled code freezes in
_GAMMA, _M1, _M2 = SPLITMIX_GAMMA, SPLITMIX_M1, SPLITMIX_M2

# tanh(a) from exp(2a) = 2**k * e**r: k is 2a / ln 2 rounded with the 1.5 * 2**(p - 1) trick
# (which vectorises, unlike a float-to-int conversion on AVX2), r = 2a - k ln 2 with ln 2 in two
# parts (the high part's trailing zeros make k * hi exact), e**r a Pade approximant
# (ev + od) / (ev - od) (|r| <= ln 2 / 2: [6/6] errs below 1e-18, [3/3] below 1e-8), then
# tanh = (e - 1) / (e + 1) written so that nothing cancels near 0.
_ROUND = 6755399441055744.0  # 1.5 * 2**52
_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_TANH_ONE = 20.0  # tanh(20) is 1 - 8e-18: 1.0 in float64
_ROUND32 = np.float32(12582912.0)  # 1.5 * 2**23
_LOG2E32 = np.float32(1.442695)
_LN2_HI32 = np.float32(0.693359375)
_LN2_LO32 = np.float32(-2.12194440e-4)
_TANH_ONE32 = np.float32(9.0)  # tanh(9) is 1 - 3e-8: 1.0 in float32
_ONE32, _TWO32, _HALF32 = np.float32(1.0), np.float32(2.0), np.float32(0.5)
_P1_32, _P2_32 = np.float32(1.0 / 10.0), np.float32(1.0 / 120.0)


def sample_actions(p: np.ndarray, u: np.ndarray | None) -> np.ndarray:
    """The reference draw: the first action whose cumulative probability exceeds ``u``; argmax for ``u`` None.

    Args:
        p: float64 ``(E, n_actions)`` probabilities (:meth:`ShooterModel.action_probs`).
        u: one uniform in [0, 1) per env, or None for the deterministic policy.
    """
    if u is None:
        return p.argmax(axis=1).astype(np.int64)
    cdf = np.cumsum(p, axis=1)
    cdf[:, -1] = 1.0
    return np.minimum((u[:, None] >= cdf).sum(axis=1), p.shape[1] - 1).astype(np.int64)


class CompiledActor:
    """A :class:`ShooterModel`'s actions for a batch of model inputs, in one compiled call (module docstring).

    Args:
        model: the model whose :meth:`~ShooterModel.action_probs` is the reference.
        screen, margin: see :data:`SCREEN` and :data:`MARGIN`; ``1.0`` hands every env on (for tests).
    """

    def __init__(self, model: ShooterModel, *, screen: float = SCREEN, margin: float = MARGIN):
        self.model = model
        self.screen = float(screen)
        self.margin = float(margin)
        sizes = [model.obs_dim] + [int(b.shape[0]) for _, b in model.layers]
        self._sizes = np.asarray(sizes, np.int64)
        self._kinds32 = np.asarray(
            [
                _TILES if d_out % 16 == 0 else _DOTS if d_in % 8 == 0 else _LOOPS
                for d_in, d_out in zip(sizes, sizes[1:])
            ],
            np.int64,
        )
        self._kinds64 = np.full(len(model.layers), _LOOPS, np.int64)
        # one flat array for any depth; the loops and tiles take a layer as (in, out), the dot
        # products as torch's (out, in)
        self._w32 = np.concatenate(
            [
                np.ascontiguousarray(w if kind == _DOTS else w.T, np.float32).ravel()
                for (w, _), kind in zip(model.layers, self._kinds32)
            ]
        )
        self._w64 = np.concatenate([np.ascontiguousarray(w.T, np.float64).ravel() for w, _ in model.layers])
        b = np.concatenate([b for _, b in model.layers])
        self._b32, self._b64 = b.astype(np.float32), b.astype(np.float64)
        self._mean = np.ascontiguousarray(model.obs_mean, np.float32)
        self._std = np.ascontiguousarray(np.sqrt(model.obs_var + model.epsilon), np.float32)  # as normalise has it
        self._clip = np.float32(model.clip_obs)
        self._width = max(sizes)
        #: envs decided so far by the float32 tier, the float64 tier and the reference
        self.decided = np.zeros(3, np.int64)

    def act(
        self, x: np.ndarray, keys: np.ndarray, steps: np.ndarray, salt: np.uint64, *, deterministic: bool = False
    ) -> np.ndarray:
        """One action per row of ``x`` (float32 ``(E, obs_dim)``, the model's input), int64.

        Args:
            keys, steps: each env's episode key (uint64) and step, as ``PolicyState`` has them.
            salt: :func:`~asi_design.core.streams.stream_salt` of the policy's stream.
            deterministic: the most likely action instead of a draw.
        """
        x = np.asarray(x, np.float32)
        n = x.shape[0]
        actions = np.empty(n, np.int64)
        u = np.empty(n)
        near = np.empty(n, np.bool_)
        # the layers' activations: a block of envs in float32, one env in float64 (fresh per call:
        # a shooter shared by threads shares no scratch)
        h32, h64 = np.empty((2, _ROWS, self._width), np.float32), np.empty((2, 1, self._width))
        _act(
            x,
            self._mean,
            self._std,
            self._clip,
            self._w32,
            self._b32,
            self._kinds32,
            self._w64,
            self._b64,
            self._kinds64,
            self._sizes,
            np.asarray(keys, np.uint64),
            np.asarray(steps, np.int64),
            salt,
            bool(deterministic),
            self.screen,
            self.margin,
            h32,
            h64,
            actions,
            u,
            near,
            self.decided,
        )
        if near.any():
            rows = np.flatnonzero(near)
            actions[rows] = sample_actions(self.model.action_probs(x[rows]), None if deterministic else u[rows])
        return actions

    def probabilities(self, x: np.ndarray, *, precision: int = 32) -> np.ndarray:
        """One tier's probabilities, float64 ``(E, n_actions)`` (``precision`` 32 or 64), to compare with numpy's."""
        x = np.asarray(x, np.float32)
        p = np.empty((x.shape[0], int(self._sizes[-1])))
        if precision == 32:
            _probabilities(
                x,
                self._mean,
                self._std,
                self._clip,
                self._w32,
                self._b32,
                self._kinds32,
                self._sizes,
                np.empty((2, _ROWS, self._width), np.float32),
                p,
            )
        else:
            _probabilities(
                x,
                self._mean,
                self._std,
                self._clip,
                self._w64,
                self._b64,
                self._kinds64,
                self._sizes,
                np.empty((2, _ROWS, self._width)),
                p,
            )
        return p


# --- compiled parts ---------------------------------------------------------------------------------


@intrinsic
def _from_bits(typingctx, bits):
    """The float whose IEEE bits are ``bits``: float32 for an int32, float64 for an int64 (a register move)."""
    if bits == types.int32:
        ret, target = types.float32, ir.FloatType()
    elif bits == types.int64:
        ret, target = types.float64, ir.DoubleType()
    else:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], target)

    return ret(bits), codegen


@intrinsic
def _to_bits(typingctx, x):
    """The IEEE bits of ``x``: an int32 for a float32, an int64 for a float64."""
    if x == types.float32:
        ret, target = types.int32, ir.IntType(32)
    elif x == types.float64:
        ret, target = types.int64, ir.IntType(64)
    else:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], target)

    return ret(x), codegen


def _tanh(v):  # pragma: no cover - only its compiled overloads run
    """tanh of a float32 or float64 in its own precision (the overload below picks by type)."""
    raise NotImplementedError("compiled code only: the @overload below gives numba its implementations")


def _tanh64(v):  # pragma: no cover - compiled
    """float64 tanh within 5 units in the last place of numpy's (module constants), free of branches and calls."""
    a = min(abs(v), _TANH_ONE)
    z = 2.0 * a
    t = z * _LOG2E + _ROUND
    k = t - _ROUND  # z / ln 2 rounded to an integer
    r = (z - k * _LN2_HI) - k * _LN2_LO
    r2 = r * r
    ev = ((r2 * (1.0 / 665280.0) + 1.0 / 792.0) * r2 + 5.0 / 44.0) * r2 + 1.0
    od = ((r2 * (1.0 / 15840.0) + 1.0 / 66.0) * r2 + 0.5) * r
    s = _from_bits((_to_bits(t) - _to_bits(_ROUND) + 1023) << 52)  # 2**k
    return math.copysign(((s - 1.0) * ev + (s + 1.0) * od) / ((s + 1.0) * ev + (s - 1.0) * od), v)


def _tanh32(v):  # pragma: no cover - compiled
    """float32 tanh within 5 units in float32's last place, the same way with float32 constants."""
    a = min(abs(v), _TANH_ONE32)
    z = _TWO32 * a
    t = z * _LOG2E32 + _ROUND32
    k = t - _ROUND32
    r = (z - k * _LN2_HI32) - k * _LN2_LO32
    r2 = r * r
    ev = r2 * _P1_32 + _ONE32
    od = (r2 * _P2_32 + _HALF32) * r
    s = _from_bits(np.int32((_to_bits(t) - _to_bits(_ROUND32) + 127) << 23))  # 2**k
    return np.float32(
        math.copysign(((s - _ONE32) * ev + (s + _ONE32) * od) / ((s + _ONE32) * ev + (s - _ONE32) * od), v)
    )


@overload(_tanh, inline="always", jit_options={"error_model": "numpy"})
def _tanh_overload(v):
    if v == types.float32:
        return _tanh32
    if v == types.float64:
        return _tanh64
    return None


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def episode_uniform(key, step, salt):  # pragma: no cover - compiled
    """:func:`~asi_design.core.streams.episode_uniforms` for one env, compiled: the same 53 bits (the greedy shooter draws with it too)."""
    z = (key ^ salt) + (np.uint64(step) + np.uint64(1)) * _GAMMA
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    z = z ^ (z >> np.uint64(31))
    return np.float64(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True, nogil=True, error_model="numpy")
def _loops(src, m, w, b, dst):  # pragma: no cover - compiled
    """``dst[:m] = b + src[:m] @ w`` for one block of envs (``w`` shaped (in, out)), in the arrays' precision.

    The reference's sums: ``acc = b``, then ``acc += x_k * w_kj`` for k = 0, 1, ..., without
    fused multiply-adds, as ``model._dense`` adds them. Four inputs per pass over each output
    row, written out with their parentheses, so an output is loaded and stored once per four
    products; the block's envs share each pass over the weights.
    """
    d_in, d_out = w.shape
    for r in range(m):
        for j in range(d_out):
            dst[r, j] = b[j]
    k = 0
    while k + 4 <= d_in:
        for r in range(m):
            x0, x1, x2, x3 = src[r, k], src[r, k + 1], src[r, k + 2], src[r, k + 3]
            for j in range(d_out):
                dst[r, j] = (((dst[r, j] + x0 * w[k, j]) + x1 * w[k + 1, j]) + x2 * w[k + 2, j]) + x3 * w[k + 3, j]
        k += 4
    while k < d_in:
        for r in range(m):
            x0 = src[r, k]
            for j in range(d_out):
                dst[r, j] += x0 * w[k, j]
        k += 1


@njit(cache=True, nogil=True, error_model="numpy")
def _tiles(src, m, w, b, dst):  # pragma: no cover - compiled
    """``dst[:m] = b + src[:m] @ w`` in float32, ``m`` a multiple of 4 and ``w``'s (in, out) columns of 16.

    Each 4 x 16 tile of outputs stays in eight registers over the whole inner dimension: per
    input, two loads of weights and four broadcasts feed eight fused multiply-adds.
    """
    d_in, d_out = w.shape
    ws, wd = src.shape[1], dst.shape[1]
    for i in range(0, m, 4):
        s0 = i * ws
        s1, s2, s3 = s0 + ws, s0 + 2 * ws, s0 + 3 * ws
        for j in range(0, d_out, 16):
            b0, b1 = load8(b, j), load8(b, j + 8)
            a00, a01, a10, a11, a20, a21, a30, a31 = b0, b1, b0, b1, b0, b1, b0, b1
            o = j
            for k in range(d_in):
                w0, w1 = load8(w, o), load8(w, o + 8)
                o += d_out
                x = splat8(src, s0 + k)
                a00, a01 = muladd8(x, w0, a00), muladd8(x, w1, a01)
                x = splat8(src, s1 + k)
                a10, a11 = muladd8(x, w0, a10), muladd8(x, w1, a11)
                x = splat8(src, s2 + k)
                a20, a21 = muladd8(x, w0, a20), muladd8(x, w1, a21)
                x = splat8(src, s3 + k)
                a30, a31 = muladd8(x, w0, a30), muladd8(x, w1, a31)
            d = i * wd + j
            store8(dst, d, a00)
            store8(dst, d + 8, a01)
            store8(dst, d + wd, a10)
            store8(dst, d + wd + 8, a11)
            store8(dst, d + 2 * wd, a20)
            store8(dst, d + 2 * wd + 8, a21)
            store8(dst, d + 3 * wd, a30)
            store8(dst, d + 3 * wd + 8, a31)


@njit(cache=True, nogil=True, error_model="numpy")
def _dots(src, m, w, b, dst):  # pragma: no cover - compiled
    """``dst[:m] = b + src[:m] @ w.T`` in float32, ``w`` shaped (out, in) with inputs a multiple of 8: dot products."""
    d_out, d_in = w.shape
    ws = src.shape[1]
    for r in range(m):
        s = r * ws
        for j in range(d_out):
            o = j * d_in
            acc = mul8(load8(src, s), load8(w, o))
            for k in range(8, d_in, 8):
                acc = muladd8(load8(src, s + k), load8(w, o + k), acc)
            dst[r, j] = b[j] + sum8(acc)


@njit(cache=True, nogil=True, error_model="numpy")
def _normalise(x, i0, m, mean, std, clip, out):  # pragma: no cover - compiled
    """Rows ``i0 .. i0 + m`` of ``x`` normalised into ``out[:m]`` as :meth:`ShooterModel.normalise` does (float32).

    Returns False where a value is NaN (written as 0: the reference decides such an env).
    """
    ok = True
    for r in range(m):
        for k in range(x.shape[1]):
            v = (x[i0 + r, k] - mean[k]) / std[k]
            if v != v:
                ok = False
                v = np.float32(0.0)
            out[r, k] = min(max(v, -clip), clip)
    return ok


def _product(src, m, w, b, kind, d_in, d_out, dst):  # pragma: no cover - only its compiled overloads run
    """``dst[:m] = b + src[:m] @ W`` for the flat layer ``w``, multiplied the ``kind`` way (float64: always loops)."""
    raise NotImplementedError("compiled code only: the @overload below gives numba its implementations")


def _product32(src, m, w, b, kind, d_in, d_out, dst):  # pragma: no cover - compiled
    if kind == _DOTS:
        _dots(src, m, w.reshape((d_out, d_in)), b, dst)
        return
    done = 0
    if kind == _TILES:
        done = m - m % 4
        _tiles(src, done, w.reshape((d_in, d_out)), b, dst)
    if done < m:
        _loops(src[done:], m - done, w.reshape((d_in, d_out)), b, dst[done:])


def _product64(src, m, w, b, kind, d_in, d_out, dst):  # pragma: no cover - compiled
    _loops(src, m, w.reshape((d_in, d_out)), b, dst)


@overload(_product, jit_options={"error_model": "numpy"})
def _product_overload(src, m, w, b, kind, d_in, d_out, dst):
    return _product32 if src.dtype == types.float32 else _product64


@njit(cache=True, nogil=True, error_model="numpy")
def _logits(h, m, w, b, kinds, sizes):  # pragma: no cover - compiled
    """The logits of the block normalised into ``h[0][:m]``, in ``h``'s precision; returns the plane holding them.

    ``kinds`` says how each layer is multiplied (``_TILES`` and ``_DOTS``: float32 only).
    """
    src, dst = h[0], h[1]
    w_off = 0
    b_off = 0
    last = sizes.shape[0] - 2
    for layer in range(last + 1):
        d_in, d_out = sizes[layer], sizes[layer + 1]
        _product(src, m, w[w_off : w_off + d_in * d_out], b[b_off : b_off + d_out], kinds[layer], d_in, d_out, dst)
        w_off += d_in * d_out
        b_off += d_out
        if layer < last:
            for r in range(m):
                for j in range(d_out):
                    dst[r, j] = _tanh(dst[r, j])
        src, dst = dst, src
    return src


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _softmax(logits, r, n_act, p):  # pragma: no cover - compiled
    """Row ``r`` of ``logits`` as float64 probabilities into ``p`` (max subtracted, as action_probs does)."""
    top = np.float64(logits[r, 0])
    for j in range(1, n_act):
        top = max(top, np.float64(logits[r, j]))
    s = 0.0
    for j in range(n_act):
        p[j] = math.exp(np.float64(logits[r, j]) - top)
        s += p[j]
    for j in range(n_act):
        p[j] /= s


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _draw(p, n_act, u, deterministic, tol):  # pragma: no cover - compiled
    """``(action, close)``: the reference's draw from ``p`` (or its argmax), and whether another is within ``tol``."""
    close = False
    if deterministic:
        best = 0
        for j in range(1, n_act):
            if p[j] > p[best]:
                best = j
        for j in range(n_act):
            if j != best and p[j] >= p[best] - tol:
                close = True
        return best, close
    cdf = 0.0
    a = 0
    for j in range(n_act - 1):  # the last cumulative probability is 1: never reached
        cdf += p[j]
        if u >= cdf:
            a += 1
        if abs(u - cdf) <= tol:
            close = True
    return a, close


@njit(cache=True, nogil=True, error_model="numpy")
def _act(
    x,
    mean,
    std,
    clip,
    w32,
    b32,
    kinds32,
    w64,
    b64,
    kinds64,
    sizes,
    keys,
    steps,
    salt,
    deterministic,
    screen,
    margin,
    h32,
    h64,
    actions,
    u,
    near,
    decided,
):  # pragma: no cover - compiled
    """Actions for every row of ``x``: float32 first, float64 where that is too close to call (module docstring).

    Writes each env's uniform to ``u``, flags in ``near`` the envs the reference must decide and
    counts in ``decided`` the envs each tier decided (the reference: those flagged).
    """
    n = x.shape[0]
    n_act = sizes[sizes.shape[0] - 1]
    p = np.empty(n_act)
    rows = h32.shape[1]
    for i0 in range(0, n, rows):
        m = min(rows, n - i0)
        ok = _normalise(x, i0, m, mean, std, clip, h32[0])
        logits = _logits(h32, m, w32, b32, kinds32, sizes)
        for r in range(m):
            e = i0 + r
            ue = 0.0 if deterministic else episode_uniform(keys[e], steps[e], salt)
            _softmax(logits, r, n_act, p)
            a, close = _draw(p, n_act, ue, deterministic, screen)
            unsure = False
            if close or not ok:
                fine = _normalise(x, e, 1, mean, std, clip, h64[0])
                _softmax(_logits(h64, 1, w64, b64, kinds64, sizes), 0, n_act, p)
                a, unsure = _draw(p, n_act, ue, deterministic, margin)
                unsure = unsure or not fine
                decided[2 if unsure else 1] += 1
            else:
                decided[0] += 1
            actions[e] = a
            u[e] = ue
            near[e] = unsure


@njit(cache=True, nogil=True, error_model="numpy")
def _probabilities(x, mean, std, clip, w, b, kinds, sizes, h, out):  # pragma: no cover - compiled
    """The softmax of every row of ``x`` in ``h``'s precision, as :func:`_act`'s tiers compute it before drawing."""
    n = x.shape[0]
    n_act = sizes[sizes.shape[0] - 1]
    rows = h.shape[1]
    for i0 in range(0, n, rows):
        m = min(rows, n - i0)
        _normalise(x, i0, m, mean, std, clip, h[0])
        logits = _logits(h, m, w, b, kinds, sizes)
        for r in range(m):
            _softmax(logits, r, n_act, out[i0 + r])
