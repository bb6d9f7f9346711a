"""Determinism: the same command twice gives byte-identical files, and the controller's two
schedules agree where the algorithm says they must.

- `hab render`, `hab master` and `hab sim` are run twice with the same arguments, in two
  directories; every file they write (EXR images, per-level dumps, PNGs, the statistics
  JSON, VCD and Chrome traces) must be byte for byte the same. EXR files hold no timestamp;
  the one part of any output that depends on the clock is the statistics file's "host"
  object (wall_seconds, renderer_seconds, model_seconds, simulated_cycles_per_second), which
  is left out of that one comparison (the rest of the statistics JSON is compared exactly;
  `test_stats_hold_timing_only_under_host` checks that "host" is all there is to leave out).
- `hab sim --schedule sample-major` and `--schedule level-major` shade the same samples of
  each point in the same order (docs/controller.md, "Schedules"): the final image, the
  per-level dump (every estimate, min/max, corrector, sample count and flag) and the flag
  and shaded-sample statistics must agree; the cycle counts, passes and submissions differ.
Both on the analytic softshadow scene and on the Cornell box (Vulkan, lavapipe).
"""
import filecmp
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import OpenEXR
import pytest

HAB = os.environ["HAB_EXE"]
TIMING_KEYS = {"wall_seconds", "renderer_seconds", "model_seconds", "simulated_cycles_per_second"}

SIZE = ["--width", "40", "--height", "24"]
SCENES = {
    "softshadow": ["--scene", "softshadow", *SIZE],
    "cornell": ["--scene", "cornell", "--width", "32", "--height", "32"],
}


