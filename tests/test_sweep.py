"""hab sweep: the grid, reproducible rows, shards and merge, resuming, bad sweep files, plots."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

HAB = os.environ["HAB_EXE"]
PLOT = Path(__file__).resolve().parent.parent / "tools" / "plot_sweep.py"

SWEEP = {
    "scene": "softshadow",
    "width": 24,
    "height": 20,
    "method": ["hierarchical", "accum", "adaptive"],
    "spp": [2, 4],
    "seed": [1, 2],
    "alpha": [0.3, 0.7],
    "master": {"spp": 64},
}
# hierarchical: 2 alphas x 2 spp x 2 seeds; accum and adaptive: 2 spp x 2 seeds each
RUNS = 2 * 2 * 2 + 2 * (2 * 2)


def hab(*args, cwd):
    return subprocess.run([HAB, *args], cwd=cwd, capture_output=True, text=True)


def write_sweep(tmp_path, doc=SWEEP, name="sweep.json"):
    path = tmp_path / name
    path.write_text(json.dumps(doc))
    return path


def rows_of(path):
    return json.loads(Path(path).read_text())["rows"]


def without_time(rows):
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


def test_a_sweep_writes_one_row_per_run_and_each_command_reproduces_its_row(tmp_path):
    write_sweep(tmp_path)
    run = hab("sweep", "sweep.json", "--out", "results.json", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    rows = rows_of(tmp_path / "results.json")
    assert len(rows) == RUNS
    assert [r["index"] for r in rows] == list(range(RUNS))
    assert {r["method"] for r in rows} == {"hierarchical", "accum", "adaptive"}
    assert all("alpha" in r for r in rows if r["method"] == "hierarchical")
    assert not any("alpha" in r for r in rows if r["method"] != "hierarchical")
    for r in rows:
        assert 0 < r["rmse"] < 1
        assert 0 < r["master_rmse_estimate"] < r["rmse"]
    csv = (tmp_path / "results.csv").read_text().splitlines()
    assert len(csv) == RUNS + 1
    assert csv[0].split(",")[:2] == ["index", "scene"]
    for r in (rows[0], rows[-1]):
        again = subprocess.run(r["command"], shell=True, cwd=tmp_path, capture_output=True, text=True)
        assert again.returncode == 0, again.stderr
        assert f"RMSE vs MASTER: {r['rmse']!r}" in again.stdout or f"RMSE vs MASTER: {r['rmse']}" in again.stdout
    assert not (tmp_path / "results.json.progress.jsonl").exists()


def test_shards_merge_into_the_unsharded_results(tmp_path):
    write_sweep(tmp_path)
    assert hab("sweep", "sweep.json", "--out", "all.json", cwd=tmp_path).returncode == 0
    for i in range(3):
        assert hab("sweep", "sweep.json", "--shard", f"{i}/3", "--out", f"s{i}.json", cwd=tmp_path).returncode == 0
    partial = hab("sweep", "--merge", "s0.json", "s2.json", "--out", "m.json", cwd=tmp_path)
    assert partial.returncode == 1
    assert "missing" in partial.stderr
    assert not (tmp_path / "m.json").exists()
    merged = hab("sweep", "--merge", "s0.json", "s1.json", "s2.json", "--out", "m.json", cwd=tmp_path)
    assert merged.returncode == 0, merged.stderr
    assert without_time(rows_of(tmp_path / "m.json")) == without_time(rows_of(tmp_path / "all.json"))
    twice = hab("sweep", "--merge", "s0.json", "s0.json", "s1.json", "s2.json", "--out", "m2.json", cwd=tmp_path)
    assert twice.returncode == 1 and "twice" in twice.stderr


def test_gnu_parallel_shards_merge_into_the_unsharded_results(tmp_path):
    # The GNU parallel line of docs/formats.md ("Sharding a sweep"), run here.
    write_sweep(tmp_path)
    assert hab("sweep", "sweep.json", "--out", "all.json", cwd=tmp_path).returncode == 0  # also makes the master
    line = (f"parallel -j 2 {HAB} sweep sweep.json --shard {{}}/3 --out shard-{{}}.json ::: 0 1 2 && "
            f"{HAB} sweep --merge shard-0.json shard-1.json shard-2.json --out results.json")
    run = subprocess.run(line, shell=True, cwd=tmp_path, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert without_time(rows_of(tmp_path / "results.json")) == without_time(rows_of(tmp_path / "all.json"))
    assert len(rows_of(tmp_path / "results.json")) == RUNS


def test_an_interrupted_sweep_resumes_from_the_runs_it_finished(tmp_path):
    doc = dict(SWEEP, spp=[2, 4, 8, 16, 32], seed=list(range(1, 9)))  # 160 runs
    write_sweep(tmp_path, doc)
    assert hab("sweep", "sweep.json", "--out", "ref.json", cwd=tmp_path).returncode == 0  # also caches the master
    temp = tmp_path / "temp"  # the sweeps' scratch directories go here
    temp.mkdir()
    env = dict(os.environ, TMPDIR=str(temp))
    alive = temp / f"hab-sweep-{os.getpid()}"  # a running process's: never removed
    alive.mkdir()
    proc = subprocess.Popen([HAB, "sweep", "sweep.json", "--out", "r.json"], cwd=tmp_path, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    progress = tmp_path / "r.json.progress.jsonl"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if progress.exists() and progress.read_text().count("\n") >= 3:
            break
        time.sleep(0.005)
    os.killpg(proc.pid, signal.SIGINT)  # as Ctrl-C does: the sweep and its running child
    proc.wait()
    assert proc.returncode == -signal.SIGINT, "the sweep finished before it could be interrupted"
    assert not (tmp_path / "r.json").exists()
    finished = [json.loads(line) for line in progress.read_text().splitlines() if line.strip()]
    # A line cut short by an interruption is skipped on resume, not misread.
    with progress.open("a") as f:
        f.write('{"index": 3, "rmse": 0.1')
    left = temp / f"hab-sweep-{proc.pid}"
    assert left.is_dir()  # a signal gives the sweep no time to remove its scratch directory
    resumed = subprocess.run([HAB, "sweep", "sweep.json", "--out", "r.json"], cwd=tmp_path, env=env,
                             capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert not left.exists()  # the next sweep removed it (its process is gone)
    assert alive.is_dir()
    assert sorted(p.name for p in temp.iterdir()) == [alive.name]  # and its own, at its end
    assert f"{len(finished)} from an earlier interrupted sweep" in resumed.stdout
    assert without_time(rows_of(tmp_path / "r.json")) == without_time(rows_of(tmp_path / "ref.json"))
    assert not progress.exists()


def test_a_progress_file_of_another_sweep_is_refused(tmp_path):
    write_sweep(tmp_path)
    (tmp_path / "r.json.progress.jsonl").write_text('{"index": 0, "sweep": "0000000000000000"}\n')
    run = hab("sweep", "sweep.json", "--out", "r.json", cwd=tmp_path)
    assert run.returncode == 1
    assert "another sweep" in run.stderr


def test_a_progress_file_of_another_hab_binary_is_refused(tmp_path):
    # The same sweep, but rows written by another build: resuming would mix two binaries' rows.
    write_sweep(tmp_path)
    assert hab("sweep", "sweep.json", "--out", "first.json", cwd=tmp_path).returncode == 0
    sweep_hash = json.loads((tmp_path / "first.json").read_text())["sweep"]
    (tmp_path / "r.json.progress.jsonl").write_text(
        json.dumps({"index": 0, "sweep": sweep_hash, "hab_binary": "0000000000000000"}) + "\n")
    run = hab("sweep", "sweep.json", "--out", "r.json", cwd=tmp_path)
    assert run.returncode == 1
    assert "another hab binary (0000000000000000" in run.stderr
    assert not (tmp_path / "r.json").exists()


@pytest.mark.parametrize("doc, words", [
    ({"method": "accum", "spp": [2], "colour": 3}, ["colour", "unknown key"]),
    ({"method": [], "spp": [2]}, ["method", "empty list"]),
    ({"spp": [2]}, ["method", "missing"]),
    ({"method": "accum", "spp": [2], "master": {"spp": 63}}, ["master.spp", "even"]),
    ({"method": "accum", "spp": [{"a": 1}]}, ["spp", "values must be"]),
    ({"method": "hierarchical", "spp": 2, "propagate-localization": "yes"}, ["propagate-localization"]),
])
def test_bad_sweep_files_name_the_file_and_the_key(tmp_path, doc, words):
    write_sweep(tmp_path, doc, "bad.json")
    run = hab("sweep", "bad.json", "--out", "r.json", cwd=tmp_path)
    assert run.returncode == 2
    assert "bad.json" in run.stderr
    for w in words:
        assert w in run.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.json"]


def test_a_sweep_file_that_is_not_json_is_refused(tmp_path):
    (tmp_path / "bad.json").write_text("{ not json")
    run = hab("sweep", "bad.json", "--out", "r.json", cwd=tmp_path)
    assert run.returncode == 2
    assert "bad.json" in run.stderr and "not valid JSON" in run.stderr


def test_a_run_its_command_would_refuse_stops_the_sweep_before_it_starts(tmp_path):
    write_sweep(tmp_path, {"scene": "softshadow", "method": "accum", "spp": [2.5], "width": 8, "height": 8,
                           "master": {"spp": 8}})
    run = hab("sweep", "sweep.json", "--out", "r.json", cwd=tmp_path)
    assert run.returncode == 2, run.stderr
    assert "sweep file 'sweep.json': run 0 (scene=softshadow, width=8, height=8, method=accum, spp=2.5)" \
        in run.stderr
    assert "--spp: method accum takes a whole number" in run.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.json"]


def test_one_bad_run_in_the_middle_of_the_grid_renders_nothing(tmp_path):
    # The master (the scene's default size, many samples) would take minutes: the bad run
    # (hierarchical, alpha -1: runs 4 and 5 of 8) must be found before it is rendered.
    write_sweep(tmp_path, {"scene": "softshadow", "method": ["accum", "hierarchical"], "alpha": [0.3, -1, 0.7],
                           "spp": [2, 4], "master": {"spp": 100000}})
    start = time.monotonic()
    run = hab("sweep", "sweep.json", "--out", "r.json", "--cache", "masters", "--keep-images", "images", cwd=tmp_path)
    elapsed = time.monotonic() - start
    assert run.returncode == 2, run.stderr
    assert "sweep file 'sweep.json': run 4 (scene=softshadow, method=hierarchical, alpha=-1, spp=2): --alpha: must be" \
        in run.stderr
    assert run.stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.json"]  # no cache, images, results or progress
    assert elapsed < 30, f"the sweep took {elapsed:.1f} s to refuse its grid"
    # every shard checks the whole grid: the sweep its rows belong to is refused
    shard = hab("sweep", "sweep.json", "--out", "r.json", "--shard", "1/2", cwd=tmp_path)
    assert shard.returncode == 2 and "run 4 (" in shard.stderr, shard.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.json"]


@pytest.mark.parametrize("doc, words", [
    ({"method": "controller", "schedule": ["sample-major", "sideways"], "spp": 2}, ["run 1", "--schedule"]),
    ({"method": "controller", "hw": "missing-hw.json", "spp": 2}, ["run 0", "--hw", "missing-hw.json"]),
    ({"method": "accum", "width": ["wide"], "spp": 2}, ["run 0", "width=wide", "--width"]),
    ({"method": "hierarchical", "levels": [2, 99], "spp": 2}, ["run 1", "--levels"]),
    ({"method": "accum", "sampler": "sobol", "spp": 2, "master": {"sampler": "bogus"}},
     ["the master of run 0 (scene softshadow, 8x8", "--sampler", "bogus"]),
    ({"method": "accum", "splitting": [1, 4], "spp": 2}, ["run 1", "--splitting", "analytic"]),
])
def test_every_run_and_master_is_checked_as_its_command_checks_it(tmp_path, doc, words):
    write_sweep(tmp_path, {"scene": "softshadow", "width": 8, "height": 8, **doc})
    run = hab("sweep", "sweep.json", "--out", "r.json", cwd=tmp_path)
    assert run.returncode in (1, 2), run.stderr
    assert run.returncode == (1 if "--hw" in words else 2), run.stderr  # a missing file is not a usage error
    assert "hab sweep: error: sweep file 'sweep.json'" in run.stderr
    for w in words:
        assert w in run.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.json"]


def test_masters_are_cached_with_their_error_estimate(tmp_path):
    write_sweep(tmp_path)
    assert hab("sweep", "sweep.json", "--out", "a.json", cwd=tmp_path).returncode == 0
    masters = list((tmp_path / "hab-masters").iterdir())
    assert len(masters) == 1 and "24x20" in masters[0].name and "64spp" in masters[0].name
    stamp = masters[0].stat().st_mtime_ns
    assert hab("sweep", "sweep.json", "--out", "b.json", cwd=tmp_path).returncode == 0
    assert masters[0].stat().st_mtime_ns == stamp
    import OpenEXR
    with OpenEXR.File(str(masters[0])) as f:
        estimate = float(f.header()["hab.error_estimate"])
    assert 0 < estimate < 0.1
    assert all(r["master_rmse_estimate"] == estimate for r in rows_of(tmp_path / "b.json"))


def test_plots_and_the_work_saved_table(tmp_path):
    write_sweep(tmp_path)
    assert hab("sweep", "sweep.json", "--out", "r.json", cwd=tmp_path).returncode == 0
    plot = subprocess.run([sys.executable, str(PLOT), "r.json", "--out-dir", "plots"], cwd=tmp_path,
                          capture_output=True, text=True)
    assert plot.returncode == 0, plot.stderr
    for name in ("rmse_vs_spp.png", "rmse_vs_time.png", "localization.png"):
        data = (tmp_path / "plots" / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10000
    assert plot.stdout.startswith("| hierarchical series |")
    bad = subprocess.run([sys.executable, str(PLOT), "sweep.json"], cwd=tmp_path, capture_output=True, text=True)
    assert bad.returncode == 2 and "sweep.json" in bad.stderr


CONTROLLER_SWEEP = {
    "scene": "softshadow",
    "width": 24,
    "height": 20,
    "method": ["controller", "hierarchical"],
    "precision": "fp32",
    "schedule": ["sample-major", "level-major"],
    "spp": [2, 8],
    "seed": [1, 2],
    "master": {"spp": 64},
}


def test_controller_rows_run_hab_sim_and_record_cycles_passes_and_submissions(tmp_path):
    write_sweep(tmp_path, CONTROLLER_SWEEP)
    run = hab("sweep", "sweep.json", "--out", "r.json", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    rows = rows_of(tmp_path / "r.json")
    controller = [r for r in rows if r["method"] == "controller"]
    golden = {(r["spp"], r["seed"]): r for r in rows if r["method"] == "hierarchical"}
    assert len(controller) == 2 * 2 * 2 and len(golden) == 2 * 2
    for r in controller:
        assert "precision" not in r and "schedule" in r  # each method gets only its own options
        assert r["command"].split()[1] == "sim" and "--report" in r["command"] and "--master" in r["command"]
        assert r["word_format"] == "fp32"
        assert r["cycles"] >= r["cycles_reconstruction"] > 0
        assert r["passes"] >= 1 and r["geometry_submissions"] >= r["passes"] and r["memory_bytes"] > 0
        # the controller is bit-identical to the golden model's fp32 path: the same image
        g = golden[(r["spp"], r["seed"])]
        assert r["rmse"] == g["rmse"] and r["spp_shaded"] == g["spp_shaded"]
        assert abs(sum(v for k, v in r.items() if k.startswith("share_")) - 1) < 1e-12
        assert r["share_FAILSAFE"] == g["share_FAILSAFE"]
    for schedule in ("sample-major", "level-major"):
        by_spp = {r["spp"]: r for r in controller if r["schedule"] == schedule and r["seed"] == 1}
        assert by_spp[8]["cycles"] > by_spp[2]["cycles"]
    # sample-major needs the fewest geometry submissions (docs/controller.md)
    for spp in (2, 8):
        sm = next(r for r in controller if r["schedule"] == "sample-major" and r["spp"] == spp and r["seed"] == 1)
        lm = next(r for r in controller if r["schedule"] == "level-major" and r["spp"] == spp and r["seed"] == 1)
        assert sm["geometry_submissions"] < lm["geometry_submissions"]
    # the row's command reproduces the image and the statistics
    r = controller[-1]
    again = subprocess.run(r["command"], shell=True, cwd=tmp_path, capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    stats = json.loads((tmp_path / f"run-{r['index']}.report.json").read_text())["stats"]
    assert stats["cycles.total"] == r["cycles"] and stats["renderer.passes"] == r["passes"]
    plot = subprocess.run([sys.executable, str(PLOT), "r.json", "--out-dir", "plots"], cwd=tmp_path,
                          capture_output=True, text=True)
    assert plot.returncode == 0, plot.stderr
    assert (tmp_path / "plots" / "rmse_vs_cycles.png").read_bytes()[:4] == b"\x89PNG"


def test_a_controller_rows_hardware_file_changes_its_cycles_not_its_image(tmp_path):
    (tmp_path / "slow.json").write_text(json.dumps({"memory": {"latency_cycles": 400}}))
    write_sweep(tmp_path, {"scene": "softshadow", "width": 24, "height": 20, "method": "controller",
                           "hw": ["slow.json", "hw/default.json"], "spp": 4, "master": {"spp": 64}})
    (tmp_path / "hw").mkdir()
    (tmp_path / "hw" / "default.json").write_text("{}")
    run = hab("sweep", "sweep.json", "--out", "r.json", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    slow, default = rows_of(tmp_path / "r.json")
    assert slow["hw"] == "slow.json" and "--hw slow.json" in slow["command"]
    assert slow["cycles"] > default["cycles"]
    assert slow["rmse"] == default["rmse"]


def test_a_sweep_without_controller_rows_draws_no_cycles_plot(tmp_path):
    write_sweep(tmp_path, dict(SWEEP, method="accum", spp=[2, 4], seed=[1]))
    assert hab("sweep", "sweep.json", "--out", "r.json", cwd=tmp_path).returncode == 0
    rows = rows_of(tmp_path / "r.json")
    assert not any("cycles" in r for r in rows)
    plot = subprocess.run([sys.executable, str(PLOT), "r.json", "--out-dir", "plots"], cwd=tmp_path,
                          capture_output=True, text=True)
    assert plot.returncode == 0, plot.stderr
    assert not (tmp_path / "plots" / "rmse_vs_cycles.png").exists()


def test_the_work_saved_table_compares_only_series_of_the_same_sampler(tmp_path):
    write_sweep(tmp_path, dict(SWEEP, sampler=["random", "sobol"], method=["hierarchical", "accum"], alpha=0.3,
                               spp=[2, 4, 8, 16]))
    assert hab("sweep", "sweep.json", "--out", "r.json", cwd=tmp_path).returncode == 0
    plot = subprocess.run([sys.executable, str(PLOT), "r.json", "--out-dir", "plots"], cwd=tmp_path,
                          capture_output=True, text=True)
    assert plot.returncode == 0, plot.stderr
    work, _, samplers = plot.stdout.partition("\n\n")
    for line in work.splitlines()[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert ("sampler=random" in cells[0]) == ("sampler=random" in cells[3]), line
    assert samplers.startswith("| series | sampler |")
    assert "| sobol |" in samplers and "| random |" not in samplers


def test_geometry_and_demodulation_keys_give_every_error_measure_and_a_table_per_measure(tmp_path):
    doc = {"scene": "softshadow", "width": 24, "height": 20, "method": ["accum", "hierarchical"],
           "demodulate": [False, True], "geometry-criterion": [False, True], "nfail": "2x",
           "spp": [2, 4], "seed": 1, "master": {"spp": 32}}
    sweep = write_sweep(tmp_path, doc)
    run = hab("sweep", str(sweep), "--out", "r.json", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    rows = rows_of(tmp_path / "r.json")
    # accum: demodulated or not; hierarchical: the four combinations of the switches
    assert len(rows) == (2 + 4) * 2
    for r in rows:
        for measure in ("rmse", "display_rmse", "relmse", "flip", "rmse_without_emitters"):
            assert isinstance(r[measure], float) and r[measure] > 0, (measure, r)
        demodulated = r.get("demodulate") is True
        geometric = r.get("geometry-criterion") is True
        assert ("--demodulate" in r["command"]) == demodulated
        assert ("--geometry-criterion" in r["command"]) == geometric
        assert (r["primary_spp"] > 0) == (demodulated or geometric)
        if r["method"] == "hierarchical":
            assert (r["localized_geometry"] > 0) == geometric
    plot = subprocess.run([sys.executable, str(PLOT), "r.json", "--out-dir", "plots", "--measure", "flip",
                           "--all-measures"], cwd=tmp_path, capture_output=True, text=True)
    assert plot.returncode == 0, plot.stderr
    assert (tmp_path / "plots" / "flip_vs_spp.png").exists()
    for measure in ("rmse", "display_rmse", "relmse", "flip", "rmse_without_emitters"):
        assert f"**{measure}**" in plot.stdout
    assert "| hierarchical series | its spp | its flip |" in plot.stdout


def test_a_mitsuba_master_is_only_for_the_cornell_box(tmp_path):
    doc = {"scene": "softshadow", "width": 16, "height": 16, "method": "accum", "spp": 2,
           "master": {"renderer": "mitsuba", "spp": 16}}
    run = hab("sweep", str(write_sweep(tmp_path, doc)), "--out", "r.json", cwd=tmp_path)
    assert run.returncode == 2
    assert "master.renderer mitsuba renders the built-in Cornell box only" in run.stderr
    assert not (tmp_path / "r.json").exists()
    doc["master"]["renderer"] = "blender"
    run = hab("sweep", str(write_sweep(tmp_path, doc)), "--out", "r.json", cwd=tmp_path)
    assert run.returncode == 2 and "master.renderer" in run.stderr


def test_a_mitsuba_master_of_the_cornell_box(tmp_path):
    doc = {"scene": "cornell", "width": 16, "height": 16, "method": "accum", "spp": [2, 8],
           "master": {"renderer": "mitsuba", "spp": 64, "seed": 3}}
    run = hab("sweep", str(write_sweep(tmp_path, doc)), "--out", "r.json", "--cache", "m", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    masters = sorted((tmp_path / "m").iterdir())
    assert [p.name for p in masters] == ["master-mitsuba-cornell-16x16-seed3-64spp.exr"]
    rows = rows_of(tmp_path / "r.json")
    assert rows[0]["rmse"] > rows[1]["rmse"] > 0  # 8 spp nearer Mitsuba's image than 2
    assert 0 < rows[0]["master_rmse_estimate"] < rows[1]["rmse"]
