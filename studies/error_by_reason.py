#!/usr/bin/env python3
"""Where the error of a hierarchical image sits: its squared error against a master, by the
pixels' flags and localization reasons (issue 15: "error maps per reason").

    .venv/bin/python studies/error_by_reason.py --master M.exr [--hab build/hab] [--png map.png]
        -- <hab render options: --scene … --spp … --geometry-criterion …>

Runs `hab render <options> --dump` (the dump holds each pixel's flag and, with the geometry
criterion, its reasons), then prints for each class of pixel its share of the pixels and of the
squared error, in linear radiance (RMSE) and on the display (display RMSE), and its share of
the FLIP error (the reference implementation's per-pixel map): BASE,
HIERARCHICAL, INTERPOLATED, those of them predicted from their own surface where criterion 4
fired (the surface predictor), and the localized points by reason (geometry; the radiance
criteria, range, candidate or inherent contrast, without geometry; propagated). With --png,
an error map: the display error per pixel (heat), the classes' colours as a strip beside it.
"""
import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np
import OpenEXR

from exr import read_rgb  # studies/exr.py

REASONS = {"range": 1, "candidate": 2, "inherent": 4, "propagated": 8, "geometry": 16}
SURFACE_PREDICTED = 128  # not a reason: criterion 4 fired and the surface predictor predicted the point


def srgb(v):
    v = np.clip(np.nan_to_num(v), 0.0, 1.0)
    return np.where(v <= 0.0031308, 12.92 * v, 1.055 * np.power(v, 1 / 2.4) - 0.055)


def flip_map(reference, test):
    """The per-pixel FLIP error (the reference implementation, LDR, on display images; its mean
    is what hab reports as FLIP)."""
    import flip_evaluator
    error, _, _ = flip_evaluator.evaluate(reference.astype(np.float32).copy(), test.astype(np.float32).copy(), "LDR",
                                          inputsRGB=True, applyMagma=False)
    return error[:, :, 0]


def classes(dump, width, height):
    """Per pixel of the W x H image: its flag and reason bits, from the finest level's part."""
    with OpenEXR.File(str(dump)) as f:
        finest = f.parts[-1]
        flags = np.asarray(finest.channels["flag"].pixels)[:height, :width]
        reasons = (np.asarray(finest.channels["reasons"].pixels)[:height, :width]
                   if "reasons" in finest.channels else np.zeros_like(flags))
    out = np.full(flags.shape, "", dtype=object)
    out[flags == 0] = "BASE"
    out[flags == 1] = "HIERARCHICAL"
    out[flags == 4] = "INTERPOLATED"
    predicted = ((flags == 1) | (flags == 4)) & ((reasons & SURFACE_PREDICTED) != 0)
    out[predicted] = "predicted from its surface"
    localized = (flags == 2) | (flags == 3)
    out[localized & ((reasons & REASONS["geometry"]) != 0)] = "localized: geometry"
    out[localized & ((reasons & REASONS["geometry"]) == 0)] = "localized: radiance criteria"
    out[localized & (reasons == REASONS["propagated"])] = "localized: propagated"
    if not (reasons.any()):  # a dump without reasons (no geometry criterion): by flag only
        out[localized] = "localized"
    return out


def main(argv):
    if "--" not in argv:
        sys.exit(__doc__)
    split = argv.index("--")
    parser = argparse.ArgumentParser()
    parser.add_argument("--master", required=True)
    parser.add_argument("--hab", default="build/hab")
    parser.add_argument("--png")
    args = parser.parse_args(argv[:split])
    render = argv[split + 1:]
    master = read_rgb(args.master)
    height, width = master.shape[:2]
    with tempfile.TemporaryDirectory() as work:
        image_path, dump_path = os.path.join(work, "r.exr"), os.path.join(work, "d.exr")
        run = subprocess.run([args.hab, "render", *render, "--width", str(width), "--height", str(height),
                              "--out", image_path, "--dump", dump_path], capture_output=True, text=True)
        if run.returncode != 0:
            sys.exit(run.stderr)
        image = read_rgb(image_path)
        kind = classes(dump_path, width, height)
    linear = np.sum((image - master) ** 2, axis=-1)
    display = np.sum((srgb(image) - srgb(master)) ** 2, axis=-1)
    flip = flip_map(srgb(master), srgb(image))
    print(f"{'class':30s} {'pixels':>8s} {'share':>7s} {'of RMSE²':>9s} {'of display RMSE²':>17s} {'of FLIP':>8s}")
    for name in sorted(set(kind.ravel())):
        mask = kind == name
        print(f"{name:30s} {int(mask.sum()):8d} {mask.mean():7.3f} {linear[mask].sum() / linear.sum():9.3f} "
              f"{display[mask].sum() / display.sum():17.3f} {flip[mask].sum() / flip.sum():8.3f}")
    print(f"RMSE {np.sqrt(linear.sum() / linear.size / 3):.5f}, display RMSE {np.sqrt(display.sum() / display.size / 3):.5f}, "
          f"FLIP {flip.mean():.5f}")
    if args.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        names = sorted(set(kind.ravel()))
        index = np.vectorize(names.index)(kind)
        fig, axes = plt.subplots(1, 2, figsize=(10, 4.6))
        shown = axes[0].imshow(np.sqrt(display / 3), cmap="magma", vmin=0, vmax=0.1)
        axes[0].set_title("display error per pixel (RMS over channels)", fontsize="small")
        fig.colorbar(shown, ax=axes[0], fraction=0.046)
        cmap = plt.get_cmap("tab10", len(names))
        axes[1].imshow(index, cmap=cmap, vmin=-0.5, vmax=len(names) - 0.5, interpolation="nearest")
        axes[1].set_title("class of each pixel", fontsize="small")
        handles = [plt.Rectangle((0, 0), 1, 1, color=cmap(i)) for i in range(len(names))]
        axes[1].legend(handles, names, fontsize="x-small", loc="lower left", bbox_to_anchor=(1.02, 0))
        for ax in axes:
            ax.set_xticks([])
            ax.set_yticks([])
        fig.savefig(args.png, dpi=90, bbox_inches="tight")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
