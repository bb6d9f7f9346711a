#!/usr/bin/env python3
"""Plots of `hab sweep` results files, and the work saved at equal RMSE.

    .venv/bin/python tools/plot_sweep.py results.json [more.json …] --out-dir plots/ [--prefix cornell_]

Writes (each name after --prefix):
- rmse_vs_spp.png: log-log, mean over seeds with the min-max spread (the paper's figure 4);
- rmse_vs_time.png: RMSE against the mean wall time of a run;
- rmse_vs_cycles.png: RMSE against the simulated controller cycles (rows of method
  "controller", `hab sim`), only when there are such rows;
- localization.png: the share of localized points (LOCAL + FAILSAFE) of each hierarchical
  series against spp;
- parameters.png: for every hierarchical option that takes several values, RMSE and the
  localized share against that option, one line per spp (mean over seeds and the other
  options), only when there is such an option.

With --measure M (rmse, display_rmse, relmse, flip, rmse_without_emitters: the error measures
of ALGORITHM.md §11 that the rows hold) the plots and the table use that measure instead of
RMSE; --all-measures prints the work-saved table once per measure the rows hold.

Prints, as Markdown, the work saved at equal RMSE: for each hierarchical series and each
other method's series of the same scene, size, sampler and splitting, the shaded spp (and the
wall time) that method needs to reach the RMSE the hierarchical series reaches, interpolated
log-log between measured points; and, where the results hold several samplers, the same for
each sampler against `random` of the same method (the quasi-Monte Carlo gain).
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

MEASURES = ("rmse", "display_rmse", "relmse", "flip", "rmse_without_emitters")
MEASURED = {"index", "spp_shaded", "primary_spp", "master_rmse_estimate", "wall_time_s", "command", "cycles",
            "cycles_reconstruction", "passes", "failsafe_passes", "geometry_submissions", "memory_bytes",
            "word_format", *MEASURES}
# What a comparison at equal RMSE holds fixed: the scene, its size, the sample sequence and the
# light sampling. Everything else (the method and its own options) is what is compared.
CONTEXT = ("scene", "width", "height", "sampler", "splitting")
HIERARCHICAL = ("hierarchical", "controller")
DPI = 90


def series_key(row):
    """Everything that names a series: the options other than spp and seed."""
    return tuple(sorted((k, v) for k, v in row.items()
                        if k not in MEASURED and k not in ("spp", "seed") and not k.startswith(("share_", "localized_"))))


def label(key, skip=("scene", "width", "height")):
    d = dict(key)
    parts = [str(d.pop("method", "?"))]
    parts += [f"{k}={v}" for k, v in d.items() if k not in skip]
    return " ".join(parts)


def context(key):
    d = dict(key)
    return tuple(d.get(k, 1 if k == "splitting" else None) for k in CONTEXT)


def mean(values):
    values = list(values)
    return sum(values) / len(values)


def summarize(rows, measure="rmse"):
    """series -> points sorted by spp: dicts of mean shaded spp, the measure (as "rmse": mean,
    min, max), time, localized share, cycles; rows without the measure are left out."""
    rows = [dict(r, rmse=r[measure]) for r in rows if r.get(measure) is not None]
    groups = defaultdict(lambda: defaultdict(list))
    for row in rows:
        groups[series_key(row)][row["spp"]].append(row)
    out = {}
    for key, by_spp in groups.items():
        points = []
        for spp, runs in sorted(by_spp.items()):
            rmse = [r["rmse"] for r in runs]
            points.append({
                "spp": mean(r["spp_shaded"] for r in runs),
                "primary_spp": mean(r.get("primary_spp", 0.0) for r in runs),
                "rmse": mean(rmse), "min": min(rmse), "max": max(rmse),
                "time": mean(r["wall_time_s"] for r in runs),
                "localized": mean(r.get("share_LOCAL", 0.0) + r.get("share_FAILSAFE", 0.0) for r in runs),
                "cycles": mean(r["cycles"] for r in runs) if all("cycles" in r for r in runs) else None,
                "seeds": len(runs),
            })
        out[key] = points
    return out


def cost_for_rmse(points, target, cost="spp"):
    """The cost (shaded spp, or wall time) at which a series reaches `target`, interpolated
    log-log between its measured points; None outside its range."""
    for p0, p1 in zip(points, points[1:]):
        e0, e1 = p0["rmse"], p1["rmse"]
        s0, s1 = max(p0[cost], 1e-9), max(p1[cost], 1e-9)
        if min(e0, e1) <= target <= max(e0, e1) and e0 != e1:
            t = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(s0) + t * (math.log(s1) - math.log(s0)))
    return None


def spp_for_rmse(points, target):
    return cost_for_rmse(points, target, "spp")


def plot_lines(series, x, path, xlabel, title, master_error=None, spread=False, only=None, ylabel="RMSE against the master"):
    fig, ax = plt.subplots(figsize=(7, 5))
    drawn = 0
    for key, pts in sorted(series.items(), key=lambda kv: label(kv[0])):
        if only and not only(key, pts):
            continue
        xs = [max(p[x], 1e-9) for p in pts]
        ax.plot(xs, [p["rmse"] for p in pts], marker="o", markersize=3, label=label(key))
        if spread:
            ax.fill_between(xs, [p["min"] for p in pts], [p["max"] for p in pts], alpha=0.2)
        drawn += 1
    if master_error is not None:
        ax.axhline(master_error, color="grey", linestyle="--", label="master's own error (estimate)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize="medium")
    ax.grid(True, which="both", alpha=0.2)
    ax.legend(fontsize="x-small")
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return drawn


def plot_parameters(rows, path, scene):
    """RMSE and localized share against each hierarchical option that takes several values."""
    hier = [r for r in rows if r.get("method") == "hierarchical"]
    options = sorted({k for r in hier for k in r if k not in MEASURED and k not in ("spp", "seed", "method")
                      and not k.startswith(("share_", "localized_"))})
    # the options of the grid: present in every hierarchical row, with several values
    varying = [k for k in options if all(k in r for r in hier) and len({str(r[k]) for r in hier}) > 1
               and k not in CONTEXT]
    if not varying:
        return False
    fig, axes = plt.subplots(2, len(varying), figsize=(3.6 * len(varying), 6), squeeze=False)
    for col, option in enumerate(varying):
        for spp in sorted({r["spp"] for r in hier}):
            by_value = defaultdict(list)
            for r in hier:
                if r["spp"] == spp:
                    by_value[r.get(option)].append(r)
            values = sorted(by_value, key=lambda v: (isinstance(v, str), v))
            xs = list(range(len(values))) if any(isinstance(v, str) for v in values) else values
            axes[0][col].plot(xs, [mean(r["rmse"] for r in by_value[v]) for v in values], marker="o", label=f"spp {spp}")
            axes[1][col].plot(xs, [mean(r.get("share_LOCAL", 0) + r.get("share_FAILSAFE", 0) for r in by_value[v])
                                   for v in values], marker="o", label=f"spp {spp}")
            if any(isinstance(v, str) for v in values):
                for ax in (axes[0][col], axes[1][col]):
                    ax.set_xticks(xs)
                    ax.set_xticklabels([str(v) for v in values], fontsize="x-small", rotation=20)
        axes[0][col].set_yscale("log")
        axes[0][col].set_title(option, fontsize="medium")
        axes[1][col].set_xlabel(option)
    axes[0][0].set_ylabel("RMSE (mean over seeds and other options)")
    axes[1][0].set_ylabel("localized share (LOCAL + FAILSAFE)")
    axes[0][0].legend(fontsize="x-small")
    fig.suptitle(f"{scene}: the hierarchical method's parameters", fontsize="medium")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return True


def work_saved_table(series, master_error, measure="RMSE"):
    lines = [f"| hierarchical series | its spp | its {measure} | method (same scene, sampler, splitting) | spp for that {measure} | work saved (spp) | time saved |",
             "|---|---|---|---|---|---|---|"]
    for key, pts in sorted(series.items(), key=lambda kv: label(kv[0])):
        if dict(key).get("method") not in HIERARCHICAL:
            continue
        for p in pts:
            if p["rmse"] <= 3 * master_error:
                continue  # below the master's own error no comparison is made
            for other_key, other in sorted(series.items(), key=lambda kv: label(kv[0])):
                if dict(other_key).get("method") in HIERARCHICAL or context(other_key) != context(key):
                    continue
                needed = cost_for_rmse(other, p["rmse"], "spp")
                needed_time = cost_for_rmse(other, p["rmse"], "time")
                saved = f"{needed / p['spp']:.2f}x" if needed else "outside the measured range"
                time_saved = f"{needed_time / max(p['time'], 1e-9):.2f}x" if needed_time else "-"
                lines.append(f"| {label(key)} | {p['spp']:.3g} | {p['rmse']:.4g} | {label(other_key)} | "
                             f"{f'{needed:.3g}' if needed else '-'} | {saved} | {time_saved} |")
    return lines


def sampler_table(series, master_error):
    """Each sampler's series against `random` of the same method, options and scene."""
    def without_sampler(key):
        return tuple((k, v) for k, v in key if k != "sampler")
    randoms = {without_sampler(k): pts for k, pts in series.items() if dict(k).get("sampler") == "random"}
    lines = ["| series | sampler | its spp | its RMSE | random's spp for that RMSE | work saved (spp) |",
             "|---|---|---|---|---|---|"]
    found = False
    for key, pts in sorted(series.items(), key=lambda kv: label(kv[0])):
        sampler = dict(key).get("sampler")
        if sampler in (None, "random") or without_sampler(key) not in randoms:
            continue
        for p in pts:
            if p["rmse"] <= 3 * master_error:
                continue
            needed = spp_for_rmse(randoms[without_sampler(key)], p["rmse"])
            found = True
            needed_text = f"{needed:.3g}" if needed else "-"
            saved = f"{needed / p['spp']:.2f}x" if needed else "outside the measured range"
            lines.append(f"| {label(without_sampler(key))} | {sampler} | {p['spp']:.3g} | {p['rmse']:.4g} | "
                         f"{needed_text} | {saved} |")
    return lines if found else []


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+", help="results JSON written by hab sweep (or hab sweep --merge)")
    parser.add_argument("--out-dir", default=".", help="where the PNG files go")
    parser.add_argument("--prefix", default="", help="prefix of the PNG file names")
    parser.add_argument("--measure", default="rmse", choices=MEASURES, help="the error measure of the plots and table")
    parser.add_argument("--all-measures", action="store_true", help="print the work-saved table for every measure")
    args = parser.parse_args(argv)
    rows = []
    for path in args.results:
        try:
            with open(path) as f:
                rows += json.load(f)["rows"]
        except (OSError, ValueError, KeyError, TypeError) as error:
            print(f"plot_sweep: {path}: not a hab sweep results file ({error})", file=sys.stderr)
            return 2
    if not rows:
        print(f"plot_sweep: {' '.join(args.results)}: no rows", file=sys.stderr)
        return 2
    os.makedirs(args.out_dir, exist_ok=True)
    out = lambda name: os.path.join(args.out_dir, args.prefix + name)  # noqa: E731
    series = summarize(rows, args.measure)
    if not series:
        print(f"plot_sweep: no row holds the measure {args.measure}", file=sys.stderr)
        return 2
    # The master's own error is estimated in RMSE: it sets a floor for that measure only.
    master_error = min(r["master_rmse_estimate"] for r in rows) if args.measure == "rmse" else 0.0
    name = {"rmse": "RMSE", "display_rmse": "display RMSE", "relmse": "relMSE", "flip": "FLIP",
            "rmse_without_emitters": "RMSE without emitter pixels"}[args.measure]
    scene = rows[0].get("scene", "")
    size = f"{rows[0]['width']}x{rows[0]['height']}" if "width" in rows[0] and "height" in rows[0] else ""

    stem = "rmse" if args.measure == "rmse" else args.measure
    plot_lines(series, "spp", out(f"{stem}_vs_spp.png"), "light samples per pixel shaded",
               f"{scene} {size}: {name} against spp (mean and min-max over seeds)",
               master_error if master_error > 0 else None, spread=True, ylabel=f"{name} against the master")
    plot_lines(series, "time", out(f"{stem}_vs_time.png"), "wall time per run (s; a shared, loaded machine)",
               f"{scene} {size}: {name} against wall time", ylabel=f"{name} against the master")
    if any(p["cycles"] for pts in series.values() for p in pts):
        plot_lines(series, "cycles", out(f"{stem}_vs_cycles.png"), "simulated controller cycles (to the end of the frame)",
                   f"{scene} {size}: {name} against controller cycles (hab sim)",
                   only=lambda key, pts: all(p["cycles"] for p in pts), ylabel=f"{name} against the master")

    fig, ax = plt.subplots(figsize=(7, 5))
    for key, pts in sorted(series.items(), key=lambda kv: label(kv[0])):
        if dict(key).get("method") not in HIERARCHICAL:
            continue
        ax.plot([p["spp"] for p in pts], [p["localized"] for p in pts], marker="o", markersize=3, label=label(key))
    ax.set_xscale("log")
    ax.set_xlabel("samples per pixel shaded")
    ax.set_ylabel("share of localized points (LOCAL + FAILSAFE)")
    ax.set_title(f"{scene} {size}: localization", fontsize="medium")
    ax.legend(fontsize="x-small")
    fig.savefig(out("localization.png"), dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    plot_parameters(rows, out("parameters.png"), scene)

    if args.all_measures:
        for measure in MEASURES:
            if not any(r.get(measure) is not None for r in rows):
                continue
            floor = min(r["master_rmse_estimate"] for r in rows) if measure == "rmse" else 0.0
            print(f"\n**{measure}**\n")
            print("\n".join(work_saved_table(summarize(rows, measure), floor, measure)))
    else:
        print("\n".join(work_saved_table(series, master_error, name)))
    samplers = sampler_table(series, master_error)
    if samplers:
        print()
        print("\n".join(samplers))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
