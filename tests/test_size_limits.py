"""The largest image: beyond this machine's memory every command refuses before allocating
(a clear error, exit 1, no output file), and a large allowed image works.

The limit is the machine's physical memory (sysconf _SC_PHYS_PAGES x _SC_PAGE_SIZE) against
each command's own estimate of what it allocates (docs/results.md, "The largest image")."""
import math
import os
import resource
import subprocess
import time

import pytest

HAB = os.environ["HAB_EXE"]


def physical_memory():
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


# Every command needs more than 96 bytes per pixel (the baselines, the least hungry): a
# square of twice the machine's memory at 96 bytes per pixel is beyond every limit.
SIDE = int(math.sqrt(2 * physical_memory() / 96)) + 1

COMMANDS = [
    ("render", "--method", "hierarchical"),
    ("render", "--method", "accum"),
    ("render", "--method", "independent"),
    ("render", "--method", "adaptive"),
    ("master", "--spp", "2"),
    ("sim",),
]


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: " ".join(c))
def test_an_image_beyond_the_machines_memory_is_refused_before_allocating(tmp_path, command):
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    start = time.monotonic()
    run = subprocess.run([HAB, *command, "--scene", "softshadow", "--width", str(SIDE), "--height", str(SIDE),
                          *(["--spp", "1"] if command[0] != "master" else []), "--out", "big.exr"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    elapsed = time.monotonic() - start
    assert run.returncode == 1, run.stderr
    line = run.stderr.strip()
    assert line.count("\n") == 0 and "error" in line
    assert f"{SIDE}x{SIDE}" in line and "GiB" in line and ("machine" in line or "available" in line)
    assert list(tmp_path.iterdir()) == []  # no output, no temporary file
    # refused before allocating: quick, and the child never grew (RUSAGE_CHILDREN's maxrss is
    # the largest child so far, in KiB; other tests' children stay far below 1 GiB)
    assert elapsed < 60
    assert max(before, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss) < 1 << 20


def test_the_error_states_the_size_needed_and_the_limit(tmp_path):
    run = subprocess.run([HAB, "render", "--scene", "softshadow", "--width", str(SIDE), "--height", str(SIDE),
                          "--method", "accum", "--spp", "1", "--out", "big.exr"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    words = run.stderr.split()
    gib = [float(words[i - 1]) for i, w in enumerate(words) if w == "GiB"]
    assert len(gib) == 2
    needed, limit = gib
    assert needed > limit
    assert limit == pytest.approx(physical_memory() / 2**30, rel=1e-3)
    assert needed == pytest.approx(SIDE * SIDE * 96 / 2**30, rel=0.2)  # about 96 bytes per pixel


@pytest.mark.parametrize("command", [("render", "--method", "hierarchical"), ("render", "--method", "accum"),
                                     ("sim",)], ids=lambda c: " ".join(c))
def test_a_large_allowed_image_is_rendered(tmp_path, command):
    # 1024x1024 at 1 spp: seconds on the development machine (4096x4096 takes about 30 s and
    # 4 GiB: docs/results.md). The controller model's default watchdog (10^6 cycles) fires on
    # the final scan-out frame at this size, so its scan-out is switched off here.
    # One primary pass (the default is 16 with the surface predictor): the sanitizer build runs
    # this too, and the size limit, not N_g, is what is tested.
    extra = ["--primary-spp", "1"] if command[2:] != ("accum",) else []
    if command[0] == "sim":
        (tmp_path / "hw.json").write_text('{"scan_out": {"enabled": false}}')
        extra += ["--hw", "hw.json"]
    run = subprocess.run([HAB, *command, "--scene", "softshadow", "--width", "1024", "--height", "1024",
                          "--spp", "1", *extra, "--out", "big.exr"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "big.exr").stat().st_size > 10000
