#!/usr/bin/env python3
"""Master throughput, hab against Mitsuba 3, side by side in one run (prints figures; not a test).

  .venv/bin/python tools/bench_master.py [--hab build/hab] [--width 256] [--height 256] [--spp 64]

Renders the built-in Cornell box with `hab master` (the ray-cast pass through its BVH, Vulkan on
lavapipe unless a GPU is present) and with Mitsuba 3 (tools/mitsuba_master.py: scalar_rgb,
`direct`, independent sampler) at the same size and samples per pixel, each as a whole process
timed from outside (start-up included for both), and prints samples per second, their ratio,
and the RMSE between the two images against each image's own noise (the two renderers agree
when it is of the order of the noise). A JSON line with every figure ends the output.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

TOP = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(TOP / "studies"))
from exr import read_rgb  # noqa: E402


def timed(argv):
    start = time.monotonic()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL)
    return time.monotonic() - start


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hab", default=str(TOP / "build" / "hab"))
    parser.add_argument("--width", type=int, default=256)
    parser.add_argument("--height", type=int, default=256)
    parser.add_argument("--spp", type=int, default=64)
    args = parser.parse_args(argv)
    for name in ("width", "height", "spp"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} must be at least 1")
    if not os.access(args.hab, os.X_OK):
        parser.error(f"--hab: {args.hab} is not an executable (build it with tools/build)")
    samples = args.width * args.height * args.spp
    with tempfile.TemporaryDirectory() as folder:
        hab_out, mitsuba_out = Path(folder) / "hab.exr", Path(folder) / "mitsuba.exr"
        size = ["--width", str(args.width), "--height", str(args.height), "--spp", str(args.spp)]
        hab_seconds = timed([args.hab, "master", "--scene", "cornell", *size, "--out", str(hab_out)])
        mitsuba_seconds = timed([sys.executable, str(TOP / "tools" / "mitsuba_master.py"), *size, "--seed", "1",
                                 "--out", str(mitsuba_out)])
        a, b = read_rgb(hab_out), read_rgb(mitsuba_out)
    rmse = float(np.sqrt(np.mean((a - b) ** 2)))
    mean = float(np.mean((a + b) / 2))
    result = {
        "scene": "cornell", "width": args.width, "height": args.height, "spp": args.spp, "samples": samples,
        "cpus": os.cpu_count(),
        "hab_seconds": round(hab_seconds, 3), "mitsuba_seconds": round(mitsuba_seconds, 3),
        "hab_msamples_per_s": round(samples / hab_seconds / 1e6, 3),
        "mitsuba_msamples_per_s": round(samples / mitsuba_seconds / 1e6, 3),
        "hab_over_mitsuba_throughput": round(mitsuba_seconds / hab_seconds, 3),
        "rmse_between": rmse, "relative_rmse_between": rmse / mean if mean > 0 else None,
    }
    print(f"Cornell box {args.width}x{args.height}, {args.spp} spp ({samples} samples), {os.cpu_count()} CPUs")
    print(f"  hab master  {hab_seconds:8.2f} s  {result['hab_msamples_per_s']:7.3f} M samples/s")
    print(f"  mitsuba 3   {mitsuba_seconds:8.2f} s  {result['mitsuba_msamples_per_s']:7.3f} M samples/s")
    print(f"  hab's throughput / Mitsuba's: {result['hab_over_mitsuba_throughput']:.2f}x; "
          f"RMSE between the images {rmse:.4g} (mean value {mean:.4g})")
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
