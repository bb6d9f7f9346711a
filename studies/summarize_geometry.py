#!/usr/bin/env python3
"""The geometry study's tables (docs/results.md, "The geometry criterion and demodulated
shading"): per series and requested spp, the light and primary spp shaded, every error measure
(mean over seeds), the wall time, and the work saved against the accumulation buffer of the same
results at equal display RMSE, FLIP and RMSE (its spp for that error over the series' own,
interpolated log-log by tools/plot_sweep.py's cost_for_rmse; "-" outside accum's measured range).

    .venv/bin/python studies/summarize_geometry.py RESULTS.json [MORE.json …] [--accum-demodulated]
"""
import argparse
import importlib.util
import json
import sys
from collections import defaultdict
from pathlib import Path

spec = importlib.util.spec_from_file_location("plot_sweep", Path(__file__).resolve().parent.parent / "tools" / "plot_sweep.py")
plot_sweep = importlib.util.module_from_spec(spec)
spec.loader.exec_module(plot_sweep)

MEASURES = ("display_rmse", "flip", "rmse")


def name(row):
    if row["method"] == "accum":
        return "accum" + (" demodulated" if row.get("demodulate") is True else "")
    parts = []
    if row.get("geometry-criterion") is True:
        parts.append("geometry")
    if row.get("demodulate") is True:
        parts.append("demodulated")
    label = "hierarchical " + (" + ".join(parts) if parts else "(the paper's)")
    extras = [f"{k} {row[k]}" for k in ("nfail", "alpha", "splitting", "primary-spp", "tn", "tz") if k in row]
    return label + (", " + ", ".join(extras) if extras else "")


def main(argv):
    parser = argparse.ArgumentParser()
    parser.add_argument("results", nargs="+")
    parser.add_argument("--against", default="accum", help="the series to save work against (a name as printed)")
    args = parser.parse_args(argv)
    rows = []
    for path in args.results:
        rows += json.load(open(path))["rows"]
    groups = defaultdict(lambda: defaultdict(list))
    for r in rows:
        groups[name(r)][r["spp"]].append(r)
    reference = {m: plot_sweep.summarize([r for r in rows if name(r) == args.against], m) for m in MEASURES}
    reference = {m: next(iter(s.values())) if s else [] for m, s in reference.items()}
    mean = lambda runs, key: sum(r[key] for r in runs) / len(runs)  # noqa: E731
    print(f"| series | spp asked | light spp | primary spp | display RMSE | FLIP | RMSE | wall s | saved vs {args.against}: display RMSE / FLIP / RMSE |")
    print("|---|---|---|---|---|---|---|---|---|")
    for series in sorted(groups):
        for spp, runs in sorted(groups[series].items()):
            light = mean(runs, "spp_shaded")
            saved = []
            for m in MEASURES:
                needed = plot_sweep.cost_for_rmse(reference[m], mean(runs, m), "spp") if reference[m] else None
                saved.append(f"{needed / light:.2f}x" if needed else "-")
            print(f"| {series} | {spp} | {light:.3g} | {mean(runs, 'primary_spp'):.3g} | {mean(runs, 'display_rmse'):.4g} | "
                  f"{mean(runs, 'flip'):.4g} | {mean(runs, 'rmse'):.4g} | {mean(runs, 'wall_time_s'):.3g} | {' / '.join(saved)} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
