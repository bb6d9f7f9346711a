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
import json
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


# Depth of field: the Cornell box through a thin lens (radius 0.15, focused at 3.0, in front of
# the boxes) against Mitsuba's `thinlens` sensor with the same radius and focus distance. hab
# renders it from scenes/cornell-dof.json (the Cornell box as a scene file) with the camera's
# lens replaced, so the two sides read the same numbers.
APERTURE = 0.15
FOCUS = 3.0


def mitsuba_cornell_thinlens(size, spp, seed):
    mi.set_variant("scalar_rgb")
    scene = mi.cornell_box()
    scene["integrator"] = {"type": "direct"}
    sensor = scene["sensor"]
    sensor["type"] = "thinlens"
    sensor["aperture_radius"] = APERTURE
    sensor["focus_distance"] = FOCUS
    sensor["film"]["width"] = size
    sensor["film"]["height"] = size
    sensor["film"]["rfilter"] = {"type": "box"}
    sensor["sampler"] = {"type": "independent", "sample_count": spp}
    return np.array(mi.render(mi.load_dict(scene), seed=seed), dtype=np.float64)[..., :3]


def thin_lens_scene(tmp_path):
    source = Path(__file__).resolve().parent.parent / "scenes" / "cornell-dof.json"
    scene = json.loads(source.read_text())
    scene["camera"]["aperture_radius"] = APERTURE
    scene["camera"]["focus_distance"] = FOCUS
    path = tmp_path / "cornell-lens.json"
    path.write_text(json.dumps(scene))
    return path


def test_hab_thin_lens_agrees_with_mitsuba(tmp_path, reference):
    lens_reference = mitsuba_cornell_thinlens(SIZE, SPP, seed=1)
    # How much the lens changes the image at this size: the bound below must be well inside it.
    assert rmse(lens_reference, reference) > 0.1  # measured 0.183
    scene = thin_lens_scene(tmp_path)
    hab("master", "--scene", str(scene), "--width", str(SIZE), "--height", str(SIZE), "--spp", str(SPP),
        "--out", "master.exr", cwd=tmp_path)
    hab("render", "--scene", str(scene), "--method", "accum", "--width", str(SIZE), "--height", str(SIZE),
        "--spp", str(SPP), "--out", "accum.exr", cwd=tmp_path)
    for name, bound in (("master.exr", 0.04), ("accum.exr", 0.06)):
        image = read_rgb(tmp_path / name)
        # measured: master 0.026, accum 0.041 (two Mitsuba thin-lens images of 512 spp: 0.029)
        assert rmse(image, lens_reference) < bound, name
        assert rmse(image, reference) > 0.1, name  # and it is not the pinhole image
        assert abs(image.mean() - lens_reference.mean()) < 0.015 * lens_reference.mean(), name
