#!/usr/bin/env python3
"""The sheet of `hab compare --sheet` (matplotlib): the master and each run's image, the
hierarchy's localization map with its legend, and each run's error map |L - master| (luminance
of the linear images) on one shared colour scale with a colour bar.

  .venv/bin/python tools/compare_sheet.py COMPARE_REPORT.json --out sheet.png

COMPARE_REPORT.json is what `hab compare` writes for it (rows with their image paths, the
master's path, the localization map and its legend). Prints {"width": W, "height": H} of the
PNG written (to a temporary name first, renamed when complete).
"""
import argparse
import json
import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "studies"))
from exr import read_rgb  # noqa: E402

DPI = 100
PANEL_INCHES = 3.0


def display(image):
    """sRGB of clamp(L, 0, 1): what ALGORITHM.md §11's display RMSE compares."""
    c = np.clip(image, 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


def luminance(image):
    return image @ np.array([0.2126, 0.7152, 0.0722])


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("report")
    parser.add_argument("--out", required=True)
    args = parser.parse_args(argv)
    report = json.loads(Path(args.report).read_text())
    master = read_rgb(report["master"])
    rows = report["rows"]
    columns = 1 + len(rows)
    errors = [np.abs(luminance(read_rgb(r["image"])) - luminance(master)) for r in rows]
    # One scale for every error map: the 99th percentile of all of them (a few light pixels
    # would otherwise wash the rest out); larger errors saturate.
    scale = float(np.percentile(np.concatenate([e.ravel() for e in errors]), 99)) if errors else 1.0
    scale = scale if scale > 0 else 1.0

    figure, axes = plt.subplots(2, columns, figsize=(PANEL_INCHES * columns, 2 * PANEL_INCHES + 0.6), dpi=DPI,
                                squeeze=False)
    for a in axes.ravel():
        a.set_xticks([])
        a.set_yticks([])
    axes[0][0].imshow(display(master), interpolation="nearest")
    axes[0][0].set_title("master", fontsize=9)
    image_map = None
    for k, (row, error) in enumerate(zip(rows, errors)):
        e = row["errors"]
        axes[0][k + 1].imshow(display(read_rgb(row["image"])), interpolation="nearest")
        axes[0][k + 1].set_title(f"{row['label']}\nlight spp {row['spp_shaded']:.3g}, display RMSE "
                                 f"{e['display_rmse']:.3g}", fontsize=8)
        image_map = axes[1][k + 1].imshow(error, cmap="inferno", vmin=0.0, vmax=scale, interpolation="nearest")
        flip = e.get("flip")
        axes[1][k + 1].set_title(f"|L - master| (luminance)\nRMSE {e['rmse']:.3g}" +
                                 (f", FLIP {flip:.3g}" if flip is not None else ""), fontsize=8)
    maps = [r for r in rows if r.get("localization_map")]
    if maps:
        axes[1][0].imshow(plt.imread(maps[0]["localization_map"]), interpolation="nearest")
        axes[1][0].set_title("localization map (hierarchical)", fontsize=8)
        legend = [Patch(facecolor=entry["rgb"], edgecolor="black", label=entry["label"])
                  for entry in report.get("localization_legend", [])]
        if legend:
            axes[1][0].legend(handles=legend, loc="upper center", bbox_to_anchor=(0.5, -0.02), ncol=2, fontsize=6,
                              frameon=False)
    else:
        axes[1][0].axis("off")
    if image_map is not None:
        bar = figure.colorbar(image_map, ax=[axes[1][k + 1] for k in range(len(rows))], fraction=0.025, pad=0.01)
        bar.set_label(f"|L - master|, one scale (99th percentile {scale:.3g}; above it saturates)", fontsize=7)
    figure.suptitle(f"hab compare: {report['scene']} {report['width']}x{report['height']}, "
                    f"hierarchy at {report['spp']:g} spp", fontsize=10)
    temporary = f"{args.out}.tmp-{os.getpid()}"
    try:
        figure.savefig(temporary, format="png", dpi=DPI)
        with open(temporary, "rb") as f:
            header = f.read(24)  # the signature, then IHDR: width and height, big-endian
        width, height = int.from_bytes(header[16:20], "big"), int.from_bytes(header[20:24], "big")
        os.replace(temporary, args.out)
    finally:
        if os.path.exists(temporary):
            os.remove(temporary)
    print(json.dumps({"width": width, "height": height}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
