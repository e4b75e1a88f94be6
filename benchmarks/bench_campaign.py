"""Campaign throughput with 1 and 2 local Dask workers (or ``0``: in this process, no cluster),
measured side by side in one run, and what a campaign ships to and from its workers.

The workload is the ``basin`` preset (four configurations, DOC and DOC+) over ``--cells`` street
cells (seeds 0, 1, ...) at ``--size``: each cell renders its scene on the worker and runs its
trials.  Reported per worker count: the wall time of the whole campaign (cluster start and
shutdown included, in a fresh output directory), trial-iterations per second (every trial's
iterations, all configurations, over that wall time) and the speed-up over the first count given.  The
outputs of the runs are compared byte for byte (they must be identical).  Then the sizes that
bound a large campaign: the pickled task (what the scheduler ships to a worker) and the pickled
cell result (what comes back and is stored in ``OUT/cells/``).

Timings are wall clock on a shared machine; the load average is printed before and after.
Run: ``.venv/bin/python benchmarks/bench_campaign.py`` (``--quick`` for a smoke run).
"""

from __future__ import annotations

import argparse
import os
import pickle
import sys
import tempfile
import time
from pathlib import Path

from docvo.correction.config import DOCConfig
from docvo.study.campaign import CELLS_DIR, campaign_cells, cell_settings
from docvo.study.execution import Execution
from docvo.study.registry import run_preset
from docvo.study.settings import PresetSettings, StudyScene

COMPARED = ("summary.json", "trials.csv", "summary.md", "convergence_frequency.png", "final_errors.png")


def trial_iterations(doc: dict) -> int:
    """Trials times iterations (every pyramid level's), summed over the configurations."""
    def iterations(config: dict) -> int:
        return sum(DOCConfig(**{**config, "pyramid_iterations": config["pyramid_iterations"] and tuple(config["pyramid_iterations"])}).level_iterations)

    return sum(c["trials"] * iterations(c["config"]) for c in doc["configurations"].values())


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--cells", type=int, default=4, help="street cells (seeds 0..N-1)")
    p.add_argument("--size", default="208x64", help="image size WIDTHxHEIGHT")
    p.add_argument("--trials", type=int, default=4, help="perturbations per magnitude and cell")
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2],
                   help="worker counts, measured in this order (0: the cells in this process)")
    p.add_argument("--quick", action="store_true", help="1 cell at 64x24, 1 trial: a smoke run")
    args = p.parse_args()
    if args.quick:
        args.cells, args.size, args.trials = 1, "64x24", 1
    try:
        W, H = (int(v) for v in args.size.lower().split("x"))
    except ValueError:
        p.error(f"--size must look like 208x64, got {args.size!r}")
    if args.cells < 1 or args.trials < 1 or min(args.workers) < 0:
        p.error("--cells and --trials must be >= 1, --workers >= 0")
    settings = PresetSettings(scene=StudyScene(size=(W, H)), seeds=tuple(range(args.cells)), trials=args.trials, progress=False)
    print(f"basin preset, {args.cells} street cells at {W}x{H}, {args.trials} trials per magnitude; "
          f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}")
    print(f"{'workers':>7} {'wall s':>8} {'trial-it/s':>11} {'speed-up':>9}")
    outputs, base = {}, None
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.workers:
            out = Path(tmp) / f"w{n}"
            t0 = time.perf_counter()
            doc = run_preset("basin", out, settings, Execution(workers=n, progress=False))
            wall = time.perf_counter() - t0
            rate = trial_iterations(doc) / wall
            base = base or rate
            print(f"{n:>7} {wall:>8.1f} {rate:>11.0f} {rate / base:>8.2f}x")
            outputs[n] = {name: (out / name).read_bytes() for name in COMPARED}
        first = outputs[args.workers[0]]
        same = all(o == first for o in outputs.values())
        print(f"outputs byte-identical across worker counts: {same}")
        cell = campaign_cells("basin", settings)[0]
        task = pickle.dumps(("basin", cell_settings(settings), cell))
        stored = sorted((Path(tmp) / f"w{args.workers[0]}" / CELLS_DIR).glob("*"))
        result = max(f.stat().st_size for f in stored)
        print(f"shipped per task: {len(task)} bytes (preset name, settings, cell); "
              f"returned per cell: {result / 1e6:.2f} MB (largest stored cell, {len(stored)} stored)")
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
