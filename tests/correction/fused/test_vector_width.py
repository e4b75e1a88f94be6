"""docvo.correction.fused.vector_width: the 512-bit preference lands on the parallel kernel and changes no result."""

import re

import numpy as np
import pytest

numba = pytest.importorskip("numba")

from numba import njit, prange  # noqa: E402

from docvo.correction.fused.vector_width import PREFER_512, wide_vectors  # noqa: E402


@njit(parallel=True)
def _row_sums_wide(a, out):
    for r in prange(a.shape[0]):
        i = wide_vectors(r)
        s = 0.0
        for x in range(a.shape[1]):
            s += a[i, x] * a[i, x]
        out[i] = s


@njit(parallel=True)
def _row_sums_plain(a, out):
    for i in prange(a.shape[0]):
        s = 0.0
        for x in range(a.shape[1]):
            s += a[i, x] * a[i, x]
        out[i] = s


def _defines(fn) -> list[str]:
    """The ``define`` lines of ``fn``'s optimised LLVM IR, attribute groups (``#N``) written out."""
    (ir,) = fn.inspect_llvm().values()
    lines = ir.splitlines()
    groups = dict(re.findall(r"^attributes (#\d+) = \{(.*)\}$", ir, flags=re.M))
    return [re.sub(r"#\d+", lambda m: groups.get(m.group(0), m.group(0)), line) for line in lines if line.startswith("define")]


def test_wide_vectors_is_the_identity_and_results_are_unchanged():
    """The marker returns its argument: the kernel computes exactly what the unmarked one does
    (no reassociation is allowed here, so even the round-off is the same)."""
    a = np.random.default_rng(0).random((37, 101))
    wide, plain = np.empty(37), np.empty(37)
    _row_sums_wide(a, wide)
    _row_sums_plain(a, plain)
    np.testing.assert_array_equal(wide, plain)


def test_attribute_is_on_the_outlined_parallel_kernel_only():
    """The attribute is on the function that holds the loop body (numba's outlined parfor
    kernel), so LLVM vectorises that loop at 512 bits; the unmarked kernel carries none. This
    fails if a numba or llvmlite update drops the attribute, which would only cost speed."""
    a = np.ones((4, 8))
    out = np.empty(4)
    _row_sums_wide(a, out)
    _row_sums_plain(a, out)
    marked = [d for d in _defines(_row_sums_wide) if PREFER_512 in d]
    assert marked, "no function of the marked kernel carries the 512-bit preference"
    assert all("parfor" in d for d in marked), marked
    assert not any(PREFER_512 in d for d in _defines(_row_sums_plain))
