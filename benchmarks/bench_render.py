"""Render speed of the sim renderer: frames per second for street and room at 832x256 and
416x128 (flat shading; one left view per frame, plus the full sequence cost with stereo and
ground truth). Prints the GL renderer: absolute numbers only mean something with the machine.

    .venv/bin/python benchmarks/bench_render.py [--reps 5] [--frames 20]
"""

from __future__ import annotations

import argparse
import statistics
import time

from sim.camera import PinholeCamera
from sim.render import Renderer
from sim.scenes import build_scene
from sim.sequence import generate_sequence


def view_fps(scene_name: str, size: tuple[int, int], frames: int, reps: int) -> tuple[float, str]:
    scene = build_scene(scene_name, 0)
    poses = scene.default_trajectory(frames)
    with Renderer(scene, PinholeCamera.default(*size)) as r:
        r.render(poses[0])                          # warm-up: uploads meshes and textures
        times = []
        for _ in range(reps):
            t0 = time.perf_counter()
            for i, T in enumerate(poses):
                r.render(T, time=i / scene.fps)
            times.append(time.perf_counter() - t0)
        return frames / statistics.median(times), r.gl_info["renderer"]


def sequence_fps(scene_name: str, size: tuple[int, int], frames: int, reps: int) -> float:
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        generate_sequence(scene_name, frames, size, seed=0, progress=False)
        times.append(time.perf_counter() - t0)
    return frames / statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--frames", type=int, default=20)
    args = ap.parse_args()
    renderer = None
    rows = []
    for scene in ("street", "room"):
        for size in ((832, 256), (416, 128)):
            fps, renderer = view_fps(scene, size, args.frames, args.reps)
            seq = sequence_fps(scene, size, args.frames, max(1, args.reps // 2))
            rows.append((scene, f"{size[0]}x{size[1]}", fps, seq))
    print(f"GL renderer: {renderer}")
    print(f"median of {args.reps} reps x {args.frames} frames (flat shading)")
    print(f"{'scene':8s} {'size':9s} {'view fps':>9s} {'sequence fps':>13s}  (sequence: build scene + stereo + depth + GT, per frame)")
    for scene, size, fps, seq in rows:
        print(f"{scene:8s} {size:9s} {fps:9.1f} {seq:13.1f}")


if __name__ == "__main__":
    main()