def hab(args, cwd):
    run = subprocess.run([HAB, *args], cwd=cwd, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, f"hab {' '.join(args)}: exit {run.returncode}\n{run.stderr}"
    return run


def run_twice(tmp_path, args):
    dirs = []
    for name in ("first", "second"):
        d = tmp_path / name
        d.mkdir()
        hab(args, d)
        dirs.append(d)
    return dirs


def files_of(d):
    return sorted(p.name for p in d.iterdir())


def assert_same_files(first, second, expected, json_without_host=()):
    assert files_of(first) == sorted(expected), f"wrote {files_of(first)}, expected {sorted(expected)}"
    assert files_of(second) == files_of(first)
    for name in expected:
        a, b = first / name, second / name
        if name in json_without_host:
            ja, jb = json.loads(a.read_text()), json.loads(b.read_text())
            assert set(ja["host"]) == TIMING_KEYS
            del ja["host"], jb["host"]
            assert ja == jb, f"{name} differs between two runs (outside 'host')"
        else:
            assert a.stat().st_size > 0, name
            assert filecmp.cmp(a, b, shallow=False), f"{name} differs between two identical runs"


@pytest.mark.parametrize("scene", SCENES)
def test_render_twice_is_byte_identical(tmp_path, scene):
    first, second = run_twice(tmp_path, ["render", *SCENES[scene], "--spp", "4", "--levels", "3",
                                         "--out", "r.exr", "--dump", "d.exr", "--png", "r.png", "--flags-png", "f.png"])
    assert_same_files(first, second, ["r.exr", "d.exr", "r.png", "f.png"])


@pytest.mark.parametrize("method", ["accum", "independent", "adaptive"])
def test_render_baselines_twice_are_byte_identical(tmp_path, method):
    first, second = run_twice(tmp_path, ["render", *SCENES["softshadow"], "--method", method, "--spp", "4",
                                         "--out", "r.exr"])
    assert_same_files(first, second, ["r.exr"])


@pytest.mark.parametrize("scene", SCENES)
def test_master_twice_is_byte_identical(tmp_path, scene):
    first, second = run_twice(tmp_path, ["master", *SCENES[scene], "--spp", "16", "--out", "m.exr", "--png", "m.png"])
    assert_same_files(first, second, ["m.exr", "m.png"])


@pytest.mark.parametrize("schedule", ["sample-major", "level-major"])
@pytest.mark.parametrize("scene", SCENES)
def test_sim_twice_is_byte_identical(tmp_path, scene, schedule):
    first, second = run_twice(tmp_path, ["sim", *SCENES[scene], "--spp", "4", "--levels", "3", "--schedule", schedule,
                                         "--out", "s.exr", "--stats", "s.json", "--dump", "d.exr", "--png", "s.png",
                                         "--flags-png", "f.png", "--trace", "t.vcd", "--chrome-trace", "t.json",
                                         "--trace-window", "0:2000"])
    assert_same_files(first, second, ["s.exr", "s.json", "d.exr", "s.png", "f.png", "t.vcd", "t.json"],
                      json_without_host={"s.json"})


def test_stats_hold_timing_only_under_host(tmp_path):
    """Two runs' statistics differ nowhere but in "host": the timing fields are all listed."""
    first, second = run_twice(tmp_path, ["sim", *SCENES["softshadow"], "--spp", "4", "--stats", "s.json", "--out", "s.exr"])
    a, b = (json.loads((d / "s.json").read_text()) for d in (first, second))
    assert set(a) == {"configuration", "configuration_hash", "stats", "host"}
    assert set(a["host"]) == TIMING_KEYS
    assert all(isinstance(v, (int, float)) for v in a["host"].values())
    # the statistics proper are counts and cycles, none of them a time
    assert not any("second" in k or "wall" in k for k in a["stats"]), [k for k in a["stats"] if "second" in k]
    assert a["stats"] == b["stats"]


# A point's samples are the same bits whatever the pass. With the analytic (CPU) scenes that is
# so by construction; the Vulkan renderer's pixel-list passes (level-major's Δ_l) are regions
# of the full-resolution pass (its projection, scissored and masked: bit-identical to it), and
# its lattice-level passes (sample-major) compute a pixel's value from the pixel's own view ray,
# so they differ only where another rasterization gives a sample another triangle, at an edge
# (coarse levels snap vertices to a coarser grid), which this Cornell box run (32x32, 3 levels,
# 4 spp) does not meet; other sizes can (docs/design.md, "Determinism"). So both scenes are
# compared byte for byte: the final image, every channel of the dump, the flags and counts.


def assert_agree(a, b, what):
    assert a.shape == b.shape, what
    assert a.tobytes() == b.tobytes(), f"{what} differs between the schedules (max difference {np.max(np.abs(a - b))})"


def dump_parts(path):
    """Every channel of every part of a per-level dump, and the hab.* attributes."""
    f = OpenEXR.File(str(path), separate_channels=True)
    parts = []
    for part in f.parts:
        channels = {name: ch.pixels.copy() for name, ch in part.channels.items()}
        attributes = {k: v for k, v in part.header.items() if str(k).startswith("hab.") and k not in ("hab.pass", "hab.schedule")}
        parts.append((part.name(), channels, attributes))
    return parts


SAME_ACROSS_SCHEDULES = ("points.", "samples.shaded", "samples.failsafe_extra", "accumulator.samples",
                         "localization.reason.", "refiner.points_decided", "refiner.points_finalized")


@pytest.mark.parametrize("scene", SCENES)
def test_the_two_schedules_agree_on_the_image_the_pyramid_and_the_flags(tmp_path, scene):
    out = {}
    for schedule in ("sample-major", "level-major"):
        d = tmp_path / schedule
        d.mkdir()
        hab(["sim", *SCENES[scene], "--spp", "4", "--levels", "3", "--schedule", schedule, "--out", "s.exr",
             "--stats", "s.json", "--dump", "d.exr", "--flags-png", "f.png"], d)
        out[schedule] = d
    sm, lm = out["sample-major"], out["level-major"]
    # The final image: the same pixels (the files themselves differ in their hab.schedule attribute).
    images = [OpenEXR.File(str(d / "s.exr"), separate_channels=True) for d in (sm, lm)]
    for name in ("R", "G", "B"):
        a, b = (im.channels()[name].pixels for im in images)
        assert_agree(a, b, f"final image {name}")
    assert filecmp.cmp(sm / "f.png", lm / "f.png", shallow=False), "the localization maps differ"
    pa, pb = dump_parts(sm / "d.exr"), dump_parts(lm / "d.exr")
    assert [p[0] for p in pa] == [p[0] for p in pb]
    for (name, ca, aa), (_, cb, ab) in zip(pa, pb):
        assert ca.keys() == cb.keys(), name
        for channel in ca:
            assert_agree(ca[channel], cb[channel], f"{name} {channel}")
    sa, sb = (json.loads((d / "s.json").read_text())["stats"] for d in (sm, lm))
    compared = [k for k in sa if k.startswith(SAME_ACROSS_SCHEDULES)]
    assert any(k.startswith("points.") for k in compared) and "samples.shaded" in compared, sorted(sa)
    for k in compared:
        assert sa[k] == sb.get(k), f"{k}: {sa[k]} (sample-major) != {sb.get(k)} (level-major)"
    # what the schedules are for: they are not the same schedule
    assert sa["renderer.geometry_submissions"] != sb["renderer.geometry_submissions"]
