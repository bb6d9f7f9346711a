#!/usr/bin/env python3
"""The controller's memory study (issue 14, item 5; docs/results.md, "The memory study"): the
hierarchy against the accumulation buffer on the same hardware, at equal RMSE and equal display
RMSE: cycles, DRAM bytes and energy, for each DRAM class and level-store (SRAM) size.

    .venv/bin/python studies/memory_study.py --scene softshadow --size 256 [--size 512] \\
        [--hab build/hab] [--spp 4 8 16 32] [--accum-spp 2 4 8 16 32 64] \\
        [--methods hierarchical paper] [--dram lpddr4-3200 hbm2] [--sram 0 65536 262144 1048576] \\
        [--order raster level] [--cache 0 262144] [--fragment-order sample tile] \
        [--hw-extra '{"word_format": {"type": "fp16"}}'] [--master-spp 1024] [--jobs 2] --out DIR

Every run is `hab sim --report` (JSON) with the scan-out off (its free-running display reads
grow with the run's length, which would charge the slower memory twice). Methods: `hierarchical`
(hab sim's defaults, m = 4: criterion 4, demodulation), `paper` (`--paper`, m = 4), `accum`
(m = 0 with both off: the accumulation buffer on the same controller, with the hierarchy's records) and `accum-lean`
(the same with records of the count and the sums only, memory.record_min_max and
record_depth_words false: what an accumulation buffer built for itself would hold). The images do not depend
on the memory (tested: the memory changes timing only), so each method's RMSE at each spp is
one number; the accumulation buffer's cycles, bytes and energy at a hierarchical run's RMSE are
interpolated linearly in log(RMSE)-log(figure) between its two neighbouring spp (never
extrapolated: outside its range the row says so). The master: `hab master` for the analytic
scenes, Mitsuba 3 (tools/mitsuba_master.py) for the Cornell box. Writes DIR/runs.json (every
run's figures) and DIR/study.md (the tables), and prints the tables and the issue's target. `--cache`
adds a record cache of that many bytes (memory.cache) and `--fragment-order tile` the tile-ordered
renderer port (renderer_port.order), on every method alike; `--hw-extra` is a JSON object merged
into every method's hardware configuration (a word format, a record layout). The target: at
256 KiB of SRAM the hierarchical frame moves at most half the accumulation buffer's DRAM bytes
and spends at most half its energy at equal RMSE.
"""
import argparse
import concurrent.futures
import hashlib
import json
import math
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

METHOD_FLAGS = {
    "hierarchical": ["--levels", "4"],
    "paper": ["--levels", "4", "--paper"],
    "accum": ["--levels", "0", "--no-geometry-criterion", "--no-demodulate"],
    "accum-lean": ["--levels", "0", "--no-geometry-criterion", "--no-demodulate"],
}
BASELINES = ("accum", "accum-lean")
TARGET_SRAM = 256 * 1024


def hardware(dram, sram, order, cache=0, fragment_order="sample", lean=False):
    hw = {"scan_out": {"enabled": False}, "memory": {"kind": "dram", "dram": {"preset": dram}, "record_order": order}}
    if cache > 0:
        hw["memory"]["cache"] = {"bytes": cache}
    if fragment_order != "sample":
        hw["renderer_port"] = {"order": fragment_order}
    hw = merged(hw, HW_EXTRA)
    if lean:  # what an accumulation buffer built for itself holds: the count and the sums
        hw["memory"]["record_min_max"] = False
        hw["memory"]["record_depth_words"] = False
    if sram > 0:
        hw["memory"]["sram"] = {"bytes": sram}
    return hw


def make_master(args, size, out):
    path = os.path.join(out, f"master-{args.scene}-{size}.exr")
    if os.path.exists(path):
        return path
    if args.scene == "cornell":
        cmd = [sys.executable, os.path.join(ROOT, "tools", "mitsuba_master.py"), "--width", str(size), "--height",
               str(size), "--spp", str(args.master_spp), "--seed", "7", "--out", path]
    else:
        cmd = [args.hab, "master", "--scene", args.scene, "--width", str(size), "--height", str(size), "--spp",
               str(args.master_spp), "--seed", "7", "--out", path]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return path


