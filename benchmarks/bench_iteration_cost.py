"""Per-iteration cost and per-call set-up of the fused correction, split apart.

``set-up`` is the median time of a call with 0 iterations (input checks, packing, overlap check, one
energy evaluation); ``per iteration`` is ``(median call(20) - median call(0)) / 20``.  With one thread
(the default) the split is not at the mercy of the other core's load, which is how the README's
"what bought how much" table compares commits: run this file against an older checkout with

    git worktree add /tmp/old <commit>
    PYTHONPATH=/tmp/old .venv/bin/python benchmarks/bench_iteration_cost.py
    .venv/bin/python benchmarks/bench_iteration_cost.py

alternating the two a few times (the printed ``docvo`` path says which checkout was timed).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", type=int, default=1, help="numba and torch threads (default 1)")
    ap.add_argument("--size", default="832x256", help="WxH (default 832x256)")
    ap.add_argument("--reps", type=int, default=15, help="calls per timing (median reported)")
    args = ap.parse_args()
    try:
        W, H = (int(v) for v in args.size.lower().split("x"))
    except ValueError:
        ap.error(f"--size must look like 832x256, got {args.size!r}")
    if args.threads < 1 or args.reps < 1:
        ap.error("--threads and --reps must be at least 1")

    # Thread counts are fixed before numba or torch start their pools.
    os.environ["NUMBA_NUM_THREADS"] = str(args.threads)
    import numba
    import torch

    import docvo
    from bench_correction import ITERS, scene
    from docvo.correction.config import DOCConfig
    from docvo.correction.refine import refine_pair, refine_triplet

    torch.set_num_threads(args.threads)
    sc = scene("two-planes", H, W)
    (i0, i1, i2), (d0, d1, d2), K = sc["images"], sc["depths"], sc["K"]
    T10, T21 = sc["T10"], sc["T21_init"]

    def calls(n: int) -> dict:
        cfg = DOCConfig(backend="fused", iterations=n)
        return {
            "DOC": lambda: refine_pair(i1, i2, d1, d2, K, T21, cfg),
            "DOC+": lambda: refine_triplet(i0, i1, i2, d0, d1, d2, K, T10, T21, cfg),
        }

    zero, full = calls(0), calls(ITERS)
    for f in (*zero.values(), *full.values()):
        f()  # compile / load the kernel cache
    t: dict[tuple[str, int], list[float]] = {}
    for _ in range(args.reps):
        # Interleaved, so that a drift in the machine's load hits both counts alike.
        for n, group in ((0, zero), (ITERS, full)):
            for name, f in group.items():
                s = time.perf_counter()
                f()
                t.setdefault((name, n), []).append(time.perf_counter() - s)
    print(f"docvo from {os.path.dirname(docvo.__file__)} | numba {numba.__version__}, {args.threads} thread(s) | "
          f"two-planes {W}x{H} | load {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"{'method':8s} {'set-up ms':>10s} {'ms/iter':>8s} {'call(20) ms':>12s}")
    for name in zero:
        t0 = statistics.median(t[(name, 0)])
        tn = statistics.median(t[(name, ITERS)])
        print(f"{name:8s} {1e3 * t0:10.2f} {1e3 * (tn - t0) / ITERS:8.2f} {1e3 * tn:12.2f}")


if __name__ == "__main__":
    main()
