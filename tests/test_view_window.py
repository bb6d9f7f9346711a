"""The progressive display in a real window: Xvfb, a Vulkan swapchain on lavapipe, the screen
read back from Xvfb's framebuffer (XWD) and compared with the view `hab inspect` writes."""
import os
import struct
import subprocess
import time
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest

HAB = os.environ["HAB_EXE"]
W, H, SCALE = 40, 24, 4


def read_xwd(path):
    """The screen of an Xvfb -fbdir framebuffer as an (h, w, 3) uint8 array."""
    data = Path(path).read_bytes()
    header = struct.unpack(">25I", data[:100])
    header_size, width, height = header[0], header[4], header[5]
    byte_order, bits_per_pixel, bytes_per_line, ncolors = header[7], header[11], header[12], header[19]
    assert bits_per_pixel == 32, "the test runs Xvfb at depth 24"
    start = header_size + 12 * ncolors
    words = np.frombuffer(data, dtype="<u4" if byte_order == 0 else ">u4", count=height * bytes_per_line // 4,
                          offset=start).reshape(height, bytes_per_line // 4)[:, :width]
    return np.stack([(words >> 16) & 255, (words >> 8) & 255, words & 255], axis=-1).astype(np.uint8)


@pytest.fixture(scope="module")
def display(tmp_path_factory):
    fbdir = tmp_path_factory.mktemp("xvfb")
    number = next(n for n in range(140, 200) if not Path(f"/tmp/.X11-unix/X{n}").exists())
    server = subprocess.Popen(["Xvfb", f":{number}", "-screen", "0", "640x480x24", "-fbdir", str(fbdir), "-nolisten", "tcp"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 20
    while not Path(f"/tmp/.X11-unix/X{number}").exists():
        assert server.poll() is None and time.monotonic() < deadline, "Xvfb did not start"
        time.sleep(0.05)
    yield {"DISPLAY": f":{number}", "fb": fbdir / "Xvfb_screen0"}
    server.terminate()
    server.wait()


def env_with(display):
    return dict(os.environ, DISPLAY=display["DISPLAY"], HAB_VULKAN_VALIDATION="1")


@pytest.fixture(scope="module")
def dump(tmp_path_factory):
    work = tmp_path_factory.mktemp("dump")
    for args in (["master", "--width", str(W), "--height", str(H), "--spp", "64", "--out", "m.exr"],
                 ["render", "--width", str(W), "--height", str(H), "--levels", "3", "--dump", "d.exr", "--out", "r.exr"]):
        run = subprocess.run([HAB, *args], cwd=work, capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
    for view in ("flags", "samples", "scanout"):
        run = subprocess.run([HAB, "inspect", "d.exr", "--view", view, "--png", f"{view}.png"], cwd=work,
                             capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
    return work


def expected(dump, view):
    rgb = np.rint(mpimg.imread(dump / f"{view}.png")[:, :, :3] * 255).astype(np.uint8)
    return np.kron(rgb, np.ones((SCALE, SCALE, 1), dtype=np.uint8))  # nearest-neighbour, SCALE x


def wait_for_line(proc, text, timeout=30):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if text in line:
            return line
        if not line and proc.poll() is not None:
            break
    raise AssertionError(f"hab view never printed '{text}' (exit {proc.poll()}): {proc.stderr.read()}")


def window_id(display, name="hab "):
    found = subprocess.run(["xdotool", "search", "--name", name], env=env_with(display), capture_output=True,
                           text=True).stdout.split()
    assert found, f"no window named {name}"
    return found[0]


def window_pixels(display, size):
    time.sleep(0.4)  # a few more frames, so that what is on screen is what was presented
    geometry = subprocess.run(["xdotool", "getwindowgeometry", "--shell", window_id(display)], env=env_with(display),
                              capture_output=True, text=True).stdout
    place = dict(line.split("=") for line in geometry.split())
    x0, y0 = int(place["X"]), int(place["Y"])
    assert (int(place["WIDTH"]), int(place["HEIGHT"])) == (size[1], size[0])
    return read_xwd(display["fb"])[y0:y0 + size[0], x0:x0 + size[1]]


def xdotool(display, *args):
    subprocess.run(["xdotool", *args], env=env_with(display), check=True, capture_output=True)


def quit_cleanly(display, proc):
    """Q closes the window: exit 0 and no validation message."""
    xdotool(display, "key", "q")
    code = proc.wait(timeout=20)
    errors = proc.stderr.read()
    assert code == 0, errors
    assert "validation" not in errors.lower(), errors


def test_the_window_shows_each_view_and_keys_switch_them(display, dump):
    proc = subprocess.Popen([HAB, "view", "d.exr", "--master", "m.exr", "--view", "flags", "--scale", str(SCALE),
                             "--hide-overlay"],
                            cwd=dump, env=env_with(display), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_for_line(proc, "flags view")
        want = expected(dump, "flags")
        assert np.array_equal(window_pixels(display, want.shape), want)
        xdotool(display, "mousemove", "20", "20")  # no window manager: the focus follows the pointer
        xdotool(display, "key", "4")
        wait_for_line(proc, "samples view")
        want = expected(dump, "samples")
        assert np.array_equal(window_pixels(display, want.shape), want)
        xdotool(display, "key", "1")
        wait_for_line(proc, "scanout view")
        want = expected(dump, "scanout")
        assert np.array_equal(window_pixels(display, want.shape), want)
        window = window_id(display)
        title = subprocess.run(["xdotool", "getwindowname", window], env=env_with(display), capture_output=True,
                               text=True).stdout
        assert "scanout" in title and "level 3" in title and "spp" in title
        xdotool(display, "windowsize", window, "300", "200")  # resizing recreates the swapchain
        time.sleep(0.5)
        assert proc.poll() is None
        screen = read_xwd(display["fb"])
        place = dict(line.split("=") for line in subprocess.run(
            ["xdotool", "getwindowgeometry", "--shell", window], env=env_with(display), capture_output=True,
            text=True).stdout.split())
        x0, y0 = int(place["X"]), int(place["Y"])
        # 300x200 fits the 40x24 image 7 times: 280x168, centred on the dark background.
        inside = screen[y0 + 16:y0 + 16 + 168, x0 + 10:x0 + 10 + 280]
        assert np.array_equal(inside, np.kron(expected(dump, "scanout")[::SCALE, ::SCALE], np.ones((7, 7, 1), dtype=np.uint8)))
        assert tuple(screen[y0 + 2, x0 + 2]) == (31, 31, 31)
        quit_cleanly(display, proc)
    finally:
        if proc.poll() is None:
            proc.kill()


def test_key_6_shows_the_z_pyramid_of_a_geometry_run(display, tmp_path):
    for args in (["render", "--width", str(W), "--height", str(H), "--levels", "3", "--geometry-criterion",
                  "--dump", "dg.exr", "--out", "r.exr"],
                 ["inspect", "dg.exr", "--view", "geometry", "--png", "geometry.png"]):
        run = subprocess.run([HAB, *args], cwd=tmp_path, capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
    proc = subprocess.Popen([HAB, "view", "dg.exr", "--view", "scanout", "--scale", str(SCALE), "--hide-overlay"], cwd=tmp_path,
                            env=env_with(display), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_for_line(proc, "scanout view")
        xdotool(display, "mousemove", "20", "20")
        xdotool(display, "key", "6")
        wait_for_line(proc, "geometry view")
        want = expected(tmp_path, "geometry")
        assert np.array_equal(window_pixels(display, want.shape), want)
        assert len(np.unique(want.reshape(-1, 3), axis=0)) > 2  # objects, edges and level-0 points
        xdotool(display, "key", "q")
        assert proc.wait(timeout=20) == 0, proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()


# The overlay's geometry (cli/display_window.cpp): panel margin, padding, 8x16 cells.
MARGIN, PADDING, CELL_W, CELL_H = 8, 6, 8, 16
OVERLAY_SCALE = 12  # 480x288: room for the overlay's lines


def overlay_lines(proc, first):
    """The overlay's lines hab view printed after the line containing `first` (the keys come last)."""
    wait_for_line(proc, first)
    lines = []
    while not lines or "Q quit" not in lines[-1]:
        line = proc.stdout.readline()
        assert line.startswith("  overlay: "), f"not an overlay line: {line!r} ({proc.poll()})"
        lines.append(line[len("  overlay: "):].rstrip("\n"))
    return lines


def test_the_overlay_says_what_is_shown_and_h_toggles_it(display, dump):
    want = np.kron(expected(dump, "flags")[::SCALE, ::SCALE], np.ones((OVERLAY_SCALE, OVERLAY_SCALE, 1), dtype=np.uint8))
    proc = subprocess.Popen([HAB, "view", "d.exr", "--master", "m.exr", "--view", "flags", "--scale", str(OVERLAY_SCALE)],
                            cwd=dump, env=env_with(display), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        lines = overlay_lines(proc, "flags view")
        text = "\n".join(lines)
        # What a user needs to read the picture: the run, the view and level, the colours, the keys.
        assert "d.exr" in lines[0] and "pass end" in lines[0]
        assert "view flags" in text and "level 3 of 0-3" in text
        for label in ("HIERARCHICAL", "LOCAL", "FAILSAFE", "INTERPOLATED", "BASE"):
            assert f"## {label} " in text, text
        shares = [float(part.split("%")[0].split()[-1]) for part in text.split("## ")[1:]]
        assert abs(sum(shares) - 100.0) < 0.5, shares  # every pixel has one flag
        assert "5 error" in text and "H this help" in text and "Q quit" in text
        shown = window_pixels(display, want.shape)
        # Outside the panel the window is the view itself; the panel is where the lines say.
        columns = min(max(len(line) for line in lines), (want.shape[1] - 2 * (MARGIN + PADDING)) // CELL_W)
        panel_w, panel_h = 2 * PADDING + CELL_W * columns, 2 * PADDING + CELL_H * len(lines)
        outside = np.ones(want.shape[:2], dtype=bool)
        outside[MARGIN:MARGIN + panel_h, MARGIN:MARGIN + panel_w] = False
        assert np.array_equal(shown[outside], want[outside])
        panel = shown[MARGIN:MARGIN + panel_h, MARGIN:MARGIN + panel_w].astype(int)
        assert not np.array_equal(panel, want[MARGIN:MARGIN + panel_h, MARGIN:MARGIN + panel_w])
        # Each flag's swatch is a 16x16 block in exactly the map's colour (the translucent
        # background cannot make them), and there is text in the text colour.
        for colour in np.unique(want.reshape(-1, 3), axis=0):
            match = np.all(np.abs(panel - colour.astype(int)) <= 1, axis=-1)
            assert match.sum() >= CELL_H * 2 * CELL_W, f"no swatch of {colour} in the overlay"
        assert np.all(np.abs(panel - 230) <= 1, axis=-1).sum() > 500  # the text, (0.9, 0.9, 0.9)
        xdotool(display, "mousemove", "20", "20")
        xdotool(display, "key", "h")
        wait_for_line(proc, "overlay hidden")
        assert np.array_equal(window_pixels(display, want.shape), want)
        xdotool(display, "key", "h")
        lines_again = overlay_lines(proc, "overlay shown")
        assert lines_again == lines
        assert np.array_equal(window_pixels(display, want.shape), shown)
        xdotool(display, "key", "4")  # another view: its own legend
        lines = overlay_lines(proc, "samples view")
        assert any("shaded samples per pixel" in line for line in lines), lines
        quit_cleanly(display, proc)
    finally:
        if proc.poll() is None:
            proc.kill()


def test_without_a_display_view_says_so_and_fails(dump):
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    run = subprocess.run([HAB, "view", "d.exr"], cwd=dump, env=env, capture_output=True, text=True)
    assert run.returncode == 1
    assert "no display" in run.stderr


def test_sim_view_shows_the_progressive_scan_out_and_then_the_image_it_wrote(display, tmp_path):
    proc = subprocess.Popen([HAB, "sim", "--width", str(W), "--height", str(H), "--levels", "3", "--view",
                             "--view-scale", str(SCALE), "--hide-overlay", "--dump", "d.exr", "--out", "s.exr"],
                            cwd=tmp_path, env=env_with(display), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        frames = []
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if "scanout of level" in line:
                frames.append(int(line.split("scanout of level")[1].split()[0]))
            if "the frame is done" in line or (not line and proc.poll() is not None):
                break
        assert frames, proc.stderr.read()
        assert frames == sorted(frames) and frames[-1] == 3, frames  # coarse levels first, the finest last
        assert (tmp_path / "s.exr").exists()
        run = subprocess.run([HAB, "inspect", "d.exr", "--view", "scanout", "--png", "scanout.png"], cwd=tmp_path,
                             capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
        want = expected(tmp_path, "scanout")
        assert np.array_equal(window_pixels(display, want.shape), want)
        title = subprocess.run(["xdotool", "getwindowname", window_id(display)], env=env_with(display),
                               capture_output=True, text=True).stdout
        assert "done at cycle" in title
        xdotool(display, "mousemove", "20", "20")
        xdotool(display, "key", "q")
        code = proc.wait(timeout=20)
        assert code == 0, proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()


def test_sim_view_close_ends_by_itself(display, tmp_path):
    run = subprocess.run([HAB, "sim", "--width", "24", "--height", "16", "--levels", "2", "--view", "--view-close",
                          "--out", "s.exr"], cwd=tmp_path, env=env_with(display), capture_output=True, text=True,
                         timeout=60)
    assert run.returncode == 0, run.stderr
    assert "scanout of level 2" in run.stdout


def test_sim_view_without_a_display_fails_before_any_work(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    run = subprocess.run([HAB, "sim", "--width", "24", "--height", "16", "--view", "--out", "s.exr"], cwd=tmp_path,
                         env=env, capture_output=True, text=True)
    assert run.returncode == 1
    assert "no display" in run.stderr
    assert not any(tmp_path.iterdir())
