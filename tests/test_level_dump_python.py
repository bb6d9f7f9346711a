"""A dump written by `hab render --dump`, read with PyPI's OpenEXR, and `hab inspect` on it."""
import os
import re
import subprocess

import numpy as np
import OpenEXR

HAB = os.environ["HAB_EXE"]


def hab(*args, cwd):
    return subprocess.run([HAB, *args], cwd=cwd, capture_output=True, text=True)


def test_python_openexr_reads_every_level(tmp_path):
    run = hab("render", "--width", "40", "--height", "24", "--levels", "3", "--dump", "d.exr", "--out", "r.exr",
              cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    n_l = [int(v) for v in re.search(r"N_l \(levels 0\.\.3\): ([\d ]+)", run.stdout).group(1).split()]
    with OpenEXR.File(str(tmp_path / "d.exr"), separate_channels=True) as f:
        parts = f.parts
        assert [p.name() for p in parts] == ["level0", "level1", "level2", "level3"]
        for level, part in enumerate(parts):
            stride = 8 >> level
            w, h = 40 // stride + 1, 24 // stride + 1
            assert part.header["displayWindow"][1].tolist() == [40, 24]
            assert part.header["dataWindow"][1].tolist() == [w - 1, h - 1]
            assert int(part.header["hab.N_l"]) == n_l[level]
            assert part.header["hab.scene"] == "cornell"  # the default scene
            ch = part.channels
            assert ch["L.R"].pixels.shape == (h, w) and ch["L.R"].pixels.dtype == np.float32
            assert ch["flag"].pixels.dtype == np.uint32 and ch["flag"].pixels.max() < 5
            assert np.all(ch["min.G"].pixels <= ch["max.G"].pixels)
        with OpenEXR.File(str(tmp_path / "r.exr"), separate_channels=True) as image:
            finest = parts[3].channels["L.R"].pixels[:24, :40]
            assert np.array_equal(finest, image.channels()["R"].pixels)


def test_inspect_summarizes_and_exports_a_level(tmp_path):
    assert hab("render", "--scene", "softshadow", "--dump", "d.exr", "--out", "r.exr", cwd=tmp_path).returncode == 0
    run = hab("inspect", "d.exr", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    lines = [l for l in run.stdout.splitlines() if l.startswith("level ")]
    assert len(lines) == 5
    assert "BASE 81" in lines[0] and "N_l" in lines[0]
    assert "mean |corrector|" in lines[4] and "value range" in lines[4]
    export = hab("inspect", "d.exr", "--level", "2", "--png", "l2.png", "--channel", "E", cwd=tmp_path)
    assert export.returncode == 0, export.stderr
    assert (tmp_path / "l2.png").read_bytes()[:4] == b"\x89PNG"
    for args, code, words in [
        (["--level", "9", "--png", "x.png"], 2, "not a level"),
        (["--png", "x.png"], 2, "--level"),
        (["--level", "1", "--png", "x.png", "--channel", "Q"], 2, "unknown channel"),
    ]:
        bad = hab("inspect", "d.exr", *args, cwd=tmp_path)
        assert bad.returncode == code and words in bad.stderr
    assert not (tmp_path / "x.png").exists()
    plain = hab("inspect", "r.exr", cwd=tmp_path)
    assert plain.returncode == 1 and "r.exr" in plain.stderr and "not a hab level dump" in plain.stderr


def test_inspect_writes_the_display_views(tmp_path):
    assert hab("master", "--width", "32", "--height", "20", "--spp", "64", "--out", "m.exr", cwd=tmp_path).returncode == 0
    assert hab("render", "--width", "32", "--height", "20", "--dump", "d.exr", "--out", "r.exr",
               "--flags-png", "flags.png", cwd=tmp_path).returncode == 0
    import matplotlib.image as mpimg
    for view in ("scanout", "flags", "samples", "error"):
        run = hab("inspect", "d.exr", "--view", view, "--master", "m.exr", "--png", f"view-{view}.png", cwd=tmp_path)
        assert run.returncode == 0, run.stderr
        assert mpimg.imread(tmp_path / f"view-{view}.png").shape[:2] == (20, 32)
    # The flags view is the localization map `hab render --flags-png` writes.
    assert np.array_equal(mpimg.imread(tmp_path / "view-flags.png"), mpimg.imread(tmp_path / "flags.png"))
    level = hab("inspect", "d.exr", "--view", "level", "--level", "1", "--png", "l1.png", cwd=tmp_path)
    assert level.returncode == 0, level.stderr
    bad = hab("inspect", "d.exr", "--view", "error", "--png", "e.png", cwd=tmp_path)
    assert bad.returncode == 2 and "--master" in bad.stderr
    assert not (tmp_path / "e.png").exists()


def test_every_command_writes_quick_looks_the_sim_equal_to_the_golden_model(tmp_path):
    size = ["--width", "40", "--height", "24"]
    assert hab("sim", *size, "--png", "s.png", "--flags-png", "sf.png", "--out", "s.exr", cwd=tmp_path).returncode == 0
    assert hab("render", *size, "--precision", "fp32", "--png", "r.png", "--flags-png", "rf.png", "--out", "r.exr",
               cwd=tmp_path).returncode == 0
    assert (tmp_path / "s.png").read_bytes() == (tmp_path / "r.png").read_bytes()
    assert (tmp_path / "sf.png").read_bytes() == (tmp_path / "rf.png").read_bytes()
    assert hab("master", *size, "--spp", "16", "--png", "m.png", "--out", "m.exr", cwd=tmp_path).returncode == 0
    assert (tmp_path / "m.png").read_bytes()[:4] == b"\x89PNG"
