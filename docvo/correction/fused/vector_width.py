"""512-bit vectors for one numba kernel, where the CPU has them.

LLVM tunes recent Intel cores with AVX-512 (Ice Lake, Rocket Lake, Sapphire Rapids) to prefer
256-bit vectors, which avoids the clock drop of heavy 512-bit arithmetic in mixed code. The
energy kernels of :mod:`docvo.correction.fused.kernels` do little else than bilinear gathers and the arithmetic
on them, so they run faster with 16 float32 lanes than with 8. On this project's 2-core machine
(llvmlite reports ``rocketlake``) 512-bit vectors made the truncation-statistics pass about 20 %
faster at 832x256 (1.08 against 1.33 ms) and the accumulation pass about 30 % faster.

:func:`wide_vectors` is the identity on an integer. As a side effect of compiling it, the function it
is lowered into gets the attribute ``"prefer-vector-width"="512"``, the one clang's
``-mprefer-vector-width=512`` sets, which LLVM's x86 back end reads per function. Only that
function changes: numba's target machine, and with it every other numba function in the process,
keeps its settings. On a CPU without AVX-512 the attribute has no effect (no wider vectors are
legal), and on targets other than x86 LLVM ignores it.

Call it on the ``prange`` index inside the loop body, so that it is lowered into the outlined
parallel kernel, where the inner loops are (a call that does not depend on the index could be
hoisted out of it).  The attribute goes into numba's on-disk cache with the kernel's machine code.
"""

from __future__ import annotations

#: The function attribute, as it appears in LLVM IR.
PREFER_512 = '"prefer-vector-width"="512"'

try:
    from numba.core.extending import intrinsic
    from numba.core.typing import signature

    @intrinsic
    def wide_vectors(typingctx, index):  # pragma: no cover - compiled
        """``wide_vectors(i) -> i``, marking the enclosing compiled function for 512-bit vectors."""

        def codegen(context, builder, sig, args):
            # llvmlite validates attribute names against a fixed list of flags; a key="value"
            # attribute is added to the underlying set directly and printed as it is.  Should a
            # later llvmlite store attributes differently, the kernel compiles without it.
            try:
                set.add(builder.function.attributes, PREFER_512)
            except (AttributeError, TypeError):
                pass
            return args[0]

        return signature(index, index), codegen

except ImportError:  # pragma: no cover - numba missing: the fused kernels are not built at all
    pass
