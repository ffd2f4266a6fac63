"""A hint to the memory system, for kernels whose next loads the hardware prefetcher misses.

``prefetch(a, i)`` asks for the cache line that holds element ``i`` (the flat index) of the
C-contiguous array ``a`` to be brought into every cache level, through LLVM's ``llvm.prefetch``
(a read, high locality, data): ``prefetcht0`` on x86-64, ``prfm`` on arm64, nothing where the
target has no such instruction. It changes no value and never faults, whatever the address, so a
kernel's results do not depend on it; only its speed does.

Where it pays (measured, docs/engine.md): the phi lines of the stencil form's sweeps that choose
controls step a stride of a slab row (72 cells, 10 KB of weights) from one cell to the next, and
the hardware prefetcher follows such steps upwards but not downwards, so a backward sweep's phi
pass took 1.7-2x a forward one's; asking for the next step's weights one step ahead makes the two
equal. On contiguous lines it gained nothing measurable (the alpha passes).
"""

from __future__ import annotations

from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic


@intrinsic
def prefetch(typingctx, a, i):
    """Prefetch element ``i`` (flat index, int) of the C-contiguous array ``a`` for reading."""
    if not (isinstance(a, types.Array) and a.layout == "C" and isinstance(i, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        array = context.make_array(signature.args[0])(context, builder, args[0])
        index = context.cast(builder, args[1], signature.args[1], types.intp)
        address = builder.bitcast(builder.gep(array.data, [index]), ir.IntType(8).as_pointer())
        i32 = ir.IntType(32)
        hint = ir.FunctionType(ir.VoidType(), [ir.IntType(8).as_pointer(), i32, i32, i32])
        # (address, 0 = read, 3 = keep in all levels, 1 = data)
        builder.call(cgutils.get_or_insert_function(builder.module, hint, "llvm.prefetch.p0"),
                     [address, i32(0), i32(3), i32(1)])
        return context.get_dummy_value()

    return types.void(a, i), codegen
