"""The error measures of ALGORITHM.md §11 in `hab render --master` and its --report JSON, checked
against the same measures computed here from the EXR files with numpy, and FLIP against the
reference implementation (flip-evaluator) called directly on the display images."""
import json
import os
import subprocess

import flip_evaluator
import numpy as np
import OpenEXR
import pytest

HAB = os.environ["HAB_EXE"]


def hab(args, cwd):
    run = subprocess.run([HAB, *args], cwd=cwd, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, f"hab {' '.join(args)}: exit {run.returncode}\n{run.stderr}"
    return run


def read_rgb(path):
    with OpenEXR.File(str(path)) as f:
        channels = f.channels()
        if "RGB" in channels:
            return np.asarray(channels["RGB"].pixels, dtype=np.float64)
        return np.stack([np.asarray(channels[c].pixels, dtype=np.float64) for c in "RGB"], axis=-1)


def srgb(v):
    v = np.clip(np.nan_to_num(v, nan=0.0), 0.0, 1.0)
    return np.where(v <= 0.0031308, 12.92 * v, 1.055 * np.power(v, 1 / 2.4) - 0.055)


@pytest.mark.parametrize("extra", [["--paper"], ["--geometry-criterion", "--demodulate", "--nfail", "4x"],
                                   ["--paper", "--demodulate", "--primary-spp", "2x"]])
def test_render_report_holds_every_measure_as_computed_from_the_images(tmp_path, extra):
    size = ["--scene", "softshadow", "--width", "48", "--height", "40"]
    hab(["master", *size, "--spp", "256", "--out", "m.exr"], tmp_path)
    run = hab(["render", *size, "--spp", "4", *extra, "--master", "m.exr", "--out", "r.exr", "--report", "r.json"],
              tmp_path)
    report = json.loads((tmp_path / "r.json").read_text())
    errors = report["errors"]
    image, master = read_rgb(tmp_path / "r.exr"), read_rgb(tmp_path / "m.exr")
    d = image - master
    assert errors["rmse"] == pytest.approx(np.sqrt(np.mean(d * d)), rel=1e-9)
    dd = srgb(image) - srgb(master)
    assert errors["display_rmse"] == pytest.approx(np.sqrt(np.mean(dd * dd)), rel=1e-6)
    assert errors["relmse"] == pytest.approx(np.mean(d * d / (master * master + 0.01)), rel=1e-6)
    _, flip, _ = flip_evaluator.evaluate(srgb(master).astype(np.float32), srgb(image).astype(np.float32), "LDR",
                                         inputsRGB=True, applyMagma=False)
    assert errors["flip"] == pytest.approx(flip, rel=1e-5)
    assert errors["emitter_pixels"] == 0  # nothing emits in view of the analytic scenes
    assert errors["rmse_without_emitters"] == errors["rmse"]
    # The text report prints the same figures.
    assert f"FLIP vs MASTER: " in run.stdout and "display RMSE vs MASTER: " in run.stdout
    assert report["light_samples"] == report["details"]["light_samples"]
    assert report["spp_shaded"] == pytest.approx(report["light_samples"] / (48 * 40))
    if "--primary-spp" in extra:  # 2x of 4 spp: N_g = 8
        assert report["parameters"]["primary_spp"] == 8 and report["primary_samples"] == 8 * 49 * 49
        assert report["details"]["reasons"]["geometry"] == 0
    elif extra != ["--paper"]:
        assert report["parameters"]["geometry_criterion"] and report["parameters"]["demodulate"]
        assert report["parameters"]["n_fail"] == 16  # 4x of 4 spp
        assert report["primary_samples"] == 16 * 49 * 49  # N_g = 16 (surface predictor) over 49x49 padded
        assert report["details"]["reasons"]["geometry"] > 0
        assert report["attributes"]["geometry_criterion"] == "on" and report["attributes"]["primary_spp"] == "16"
    else:
        assert report["primary_samples"] == 0 and "geometry_criterion" not in report["attributes"]


def test_flip_unavailable_is_said_not_hidden(tmp_path):
    size = ["--scene", "softshadow", "--width", "16", "--height", "16"]
    hab(["master", *size, "--spp", "16", "--out", "m.exr"], tmp_path)
    env = dict(os.environ, HAB_PYTHON=str(tmp_path / "no-python"))
    run = subprocess.run([HAB, "render", *size, "--spp", "2", "--master", "m.exr", "--out", "r.exr", "--report",
                          "r.json"], cwd=tmp_path, capture_output=True, text=True, env=env, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "FLIP vs MASTER: unavailable (no Python at" in run.stdout
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["errors"]["flip"] is None and "no Python" in report["errors"]["flip_problem"]


def test_cornell_emitter_pixels_are_left_out_of_the_last_measure(tmp_path):
    size = ["--scene", "cornell", "--width", "32", "--height", "32"]
    hab(["master", *size, "--spp", "64", "--out", "m.exr"], tmp_path)
    hab(["render", *size, "--method", "accum", "--spp", "2", "--master", "m.exr", "--out", "r.exr", "--report",
         "r.json"], tmp_path)
    errors = json.loads((tmp_path / "r.json").read_text())["errors"]
    assert 0 < errors["emitter_pixels"] < 32 * 32 // 10  # the light, seen from below
    assert errors["rmse_without_emitters"] != errors["rmse"]
