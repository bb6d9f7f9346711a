#!/usr/bin/env python3
"""The geometry study's tables (docs/results.md, "The geometry criterion and demodulated
shading"): per series and requested spp, the light and primary spp shaded, every error measure
(mean over seeds), the wall time, and the work saved against the accumulation buffer of the same
results and splitting at equal display RMSE, FLIP and RMSE (its spp for that error over the series' own,
interpolated log-log by tools/plot_sweep.py's cost_for_rmse; "-" outside accum's measured range).

    .venv/bin/python studies/summarize_geometry.py RESULTS.json [MORE.json …] [--against SERIES]

With controller runs (`"method": "controller"`, hab sim) it adds the simulated cycles and the
cycles saved against `--against "controller m=0"` (the accumulation buffer on the same hardware).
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


def splitting(row):
    return int(row.get("splitting", 1))


def name(row):
    if row["method"] == "accum":
        edges = row.get("emitter-edge-samples", "off")
        return ("accum" + (" demodulated" if row.get("demodulate") is True else "")
                + (f", emitter-edge-samples {edges}" if str(edges) != "off" else "")
                + (f", splitting {splitting(row)}" if splitting(row) != 1 else ""))
    if row["method"] == "controller" and int(row.get("levels", 4)) == 0:
        return "controller m=0"  # the accumulation buffer on the simulated controller
    # A switch the row does not name ran at hab's default: on, unless with --paper (the
    # surface predictor also needs the geometry criterion).
    default = row.get("paper") is not True
    geometry = row.get("geometry-criterion", default) is True
    parts = []
    if geometry:
        parts.append("geometry")
    if row.get("demodulate", default) is True:
        parts.append("demodulated")
    if geometry and row.get("surface-predictor", default) is True:
        parts.append("surface predictor")
    if row.get("shared-zeros", default and int(row.get("levels", 4)) > 0) is True:
        parts.append("shared zeros")
    method = "controller m=" + str(row.get("levels", 4)) if row["method"] == "controller" else "hierarchical"
    label = method + " " + (" + ".join(parts) if parts else "(the paper's)")
    extras = [f"{k} {row[k]}" for k in ("nfail", "alpha", "splitting", "primary-spp", "tn", "tz", "level-samples", "t1-scale", "t2-scale", "thresholds") if k in row]
    # Emitter-edge samples: 256 by default where the hierarchy demodulates (levels > 0, not
    # --paper); a row that does not name them and ran before that default was pinned "off".
    demodulated = row.get("demodulate", default) is True
    edges = row.get("emitter-edge-samples", 256 if default and demodulated and int(row.get("levels", 4)) > 0 else "off")
    if str(edges) != "off":
        extras.append(f"emitter-edge-samples {edges}")
    return label + (", " + ", ".join(extras) if extras else "")


def main(argv):
    parser = argparse.ArgumentParser()
    parser.add_argument("results", nargs="+")
    parser.add_argument("--against", default="accum",
                        help="the series to save work against (a name as printed, less its splitting: each series is "
                        "compared with the one of its own splitting, since splitting lowers accum's error too)")
    args = parser.parse_args(argv)
    rows = []
    for path in args.results:
        rows += json.load(open(path))["rows"]
    groups = defaultdict(lambda: defaultdict(list))
    for r in rows:
        groups[name(r)][r["spp"]].append(r)
    def reference_of(k):
        against = args.against + (f", splitting {k}" if k != 1 else "")
        # One series of every row of that name, whichever file or options it came from (a row
        # that says demodulate false and one that does not say it are the same accum).
        keep = ("method", "spp", "seed", "spp_shaded", "primary_spp", "wall_time_s", "cycles") + MEASURES
        same = [{k: r[k] for k in keep if k in r} for r in rows if name(r) == against]
        summaries = {m: plot_sweep.summarize(same, m) for m in MEASURES}
        return {m: next(iter(s.values())) if s else [] for m, s in summaries.items()}
    references = {k: reference_of(k) for k in sorted({splitting(r) for r in rows})}
    mean = lambda runs, key: sum(r[key] for r in runs) / len(runs)  # noqa: E731
    cycles = all("cycles" in r for r in rows)  # controller runs: the cost in simulated cycles too
    print(f"| series | spp asked | light spp | primary spp | display RMSE | FLIP | RMSE | wall s | saved vs {args.against}: display RMSE / FLIP / RMSE |"
          + (" Mcycles | cycles saved: display RMSE / FLIP |" if cycles else ""))
    print("|---|---|---|---|---|---|---|---|---|" + ("---|---|" if cycles else ""))
    for series in sorted(groups):
        for spp, runs in sorted(groups[series].items()):
            light = mean(runs, "spp_shaded")
            reference = references[splitting(runs[0])]
            saved = []
            for m in MEASURES:
                needed = plot_sweep.cost_for_rmse(reference[m], mean(runs, m), "spp") if reference[m] else None
                saved.append(f"{needed / light:.2f}x" if needed else "-")
            extra = ""
            if cycles:
                spent = mean(runs, "cycles")
                by_cycles = [plot_sweep.cost_for_rmse(reference[m], mean(runs, m), "cycles") if reference[m] else None
                             for m in ("display_rmse", "flip")]
                extra = f" {spent / 1e6:.3g} | " + " / ".join(f"{c / spent:.2f}x" if c else "-" for c in by_cycles) + " |"
            print(f"| {series} | {spp} | {light:.3g} | {mean(runs, 'primary_spp'):.3g} | {mean(runs, 'display_rmse'):.4g} | "
                  f"{mean(runs, 'flip'):.4g} | {mean(runs, 'rmse'):.4g} | {mean(runs, 'wall_time_s'):.3g} | {' / '.join(saved)} |{extra}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
