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
many more samples keeps it small. With --second-master M2 (the same scene and size, another
seed: independent noise) it is taken out: the reference is the mean of the two masters, whose
noise² is mean((M - M2)²) / 4, and bias² = mean((mean_k e_k)²) - noise² / K - that. The
accumulation buffer, unbiased, then checks the estimate: its bias should come out near 0.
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
    parser.add_argument("--second-master", help="an independent master of the same scene and size (another seed)")
    args = parser.parse_args(argv)
    master = read_rgb(args.master)
    master_noise2 = 0.0  # the reference's own noise², left in the bias without a second master
    if args.second_master:
        second = read_rgb(args.second_master)
        if second.shape != master.shape:
            sys.exit(f"--second-master {args.second_master}: {second.shape} is not the master's {master.shape}")
        master_noise2 = float(np.mean((master - second) ** 2)) / 4.0
        master = 0.5 * (master + second)
        print(f"masters: noise of their mean {master_noise2 ** 0.5:.5f} (taken out of each bias)", flush=True)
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
        # And with them (the default): a control variate, unbiased by construction.
        "hierarchical demodulated + edges": ["--method", "hierarchical", *args.extra.split(), "--demodulate",
                                             "--emitter-edge-samples", "256"],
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
            bias2 = float(np.mean(np.mean(e, axis=0) ** 2)) - noise2 / k - master_noise2
            results[name] = {"rmse_one": float(np.sqrt(np.mean(e ** 2))), "noise": noise2 ** 0.5,
                             "bias": max(bias2, 0.0) ** 0.5, "bias_squared": bias2}
            r = results[name]
            print(f"{name:26s} RMSE of one image {r['rmse_one']:.5f}  noise {r['noise']:.5f}  "
                  f"bias {r['bias']:.5f} (bias² {bias2:.3g})", flush=True)
    accum_noise = results["accum"]["noise"]
    for name in ("accum demodulated", "hierarchical demodulated", "hierarchical demodulated + edges"):
        ratio = results[name]["bias"] / accum_noise
        print(f"{name}: bias / noise of accum at {args.spp} spp = {ratio:.3f} (target below 0.5)")
    print(json.dumps(results))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
