#!/usr/bin/env python3
"""Traces the rays `specula bench --export-rays DIR` wrote with Embree, one ray at a time
on one thread (rtcIntersect1 / rtcOccluded1 through the embreex bindings), and prints
Embree's Mrays/s beside its agreement with Specula's CPU hits.

    pip install 'embreex>=4.4' numpy
    specula bench --export-rays /tmp/rays tests/data/FlightHelmet/FlightHelmet.gltf
    python3 benches/embree.py /tmp/rays/FlightHelmet

Compare with Specula on one thread on the same rays:
    RAYON_NUM_THREADS=1 specula bench tests/data/FlightHelmet/FlightHelmet.gltf --backend cpu
(with the same --width, --height and --rays as the export).
"""

import json
import sys
import time
from pathlib import Path

import numpy as np
from embreex import rtcore_scene
from embreex.mesh_construction import TriangleMesh

# The layouts `specula bench --export-rays` documents (GpuRay, GpuRayHit).
RAY = np.dtype([("origin", "<f4", 3), ("t_max", "<f4"), ("direction", "<f4", 3), ("pad", "<u4")])
HIT = np.dtype([("t", "<f4"), ("kind", "<u4"), ("index", "<u4"), ("pad", "<u4")])
RUNS = 3


def main(directory: Path) -> None:
    manifest = json.loads((directory / "manifest.json").read_text())
    if manifest.get("schema") != "specula-rays" or manifest.get("version") != 1:
        sys.exit(f"{directory}: not a specula-rays version 1 export")
    triangles = np.fromfile(directory / "triangles.f32", dtype="<f4").reshape(-1, 3, 3)
    # Embree's default traversal; embreex asks for its slower robust mode unless told.
    scene = rtcore_scene.EmbreeScene(robust=False)
    TriangleMesh(scene, triangles)
    # The scene is committed, its BVH built on all cores, at its first query.
    start = time.perf_counter()
    scene.run(np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32))
    build = time.perf_counter() - start
    print(f"{manifest['scene']}: {len(triangles)} triangles, Embree commit {build:.3f} s")
    print(f"{'workload':<9} {'rays':>8} {'Mrays/s':>8} {'hit %':>6} {'agree %':>8} {'same triangle %':>16}")
    for name, workload in manifest["workloads"].items():
        rays = np.fromfile(directory / f"{name}.rays", dtype=RAY)
        ours = np.fromfile(directory / f"{name}.hits", dtype=HIT)
        origins = np.ascontiguousarray(rays["origin"])
        directions = np.ascontiguousarray(rays["direction"])
        closest = workload["query"] == "closest"
        best = float("inf")
        for _ in range(RUNS):
            # Embree writes its hits' distances into this array.
            t_max = rays["t_max"].copy()
            start = time.perf_counter()
            if closest:
                result = scene.run(origins, directions, dists=t_max, output=1)
            else:
                result = scene.run(origins, directions, dists=t_max, query="OCCLUDED")
            best = min(best, time.perf_counter() - start)
        if closest:
            hit = result["geomID"] != -1
            ours_hit = ours["kind"] != 0
            same_t = np.isclose(result["tfar"], ours["t"], rtol=1e-4, atol=0.0)
            agree = np.where(hit, ours_hit & same_t, ~ours_hit)
            # Of the rays both hit, those that name the same triangle (two can tie).
            both = hit & ours_hit
            same = (result["primID"][both] == ours["index"][both]).mean() if both.any() else 1.0
            same_triangle = f"{100 * same:>16.3f}"
        else:
            hit = np.asarray(result) != -1
            agree = hit == (ours["kind"] != 0)
            same_triangle = f"{'-':>16}"
        print(
            f"{name:<9} {len(rays):>8} {len(rays) / best / 1e6:>8.2f} "
            f"{100 * hit.mean():>6.1f} {100 * agree.mean():>8.3f} {same_triangle}"
        )


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(Path(sys.argv[1]))
