#!/usr/bin/env python3
"""Bias of demodulated shading apart from its noise (ALGORITHM.md §10-§11, issue 15).

    .venv/bin/python studies/demodulation_bias.py --master M.exr [--scene cornell] [--size 256]
        [--spp 64] [--seeds 8] [--hab build/hab] [--extra "--geometry-criterion --nfail 4x --alpha 1"]

For each method (the accumulation buffer, the accumulation buffer demodulated, the hierarchy
with the given options, and the same demodulated) it renders the image with seeds 1..K and
splits the error against the master into noise and bias: with e_k the error image of seed k,
noise² = the mean over pixels and channels of the variance of e_k over k (unbiased, K - 1), and
bias² = mean((mean_k e_k)²) - noise² / K, the squared error of the mean of K images less the
noise the mean still holds. Prints one line per method and, last, the bias of each demodulated
method against the noise of one accumulation-buffer image (the target: below half of it).
The master's own error is part of the bias estimate (it does not average away): a master of
many more samples keeps it small.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

from exr import read_rgb  # studies/exr.py


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--master", required=True)
    parser.add_argument("--scene", default="cornell")
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--seeds", type=int, default=8)
    parser.add_argument("--hab", default="build/hab")
    parser.add_argument("--extra", default="--geometry-criterion --nfail 4x --alpha 1",
                        help="options of the hierarchical rows")
    args = parser.parse_args(argv)
    master = read_rgb(args.master)
    base = ["render", "--scene", args.scene, "--width", str(args.size), "--height", str(args.size),
            "--spp", str(args.spp)]
    methods = {
        # Each switch named, since demodulation is the hierarchical method's default.
        "accum": ["--method", "accum", "--no-demodulate"],
        "accum demodulated": ["--method", "accum", "--demodulate"],
        "hierarchical": ["--method", "hierarchical", *args.extra.split(), "--no-demodulate"],
        # Emitter-edge samples (on by default where the hierarchy demodulates) off, so that the
        # two hierarchical rows differ in demodulation alone.
        "hierarchical demodulated": ["--method", "hierarchical", *args.extra.split(), "--demodulate",
                                     "--emitter-edge-samples", "off"],
    }
    results = {}
    with tempfile.TemporaryDirectory() as work:
        for name, options in methods.items():
            errors = []
            for seed in range(1, args.seeds + 1):
                out = os.path.join(work, "r.exr")
                run = subprocess.run([args.hab, *base, *options, "--seed", str(seed), "--out", out],
                                     capture_output=True, text=True)
                if run.returncode != 0:
                    sys.exit(f"{name}, seed {seed}: {run.stderr}")
                errors.append(read_rgb(out) - master)
            e = np.stack(errors)
            k = len(errors)
            noise2 = float(np.mean(np.var(e, axis=0, ddof=1)))
            bias2 = float(np.mean(np.mean(e, axis=0) ** 2)) - noise2 / k
            results[name] = {"rmse_one": float(np.sqrt(np.mean(e ** 2))), "noise": noise2 ** 0.5,
                             "bias": max(bias2, 0.0) ** 0.5, "bias_squared": bias2}
            r = results[name]
            print(f"{name:26s} RMSE of one image {r['rmse_one']:.5f}  noise {r['noise']:.5f}  "
                  f"bias {r['bias']:.5f} (bias² {bias2:.3g})", flush=True)
    accum_noise = results["accum"]["noise"]
    for name in ("accum demodulated", "hierarchical demodulated"):
        ratio = results[name]["bias"] / accum_noise
        print(f"{name}: bias / noise of accum at {args.spp} spp = {ratio:.3f} (target below 0.5)")
    print(json.dumps(results))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
