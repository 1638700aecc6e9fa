"""Benchmark: generate + render (320x240, CameraTop) + extract 20 demonstrations of 30 frames.

Baseline measured in the same run: rendering the same 600 frames alone (and, for the breakdown,
detecting the markers in them alone). The pipeline renders each repeated camera frame once. Target:
the whole pipeline in <= 10 s on 2 CPU cores. Prints one JSON object.
"""

from __future__ import annotations

import dataclasses
import json
import time

import numpy as np

from pepper_sim.demonstrator import Demonstrator
from pepper_sim.demonstrator.generator import generate
from pepper_sim.demonstrator.markers import detect
from pepper_sim.demonstrator.skeleton import pose_to_qpos

N_DEMOS, FRAMES, TARGET_S = 20, 30, 10.0


def main() -> dict:
    """Run both measurements and print the JSON report."""
    t0 = time.perf_counter()
    demonstrator = Demonstrator(seed=0)
    specs = {k: dataclasses.replace(s, frames=(FRAMES, FRAMES)) for k, s in demonstrator.specs.items()}
    labels = [demonstrator.classes[i % len(specs)] for i in range(N_DEMOS)]
    stage = demonstrator.stage
    setup = time.perf_counter() - t0

    truths = [generate(specs[label], 0, i) for i, label in enumerate(labels)]
    qpos = np.concatenate([pose_to_qpos(t.hinge_deg, t.hand_open) for t in truths])
    stage.render(qpos[:5])  # warm the GL context
    t0 = time.perf_counter()
    frames = stage.render(qpos)
    render_only = time.perf_counter() - t0
    t0 = time.perf_counter()
    for start in range(0, len(frames), FRAMES):
        detect(frames[start:start + FRAMES])
    detect_only = time.perf_counter() - t0

    t0 = time.perf_counter()
    takes = [demonstrator.take(generate(specs[label], 0, i)) for i, label in enumerate(labels)]
    pipeline = time.perf_counter() - t0
    demonstrator.close()
    err = np.concatenate([t.errors_deg for t in takes])
    report = {
        "benchmark": "demonstrator generate+render+extract",
        "demos": N_DEMOS,
        "frames_per_demo": FRAMES,
        "image": "320x240 CameraTop",
        "setup_s": round(setup, 3),
        "baseline_render_only_s": round(render_only, 3),
        "detect_only_s": round(detect_only, 3),
        "pipeline_s": round(pipeline, 3),
        "pipeline_over_baseline": round(pipeline / render_only, 3),
        "rendered_frames": int(sum(len(np.unique(t.truth.image_index)) for t in takes)),
        "target_s": TARGET_S,
        "meets_target": pipeline <= TARGET_S,
        "extraction_error_median_deg": round(float(np.median(err)), 3),
        "extraction_error_p95_deg": round(float(np.percentile(err, 95)), 3),
    }
    print(json.dumps(report, indent=2))
    return report


if __name__ == "__main__":
    main()
