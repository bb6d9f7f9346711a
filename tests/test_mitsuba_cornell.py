"""The built-in Cornell box against an independent renderer: Mitsuba 3 (PyPI `mitsuba`,
variant scalar_rgb, integrator `direct`, box pixel filter) with the camera, resolution and
scene of `mitsuba.cornell_box()`, which raster/cornell_box.cpp transcribes.

hab's master (per-pixel streams: ray-cast passes) and its accumulation buffer (shared stream:
raster passes with shadow maps) must both agree with Mitsuba's image to the RMSE bounds in
docs/results.md. Both sides are Monte Carlo estimates (Mitsuba's independent sampler is the
noisier: two of its 512-spp images differ by RMSE 0.030, dominated by the light's edge
pixels), so the RMSE bounds are the measured values plus margin, and the means over the image
and per channel, where the noise averages out, are held to 0.5% and 1%.
"""
import os
import subprocess
from pathlib import Path

import mitsuba as mi  # tools/requirements.txt installs it; a missing mitsuba fails, never skips
import numpy as np
import OpenEXR
import pytest

HAB = os.environ.get("HAB_EXE")
SIZE = 32
SPP = 512


def hab(*args, cwd):
    assert HAB, "set HAB_EXE to the hab binary (ctest does)"
    result = subprocess.run([HAB, *args], cwd=cwd, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, f"hab {' '.join(args)}: {result.stderr}"
    return result.stdout


def read_rgb(path: Path):
    with OpenEXR.File(str(path), separate_channels=True) as exr:
        channels = exr.channels()
        return np.stack([channels[name].pixels for name in "RGB"], axis=-1).astype(np.float64)


def mitsuba_cornell(size, spp, seed):
    mi.set_variant("scalar_rgb")
    scene = mi.cornell_box()
    scene["integrator"] = {"type": "direct"}
    scene["sensor"]["film"]["width"] = size
    scene["sensor"]["film"]["height"] = size
    scene["sensor"]["film"]["rfilter"] = {"type": "box"}
    scene["sensor"]["sampler"] = {"type": "independent", "sample_count": spp}
    return np.array(mi.render(mi.load_dict(scene), seed=seed), dtype=np.float64)[..., :3]


@pytest.fixture(scope="module")
def reference():
    return mitsuba_cornell(SIZE, SPP, seed=1)


def rmse(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)))


def test_hab_master_agrees_with_mitsuba(tmp_path, reference):
    hab("master", "--scene", "cornell", "--width", str(SIZE), "--height", str(SIZE), "--spp", str(SPP),
        "--out", "master.exr", cwd=tmp_path)
    image = read_rgb(tmp_path / "master.exr")
    assert image.shape == reference.shape
    assert rmse(image, reference) < 0.02  # measured 0.0110 and 0.0123 (hab seeds 1000003, 5)
    # The bound discriminates: the same image mirrored left-right (red and green walls
    # swapped, same mean) is far outside it.
    assert rmse(image[:, ::-1], reference) > 0.03
    assert abs(image.mean() - reference.mean()) < 0.005 * reference.mean()
    for c in range(3):  # the red and green walls are where Mitsuba puts them
        assert abs(image[..., c].mean() - reference[..., c].mean()) < 0.01 * reference[..., c].mean()


def test_hab_accumulation_buffer_agrees_with_mitsuba(tmp_path, reference):
    # Raster passes with a shadow cube per light sample: the shadow map's texel size and bias
    # add a small bias at shadow boundaries on top of the noise.
    hab("render", "--scene", "cornell", "--method", "accum", "--width", str(SIZE), "--height", str(SIZE),
        "--spp", str(SPP), "--out", "accum.exr", cwd=tmp_path)
    image = read_rgb(tmp_path / "accum.exr")
    assert rmse(image, reference) < 0.02  # measured 0.0135 and 0.0132 (hab seeds 1, 5)
    assert abs(image.mean() - reference.mean()) < 0.005 * reference.mean()
