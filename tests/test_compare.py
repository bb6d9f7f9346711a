"""hab compare: its figures are those of separate `hab render` runs, the sheet is a PNG of the
size it states, and bad input is a clear error with nothing left behind."""
import json
import os
import subprocess
from pathlib import Path

import pytest

HAB = os.environ["HAB_EXE"]
SIZE = ["--scene", "softshadow", "--width", "32", "--height", "24"]


def hab(*args, cwd):
    return subprocess.run([HAB, *args], cwd=cwd, capture_output=True, text=True)


@pytest.fixture(scope="module")
def master(tmp_path_factory):
    folder = tmp_path_factory.mktemp("compare-master")
    run = hab("master", *SIZE, "--spp", "64", "--out", "m.exr", cwd=folder)
    assert run.returncode == 0, run.stderr
    return folder / "m.exr"


def test_figures_equal_separate_renders_and_the_sheet_is_the_stated_png(tmp_path, master):
    run = hab("compare", *SIZE, "--spp", "4", "--master", str(master), "--methods", "hierarchical,accum,adaptive",
              "--sheet", "sheet.png", "--report", "r.json", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    report = json.loads((tmp_path / "r.json").read_text())
    labels = [row["label"] for row in report["rows"]]
    assert labels == ["hierarchical", "accum (same light spp)", "accum (same wall time)", "adaptive (same light spp)"]
    for row in report["rows"]:
        assert row["label"] in run.stdout
        single = hab("render", *SIZE, "--method", row["method"], "--spp", repr(row["spp_requested"]), "--master",
                     str(master), "--out", "one.exr", "--report", "one.json", cwd=tmp_path)
        assert single.returncode == 0, single.stderr
        one = json.loads((tmp_path / "one.json").read_text())
        assert one["spp_shaded"] == row["spp_shaded"]
        assert one["primary_spp"] == row["primary_spp"]
        assert one["errors"] == row["errors"]
    # The others ran at the hierarchy's light spp, rounded.
    hierarchy = report["rows"][0]
    assert report["rows"][1]["spp_requested"] == round(hierarchy["spp_shaded"])
    # The work saved comes from the accum ladder, interpolated between its runs.
    ladder = report["accum_ladder"]
    assert [r["spp_requested"] for r in ladder] == [2.0 ** k for k in range(len(ladder))]
    for measure, saved in report["work_saved"].items():
        if saved is not None:
            assert saved["saved"] == pytest.approx(saved["accum_spp"] / hierarchy["spp_shaded"])
            assert ladder[0]["spp_shaded"] <= saved["accum_spp"] <= ladder[-1]["spp_shaded"]
    assert "work saved at equal error" in run.stdout
    # The sheet: a PNG of the size the report and the output state.
    data = (tmp_path / "sheet.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert (width, height) == (report["sheet"]["width"], report["sheet"]["height"])
    assert f"wrote: sheet.png ({width}x{height})" in run.stdout
    assert width > 4 * 32 and height > 2 * 24
    # Without --keep the run images went with the scratch directory, and nothing else is left.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["one.exr", "one.json", "r.json", "sheet.png"]


def test_accum_gets_the_hierarchys_emitter_edge_samples_in_a_row_of_its_own(tmp_path):
    # The Cornell box's light is in view: the hierarchy's default emitter-edge samples (256) are
    # given to an accumulation-buffer row at the same light spp; softshadow (no emitter in view)
    # has no such row (the test above).
    cornell = ["--scene", "cornell", "--width", "40", "--height", "32"]
    made = hab("master", *cornell, "--spp", "16", "--out", "m.exr", cwd=tmp_path)
    assert made.returncode == 0, made.stderr
    run = hab("compare", *cornell, "--spp", "4", "--master", "m.exr", "--methods", "hierarchical,accum",
              "--report", "r.json", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    report = json.loads((tmp_path / "r.json").read_text())
    rows = {row["label"]: row for row in report["rows"]}
    assert list(rows) == ["hierarchical", "accum (same light spp)", "accum (same wall time)", "accum + emitter edges"]
    edges = rows["accum + emitter edges"]
    assert edges["spp_requested"] == rows["accum (same light spp)"]["spp_requested"]
    single = hab("render", *cornell, "--method", "accum", "--spp", repr(edges["spp_requested"]),
                 "--emitter-edge-samples", "256", "--master", "m.exr", "--out", "one.exr", "--report", "one.json",
                 cwd=tmp_path)
    assert single.returncode == 0, single.stderr
    one = json.loads((tmp_path / "one.json").read_text())
    assert one["errors"] == edges["errors"] and one["primary_spp"] == edges["primary_spp"] > 0
    assert "accum + emitter edges" in run.stdout


def test_keep_holds_each_runs_image_and_report(tmp_path, master):
    run = hab("compare", *SIZE, "--spp", "2", "--master", str(master), "--methods", "accum", "--keep", "runs",
              "--report", "r.json", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    report = json.loads((tmp_path / "r.json").read_text())
    assert [row["label"] for row in report["rows"]] == ["accum (same light spp)"]
    assert report["accum_ladder"] == [] and report["work_saved"] == {}
    assert Path(report["rows"][0]["image"]).is_file()
    assert any(p.suffix == ".json" for p in (tmp_path / "runs").iterdir())


def test_sim_adds_the_controllers_cycles_of_each_run(tmp_path, master):
    run = hab("compare", *SIZE, "--spp", "4", "--master", str(master), "--methods", "hierarchical,accum,independent",
              "--sim", "--report", "r.json", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    report = json.loads((tmp_path / "r.json").read_text())
    rows = {row["label"]: row for row in report["rows"]}
    assert "controller" not in rows["independent (same light spp)"]  # no controller model of it
    header = next(line for line in run.stdout.splitlines() if line.startswith("method"))
    assert "cycles" in header
    for label, sim_args in (("hierarchical", []),
                            ("accum (same light spp)", ["--levels", "0", "--no-geometry-criterion", "--no-demodulate"])):
        row = rows[label]
        single = hab("sim", *SIZE, "--spp", repr(row["spp_requested"]), *sim_args, "--master", str(master),
                     "--out", "s.exr", "--report", "s.json", cwd=tmp_path)
        assert single.returncode == 0, single.stderr
        one = json.loads((tmp_path / "s.json").read_text())
        assert row["controller"]["cycles"] == one["cycles"] > 0
        assert row["controller"]["errors"] == one["errors"]
        # The controller shades what the golden model does (the render row, fp64, differs by rounding only).
        assert row["controller"]["spp_shaded"] == row["spp_shaded"]
        assert row["controller"]["errors"]["rmse"] == pytest.approx(row["errors"]["rmse"], rel=1e-5)
        line = next(line for line in run.stdout.splitlines() if line.startswith(label))
        assert str(one["cycles"]) in line.split()


@pytest.mark.parametrize("args, message", [
    (["--methods", "hierarchical,nope"], "--methods: unknown method 'nope'"),
    (["--methods", "accum,accum"], "--methods: 'accum' named twice"),
    (["--width", "16"], "16x24"),
    (["--sheet", "missing-dir/sheet.png"], "--sheet"),
    (["--report", "missing-dir/r.json"], "--report"),
])
def test_bad_input_is_a_clear_error_with_nothing_written(tmp_path, master, args, message):
    run = hab("compare", *SIZE, "--spp", "4", "--master", str(master), "--sheet", "s.png", "--report", "r.json",
              *args, cwd=tmp_path)
    assert run.returncode != 0
    assert message in run.stderr
    assert run.stderr.startswith("hab compare: error: ")
    assert list(tmp_path.iterdir()) == []
