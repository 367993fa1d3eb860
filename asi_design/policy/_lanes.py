"""Eight float32 lanes as a numba value, for the actor's matrix products (:mod:`asi_design.policy.actor`).

numba's loops vectorise, but a product ``out = b + x @ w`` written as loops keeps its running
sums in memory: every multiply-add loads and stores its output again, and the loads and stores,
not the arithmetic, set the pace. A tile of sums held in registers across the whole inner
dimension needs values that are vectors, which numba's types do not offer; this module adds one
(:data:`lanes8`, LLVM's ``<8 x float>``, one AVX register) and the operations the products
need. The indices are flat element offsets into C-contiguous arrays, unchecked: the callers keep
them in range.
"""

from __future__ import annotations

from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic, models, register_model

__all__ = ["lanes8", "load8", "mul8", "muladd8", "splat8", "store8", "sum8"]

_V8 = ir.VectorType(ir.FloatType(), 8)


class Lanes8(types.Type):
    """numba's type for eight float32 lanes."""

    def __init__(self):
        super().__init__(name="Lanes8")


lanes8 = Lanes8()


@register_model(Lanes8)
class _Lanes8Model(models.PrimitiveModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, _V8)


def _float32_array(arr) -> bool:
    return isinstance(arr, types.Array) and arr.dtype == types.float32 and arr.layout == "C"


def _address(context, builder, arrty, arr, i):
    return builder.gep(context.make_array(arrty)(context, builder, arr).data, [i])


@intrinsic
def load8(typingctx, arr, i):
    """Elements ``i .. i + 7`` of a C-contiguous float32 array (flat offset ``i``)."""
    if not (_float32_array(arr) and isinstance(i, types.Integer)):
        return None

    def codegen(context, builder, sig, args):
        p = _address(context, builder, sig.args[0], args[0], args[1])
        return builder.load(builder.bitcast(p, _V8.as_pointer()), align=4)

    return lanes8(arr, i), codegen


@intrinsic
def store8(typingctx, arr, i, v):
    """Write ``v`` to elements ``i .. i + 7`` of a C-contiguous float32 array."""
    if not (_float32_array(arr) and isinstance(i, types.Integer) and v == lanes8):
        return None

    def codegen(context, builder, sig, args):
        p = _address(context, builder, sig.args[0], args[0], args[1])
        builder.store(args[2], builder.bitcast(p, _V8.as_pointer()), align=4)
        return context.get_dummy_value()

    return types.none(arr, i, v), codegen


@intrinsic
def splat8(typingctx, arr, i):
    """Element ``i`` of a C-contiguous float32 array in all eight lanes."""
    if not (_float32_array(arr) and isinstance(i, types.Integer)):
        return None

    def codegen(context, builder, sig, args):
        x = builder.load(_address(context, builder, sig.args[0], args[0], args[1]), align=4)
        v = builder.insert_element(ir.Constant(_V8, ir.Undefined), x, ir.Constant(ir.IntType(32), 0))
        return builder.shuffle_vector(
            v, ir.Constant(_V8, ir.Undefined), ir.Constant(ir.VectorType(ir.IntType(32), 8), [0] * 8)
        )

    return lanes8(arr, i), codegen


@intrinsic
def mul8(typingctx, a, b):
    """``a * b`` lane by lane."""
    if not (a == b == lanes8):
        return None

    def codegen(context, builder, sig, args):
        return builder.fmul(*args)

    return lanes8(a, b), codegen


@intrinsic
def muladd8(typingctx, a, b, c):
    """``a * b + c`` lane by lane, fused where the CPU can (LLVM's ``fmuladd``)."""
    if not (a == b == c == lanes8):
        return None

    def codegen(context, builder, sig, args):
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(_V8, [_V8] * 3), "llvm.fmuladd.v8f32")
        return builder.call(fn, args)

    return lanes8(a, b, c), codegen


@intrinsic
def sum8(typingctx, v):
    """The lanes' sum, as a float32 (pairwise: (0+4)+(2+6) + (1+5)+(3+7))."""
    if v != lanes8:
        return None

    def codegen(context, builder, sig, args):
        x = args[0]
        for half in (4, 2, 1):
            hi = builder.shuffle_vector(
                x,
                ir.Constant(_V8, ir.Undefined),
                ir.Constant(ir.VectorType(ir.IntType(32), 8), [k + half if k < half else k for k in range(8)]),
            )
            x = builder.fadd(x, hi)
        return builder.extract_element(x, ir.Constant(ir.IntType(32), 0))

    return types.float32(v), codegen
