"""hab's EXR output read by a tool nobody here wrote: PyPI's OpenEXR module (3.x)."""
import os
import subprocess
from pathlib import Path

import numpy as np
import OpenEXR
import pytest

HAB = os.environ.get("HAB_EXE")


def hab(*args, cwd):
    assert HAB, "set HAB_EXE to the hab binary (ctest does)"
    result = subprocess.run([HAB, *args], cwd=cwd, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, f"hab {' '.join(args)}: {result.stderr}"
    return result.stdout


def read_rgb(path: Path):
    """Header and an (H, W, 3) float32 array, read channel by channel."""
    with OpenEXR.File(str(path), separate_channels=True) as exr:
        header = dict(exr.header())  # the file's own dict is emptied when it closes
        channels = exr.channels()
        assert sorted(channels) == ["B", "G", "R"]
        for name in "RGB":
            assert channels[name].pixels.dtype == np.float32, name
        rgb = np.stack([channels[name].pixels for name in "RGB"], axis=-1)
    return header, rgb


def test_render_is_a_float32_rgb_exr_with_hab_attributes(tmp_path):
    out = tmp_path / "render.exr"
    hab("render", "--width", "32", "--height", "16", "--spp", "4", "--seed", "3", "--out", str(out), cwd=tmp_path)

    header, rgb = read_rgb(out)
    assert rgb.shape == (16, 32, 3)
    assert np.all(np.isfinite(rgb))
    assert np.all(rgb >= 0.0)
    assert rgb.max() > 0.0
    assert header["compression"] == OpenEXR.ZIP_COMPRESSION
    assert header["type"] == OpenEXR.scanlineimage

    assert header["hab.scene"] == "cornell"  # the default scene
    assert header["hab.method"] == "hierarchical"
    assert header["hab.spp_requested"] == "4"
    assert 0.0 < float(header["hab.spp_shaded"])
    assert header["hab.sampler"] == "sobol"
    assert header["hab.seed"] == "3"
    assert header["hab.alpha"] == "0.3"
    assert header["hab.levels"] == "4"
    assert header["hab.nfail"] == "16"  # the default N_fail = 4N
    assert header["hab.geometry_criterion"] == "on" and header["hab.demodulate"] == "on"
    assert header["hab.thresholds"] == "0.4,0.3,0.6"
    assert header["hab.width"] == "32"
    assert header["hab.height"] == "16"
    assert header["hab.version"]


def test_accumulation_buffer_mean_is_close_to_the_master_mean(tmp_path):
    size = ["--scene", "softshadow", "--width", "48", "--height", "32"]
    hab("master", *size, "--spp", "64", "--out", "master.exr", cwd=tmp_path)
    hab("render", *size, "--method", "accum", "--spp", "2", "--out", "accum.exr", cwd=tmp_path)

    master_header, master = read_rgb(tmp_path / "master.exr")
    _, accum = read_rgb(tmp_path / "accum.exr")
    assert master_header["hab.method"] == "master"
    assert master.shape == accum.shape == (32, 48, 3)
    assert accum.mean() == pytest.approx(master.mean(), rel=0.10)