HW_EXTRA = {}  # --hw-extra, merged into every configuration


def merged(base, extra):
    out = dict(base)
    for key, value in extra.items():
        out[key] = merged(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def config_name(dram, sram, order, cache, fragment_order):
    extra = (f"-cache{cache}" if cache else "") + ("" if fragment_order == "sample" else f"-{fragment_order}")
    if HW_EXTRA:  # reports of another --hw-extra are never reused
        extra += "-" + hashlib.sha256(json.dumps(HW_EXTRA, sort_keys=True).encode()).hexdigest()[:8]
    return f"{dram}-{sram}-{order}{extra}"


def run_one(args, size, master, method, spp, config, out):
    dram, sram, order, cache, fragment_order = config
    name = f"{args.scene}-{size}-{method}-{spp}-{config_name(*config)}"
    report = os.path.join(out, "reports", name + ".json")
    if not os.path.exists(report):
        hw_path = os.path.join(out, "hw", f"{config_name(*config)}{'-lean' if method == 'accum-lean' else ''}.json")
        cmd = [args.hab, "sim", "--scene", args.scene, "--width", str(size), "--height", str(size), "--spp", str(spp),
               "--seed", str(args.seed), *METHOD_FLAGS[method], "--hw", hw_path, "--master", master, "--out",
               os.path.join(out, "images", name + ".exr"), "--report", report + ".tmp"]
        done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if done.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed: {done.stderr.strip()}")
        os.replace(report + ".tmp", report)
    with open(report) as f:
        r = json.load(f)
    s = r["stats"]
    return {
        "scene": args.scene, "size": size, "method": method, "spp": spp, "dram": dram, "sram": sram, "order": order,
        "cache": cache, "fragment_order": fragment_order,
        "spp_shaded": r["spp_shaded"], "rmse": r["errors"]["rmse"], "display_rmse": r["errors"]["display_rmse"],
        "cycles": r["cycles"], "dram_bytes": s["dram.bytes_read"] + s["dram.bytes_written"],
        "sram_bytes": s.get("sram.bytes_read", 0) + s.get("sram.bytes_written", 0),
        "accesses": s["memory.reads"] + s["memory.writes"] + s.get("sram.reads", 0) + s.get("sram.writes", 0),
        "sram_accesses": s.get("sram.reads", 0) + s.get("sram.writes", 0),
        "dram_bytes_by_client": {c: s[f"memory.{c}.read_bytes"] + s[f"memory.{c}.write_bytes"]
                                 for c in ("accumulator", "refiner", "geometry") if f"memory.{c}.read_bytes" in s},
        "energy_pj": s["energy_pj.total"], "dram_energy_pj": s["energy_pj.dram.total"],
        "background_pj": s["energy_pj.dram.background"], "levels_on_chip": s.get("sram.levels_on_chip", 0),
        "cache_hit_rate": s.get("cache.read_hits", 0) / max(1, s.get("cache.read_hits", 0) + s.get("cache.read_misses", 0)),
    }


def at_error(curve, error_key, error, figure):
    """The figure of the accumulation buffer's curve at `error`, log-log between neighbours."""
    points = sorted(curve, key=lambda row: row[error_key])
    for a, b in zip(points, points[1:]):
        if a[error_key] <= error <= b[error_key]:
            if b[error_key] == a[error_key]:
                return a[figure]
            t = (math.log(error) - math.log(a[error_key])) / (math.log(b[error_key]) - math.log(a[error_key]))
            if a[figure] <= 0 or b[figure] <= 0:  # nothing off chip at one end: linear
                return a[figure] + t * (b[figure] - a[figure])
            return math.exp(math.log(a[figure]) + t * (math.log(b[figure]) - math.log(a[figure])))
    return None


def ratio_text(value):
    return "outside" if value is None else f"{value:.2f}"


def ratios(r, baseline, error_key, figures):
    """r's figures over the baseline's at r's error (None outside the baseline's range)."""
    out = {}
    for f in figures:
        at = at_error(baseline, error_key, r[error_key], f)
        out[f] = None if not at else r[f] / at
    return out


def tables(rows, args):
    lines = []
    summary = []
    figures = ("cycles", "dram_bytes", "energy_pj")
    for size in args.size:
        for dram in args.dram:
            lines.append(f"\n#### {args.scene} {size}x{size}, {dram}\n")
            lines.append("| SRAM | method | spp (shaded) | RMSE | display RMSE | cycles | DRAM MB | energy uJ | "
                         "x accum at equal RMSE: cycles, bytes, energy | x lean accum | "
                         "x accum at equal display RMSE: bytes, energy |")
            lines.append("|---|---|---|---|---|---|---|---|---|---|---|")
            for sram, order, cache, fragment_order in ((sram, order, cache, fo) for sram in args.sram for order in args.order
                                                       for cache in args.cache for fo in args.fragment_order):
                key = (size, dram, sram, order, cache, fragment_order)
                same = [r for r in rows if (r["size"], r["dram"], r["sram"], r["order"], r["cache"], r["fragment_order"]) == key]
                base = {b: [r for r in same if r["method"] == b] for b in BASELINES}
                for method in [*args.methods, *BASELINES]:
                    for r in sorted((r for r in same if r["method"] == method), key=lambda r: r["spp"]):
                        cells = ["", "", ""]
                        if method not in BASELINES:
                            vs = {b: ratios(r, base[b], "rmse", figures) for b in BASELINES}
                            vsd = ratios(r, base["accum"], "display_rmse", figures)
                            cells = [", ".join(ratio_text(vs["accum"][f]) for f in figures),
                                     ", ".join(ratio_text(vs["accum-lean"][f]) for f in figures),
                                     ", ".join(ratio_text(vsd[f]) for f in figures[1:])]
                            summary.append({"size": size, "dram": dram, "sram": sram, "order": order, "cache": cache,
                                            "fragment_order": fragment_order, "method": method,
                                            "spp": r["spp"], "rmse": r["rmse"], "vs_accum": vs["accum"],
                                            "vs_lean_accum": vs["accum-lean"], "vs_accum_display": vsd})
                        on_chip = r["sram_accesses"] / max(1, r["accesses"])
                        sram_text = (f"0, {order}" if sram == 0 else
                                     f"{sram // 1024} KiB, {order} ({r['levels_on_chip']} levels, {100 * on_chip:.0f}% on chip)")
                        if cache:
                            sram_text += f"; cache {cache // 1024} KiB ({100 * r['cache_hit_rate']:.0f}% read hits)"
                        if fragment_order != "sample":
                            sram_text += f"; {fragment_order} order"
                        lines.append(f"| {sram_text} | {method} | {r['spp']} ({r['spp_shaded']:.2f}) | {r['rmse']:.5f} | "
                                     f"{r['display_rmse']:.5f} | {r['cycles']:,} | {r['dram_bytes'] / 1e6:.1f} | "
                                     f"{r['energy_pj'] / 1e6:.0f} | {cells[0]} | {cells[1]} | {cells[2]} |")
    return lines, summary


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hab", default=os.path.join(ROOT, "build", "hab"))
    parser.add_argument("--scene", default="softshadow")
    parser.add_argument("--size", type=int, action="append")
    parser.add_argument("--spp", type=int, nargs="+", default=[4, 8, 16, 32])
    parser.add_argument("--accum-spp", type=int, nargs="+", default=[2, 4, 8, 16, 32, 64])
    parser.add_argument("--methods", nargs="+", default=["hierarchical", "paper"], choices=["hierarchical", "paper"])
    parser.add_argument("--dram", nargs="+", default=["lpddr4-3200", "hbm2"])
    parser.add_argument("--sram", type=int, nargs="+", default=[0, 65536, 262144, 1048576])
    parser.add_argument("--order", nargs="+", default=["raster", "level"], choices=["raster", "level"])
    parser.add_argument("--cache", type=int, nargs="+", default=[0])
    parser.add_argument("--fragment-order", nargs="+", default=["sample"], choices=["sample", "tile"])
    parser.add_argument("--hw-extra", default="{}", help="JSON object merged into every hardware configuration")
    parser.add_argument("--master-spp", type=int, default=1024)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", required=True)
    args = parser.parse_args(argv)
    args.size = args.size or [256]
    if any(s < 8 for s in args.size) or any(s < 1 for s in args.spp + args.accum_spp) or args.jobs < 1:
        parser.error("--size must be at least 8, every spp and --jobs at least 1")
    for sub in ("reports", "images", "hw"):
        os.makedirs(os.path.join(args.out, sub), exist_ok=True)
    if any(c < 0 for c in args.cache):
        parser.error("--cache sizes must be at least 0")
    try:
        extra = json.loads(args.hw_extra)
    except json.JSONDecodeError as error:
        parser.error(f"--hw-extra: not JSON: {error}")
    if not isinstance(extra, dict):
        parser.error(f"--hw-extra: {args.hw_extra} is not a JSON object")
    HW_EXTRA.update(extra)
    configs = [(dram, sram, order, cache, fo) for dram in args.dram for sram in args.sram for order in args.order
               for cache in args.cache for fo in args.fragment_order]
    for config in configs:
        for lean in (False, True):
            with open(os.path.join(args.out, "hw", f"{config_name(*config)}{'-lean' if lean else ''}.json"), "w") as f:
                json.dump(hardware(*config, lean=lean), f)
    start = time.time()
    jobs = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for size in args.size:
            master = make_master(args, size, args.out)
            for config in configs:
                for method in [*args.methods, *BASELINES]:
                    for spp in (args.accum_spp if method in BASELINES else args.spp):
                        jobs.append(pool.submit(run_one, args, size, master, method, spp, config, args.out))
        rows = [j.result() for j in jobs]
    # The memory changes timing only: a method's image, so its error, is the same on every memory.
    for r in rows:
        same = [o for o in rows if (o["size"], o["method"], o["spp"]) == (r["size"], r["method"], r["spp"])]
        if any(o["rmse"] != r["rmse"] for o in same):
            raise RuntimeError(f"{r['method']} at {r['spp']} spp: the RMSE differs between memories")
    lines, summary = tables(rows, args)
    target = [s for s in summary if s["sram"] == TARGET_SRAM]
    lines.append("\nTarget (issue 14): at 256 KiB of SRAM and equal RMSE, DRAM bytes and energy at most 0.5x the "
                 "accumulation buffer's:")
    for s in target:
        text = []
        for name, vs in (("accum", s["vs_accum"]), ("lean accum", s["vs_lean_accum"])):
            ok = all(vs[f] is not None and vs[f] <= 0.5 for f in ("dram_bytes", "energy_pj"))
            text.append(f"against {name}: bytes {ratio_text(vs['dram_bytes'])}, energy {ratio_text(vs['energy_pj'])} "
                        f"({'met' if ok else 'not met'})")
        hw = f"{s['order']} order" + (f", cache {s['cache'] // 1024} KiB" if s["cache"] else "") + (
            f", {s['fragment_order']} fragments" if s["fragment_order"] != "sample" else "")
        lines.append(f"- {s['size']}x{s['size']} {s['dram']} {hw}, {s['method']} {s['spp']} spp: " + "; ".join(text))
    lines.append(f"\n{len(rows)} runs in {time.time() - start:.0f} s")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(args.out, "runs.json"), "w") as f:
        json.dump({"rows": rows, "summary": summary}, f, indent=1)
    with open(os.path.join(args.out, "study.md"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main(sys.argv[1:])
