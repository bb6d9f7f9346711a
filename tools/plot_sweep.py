#!/usr/bin/env python3
"""Plots of a `hab sweep` results file, and the work saved at equal RMSE.

    .venv/bin/python tools/plot_sweep.py results.json --out-dir plots/

Writes rmse_vs_spp.png (log-log, mean over seeds with the min-max spread, the paper's
figure 4), rmse_vs_time.png and localization.png (the share of localized points of each
hierarchical series), and prints, as a Markdown table, how many samples per pixel each
method needs to reach the RMSE the hierarchical series reaches (interpolated log-log).
"""
import argparse
import json
import math
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MEASURED = {"index", "spp_shaded", "rmse", "master_rmse_estimate", "wall_time_s", "command"}


def series_key(row):
    """Everything that names a series: the options other than spp and seed."""
    return tuple(sorted((k, v) for k, v in row.items()
                        if k not in MEASURED and k not in ("spp", "seed") and not k.startswith("share_")))


def label(key):
    d = dict(key)
    parts = [str(d.pop("method", "?"))]
    parts += [f"{k}={v}" for k, v in d.items() if k not in ("scene", "width", "height")]
    return " ".join(parts)


def summarize(rows):
    """series -> sorted list of (mean shaded spp, mean rmse, min rmse, max rmse, mean time, mean localized share)."""
    groups = defaultdict(lambda: defaultdict(list))
    for row in rows:
        groups[series_key(row)][row["spp"]].append(row)
    out = {}
    for key, by_spp in groups.items():
        points = []
        for spp, runs in sorted(by_spp.items()):
            rmse = [r["rmse"] for r in runs]
            localized = [r.get("share_LOCAL", 0.0) + r.get("share_FAILSAFE", 0.0) for r in runs]
            points.append((sum(r["spp_shaded"] for r in runs) / len(runs), sum(rmse) / len(rmse), min(rmse), max(rmse),
                           sum(r["wall_time_s"] for r in runs) / len(runs), sum(localized) / len(localized), len(runs)))
        out[key] = points
    return out


def spp_for_rmse(points, target):
    """The shaded spp at which a series reaches `target`, interpolated log-log; None outside its range."""
    for (s0, e0, *_), (s1, e1, *_) in zip(points, points[1:]):
        if min(e0, e1) <= target <= max(e0, e1) and e0 != e1:
            t = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(s0) + t * (math.log(s1) - math.log(s0)))
    return None


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", help="results JSON written by hab sweep (or hab sweep --merge)")
    parser.add_argument("--out-dir", default=".", help="where the PNG files go")
    args = parser.parse_args(argv)
    try:
        with open(args.results) as f:
            rows = json.load(f)["rows"]
    except (OSError, ValueError, KeyError) as error:
        print(f"plot_sweep: {args.results}: not a hab sweep results file ({error})", file=sys.stderr)
        return 2
    if not rows:
        print(f"plot_sweep: {args.results}: no rows", file=sys.stderr)
        return 2
    os.makedirs(args.out_dir, exist_ok=True)
    series = summarize(rows)
    master_error = min(r["master_rmse_estimate"] for r in rows)

    fig, ax = plt.subplots(figsize=(7, 5))
    for key, pts in sorted(series.items(), key=lambda kv: label(kv[0])):
        xs = [p[0] for p in pts]
        ax.plot(xs, [p[1] for p in pts], marker="o", label=label(key))
        ax.fill_between(xs, [p[2] for p in pts], [p[3] for p in pts], alpha=0.2)
    ax.axhline(master_error, color="grey", linestyle="--", label="master's own error (estimate)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("samples per pixel shaded")
    ax.set_ylabel("RMSE against the master")
    ax.set_title(f"{rows[0].get('scene', '')}: RMSE against spp (mean and spread over seeds)")
    ax.legend(fontsize="small")
    fig.savefig(os.path.join(args.out_dir, "rmse_vs_spp.png"), dpi=110, bbox_inches="tight")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 5))
    for key, pts in sorted(series.items(), key=lambda kv: label(kv[0])):
        ax.plot([max(p[4], 1e-6) for p in pts], [p[1] for p in pts], marker="o", label=label(key))
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time per run (s)")
    ax.set_ylabel("RMSE against the master")
    ax.legend(fontsize="small")
    fig.savefig(os.path.join(args.out_dir, "rmse_vs_time.png"), dpi=110, bbox_inches="tight")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 5))
    for key, pts in sorted(series.items(), key=lambda kv: label(kv[0])):
        if dict(key).get("method") != "hierarchical":
            continue
        ax.plot([p[0] for p in pts], [p[5] for p in pts], marker="o", label=label(key))
    ax.set_xscale("log")
    ax.set_xlabel("samples per pixel shaded")
    ax.set_ylabel("share of localized points (LOCAL + FAILSAFE)")
    ax.legend(fontsize="small")
    fig.savefig(os.path.join(args.out_dir, "localization.png"), dpi=110, bbox_inches="tight")
    plt.close(fig)

    print("| hierarchical series | its spp | its RMSE | method | spp for that RMSE | work saved |")
    print("|---|---|---|---|---|---|")
    for key, pts in sorted(series.items(), key=lambda kv: label(kv[0])):
        if dict(key).get("method") != "hierarchical":
            continue
        for spp, rmse, *_ in pts:
            if rmse <= 3 * master_error:
                continue  # below the master's own error no comparison is made
            for other_key, other in sorted(series.items(), key=lambda kv: label(kv[0])):
                if dict(other_key).get("method") == "hierarchical":
                    continue
                needed = spp_for_rmse(other, rmse)
                needed_text = f"{needed:.3g}" if needed else "-"
                saved = f"{needed / spp:.2f}x" if needed else "outside the measured range"
                print(f"| {label(key)} | {spp:.3g} | {rmse:.4g} | {label(other_key)} | {needed_text} | {saved} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
