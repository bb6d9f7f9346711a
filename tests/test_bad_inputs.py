"""Every input a user can get wrong, one table: each case runs the real `hab` and must fail with
a nonzero exit code (2 for a usage error, 1 for a file or the system, cli/commands.hpp), print
"hab <command>: error: ..." naming the input (the option or the file) and the problem, and
leave no output file and no temporary file behind.

Inputs are made once per module (`inputs`): a good image and dump written by hab, and broken
files (garbage, truncated, empty, huge, deeply nested, unknown keys, out-of-range values). Each
case runs in an empty working directory that must still be empty afterwards; the inputs'
directory must hold the same files afterwards.

Covered elsewhere, not repeated here: no display (`hab view`, `hab sim --view` with DISPLAY
unset: tests/test_view_window.py), render/master argument checks in finer detail
(tests/test_cli.cpp), bad sweep grids and resuming (tests/test_sweep.py), the interrupt
(tests/test_interrupt.cpp).
"""
import json
import os
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import OpenEXR
import pytest

HAB = os.environ["HAB_EXE"]
USAGE, FAILURE = 2, 1


@dataclass
class Case:
    id: str
    args: list
    code: int
    parts: list  # each must appear in stderr; "{name}" is an input's path
    env: dict = field(default_factory=dict)  # None as a value: unset


def case(id, args, code, *parts, env=None, xfail=None):
    c = Case(id, args.split() if isinstance(args, str) else args, code, list(parts), env or {})
    return pytest.param(c, id=id, marks=pytest.mark.xfail(strict=True, reason=xfail)) if xfail else c


def hab(args, cwd, env=None):
    return subprocess.run([HAB, *args], cwd=cwd, capture_output=True, text=True, timeout=300, env=env)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("inputs")
    for args in (["render", "--width", "12", "--height", "10", "--levels", "2", "--spp", "2", "--paper", "--out", "img.exr",
                  "--dump", "dump.exr"],):
        run = hab(args, d)
        assert run.returncode == 0, run.stderr
    img, dump = (d / "img.exr").read_bytes(), (d / "dump.exr").read_bytes()
    (d / "trunc_img.exr").write_bytes(img[: len(img) // 2])
    (d / "trunc_dump.exr").write_bytes(dump[: len(dump) // 2])
    (d / "header_only_dump.exr").write_bytes(dump[:400])
    (d / "garbage.exr").write_bytes(b"this is not an image\n" * 10)
    (d / "empty.exr").write_bytes(b"")
    # a dump whose pixel data is overwritten with noise after the headers
    noisy = bytearray(dump)
    for i in range(len(noisy) - 600, len(noisy)):
        noisy[i] = (i * 37) & 0xFF
    (d / "noisy_dump.exr").write_bytes(bytes(noisy))
    (d / "a_file").write_text("not a directory\n")
    (d / "a_dir").mkdir()
    # hardware configurations (hab sim --hw)
    (d / "hw_trunc.json").write_text('{"clock_mhz": 1000, "memory": {"banks": ')
    (d / "hw_garbage.json").write_text("clock_mhz = 1000\n")
    (d / "hw_empty.json").write_text("")
    (d / "hw_unknown.json").write_text('{"clock_mhz": 1000, "memroy": {}}')
    (d / "hw_unknown_nested.json").write_text('{"memory": {"bankz": 2}}')
    (d / "hw_range.json").write_text('{"memory": {"banks": 0}}')
    (d / "hw_negative.json").write_text('{"refiner": {"compute_latency_cycles": -3}}')
    (d / "hw_type.json").write_text('{"clock_mhz": "fast"}')
    (d / "hw_nan.json").write_text('{"clock_mhz": 1e400}')
    (d / "hw_array.json").write_text("[1, 2, 3]")
    (d / "hw_fixed.json").write_text('{"word_format": {"type": "fixed", "integer_bits": 20, "fraction_bits": 20}}')
    (d / "hw_format.json").write_text('{"word_format": {"type": "fp8"}}')
    (d / "hw_deep.json").write_text('{"clock_mhz": ' + "[" * 100000 + "]" * 100000 + "}")
    (d / "hw_huge.json").write_text(json.dumps({f"key{i}": i for i in range(300000)}))  # ~5 MB
    (d / "hw_overflow.json").write_text('{"clock_mhz": 1' + "0" * 400 + "}")
    # sweep files
    (d / "sweep_trunc.json").write_text('{"scene": "softshadow", "method": ["accum"], "spp": [2,')
    (d / "sweep_unknown.json").write_text('{"scene": "softshadow", "method": ["accum"], "spp": [2], "bogus": 1}')
    (d / "sweep_range.json").write_text('{"scene": "softshadow", "method": ["accum"], "spp": [-2]}')
    (d / "sweep_scene.json").write_text('{"scene": "teapot", "method": ["accum"], "spp": [2]}')
    (d / "sweep_method.json").write_text('{"scene": "softshadow", "method": ["magic"], "spp": [2]}')
    (d / "sweep_ok.json").write_text('{"scene": "softshadow", "width": 8, "height": 8, "method": ["accum"], "spp": [2], '
                                     '"master": {"spp": 4}}')
    # scene files (--scene FILE.json): a good one to break in each way
    good = {"camera": {"eye": [0, 0, 4], "look_at": [0, 0, 0]},
            "objects": [{"shape": "rectangle", "material": {"reflectance": 0.5}}],
            "lights": [{"corner": [-0.25, 0.99, -0.25], "edge_u": [0.5, 0, 0], "edge_v": [0, 0, 0.5], "radiance": 10}]}

    def scene(name, **changes):
        doc = json.loads(json.dumps(good))
        for key, value in changes.items():
            doc[key] = value
        (d / name).write_text(json.dumps(doc))

    scene("scene_ok.json")
    text = (d / "scene_ok.json").read_text()
    (d / "scene_trunc.json").write_text(text[: len(text) // 2])
    (d / "scene_garbage.json").write_text("camera: eye 0 0 4\n")
    (d / "scene_empty.json").write_text("")
    with open(d / "scene_huge.json", "w") as f:  # past the parser's 64 MiB limit
        f.write(text[:-1] + ', "comment": "' + "x" * (65 << 20) + '"}')
    scene("scene_unknown_key.json", bogus=1)
    scene("scene_range.json", camera={"eye": [0, 0, 4], "look_at": [0, 0, 0], "fov_degrees": 500})
    scene("scene_no_lights.json", lights=[])
    scene("scene_missing_mesh.json", objects=[{"mesh": "missing.obj"}])
    scene("scene_missing_texture.json", objects=[{"shape": "cube", "material": {"texture": "missing.png"}}])
    (d / "nan.obj").write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n")
    scene("scene_nan_vertex.json", objects=[{"mesh": "nan.obj"}])
    (d / "nofaces.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    scene("scene_no_faces.json", objects=[{"mesh": "nofaces.obj"}])
    (d / "notpng.png").write_text("not an image")
    scene("scene_bad_texture.json", objects=[{"shape": "cube", "material": {"texture": "notpng.png"}}])
    return d


TINY = "--width 12 --height 10 --levels 2 --spp 2"
NO_ICD = {"VK_ICD_FILENAMES": "/nonexistent/hab-no-icd.json", "VK_DRIVER_FILES": "/nonexistent/hab-no-icd.json"}

CASES = [
    # --- the command itself
    case("no-command", "", USAGE, "hab: error:"),
    case("unknown-command", "paint", USAGE, "unknown command 'paint'", "render"),
    # --- render
    case("render-unknown-option", f"render {TINY} --bogus", USAGE, "--bogus"),
    case("render-spp-not-a-number", f"render {TINY} --spp abc", USAGE, "--spp", "abc"),
    case("render-spp-negative", f"render {TINY} --spp -1", USAGE, "--spp", "-1"),
    case("render-spp-infinite", f"render {TINY} --spp inf", USAGE, "--spp"),
    case("render-levels-not-a-number", f"render {TINY} --levels x", USAGE, "--levels", "x"),
    case("render-levels-too-many", f"render {TINY} --levels 25", USAGE, "--levels"),
    case("render-alpha-nan", f"render {TINY} --alpha nan", USAGE, "--alpha"),
    case("render-seed-fraction", f"render {TINY} --seed 1.5", USAGE, "--seed", "1.5"),
    case("render-seed-negative", f"render {TINY} --seed -1", USAGE, "--seed"),
    case("render-nfail-negative", f"render {TINY} --nfail -1", USAGE, "--nfail", "-1"),
    case("render-width-zero", f"render {TINY} --width 0", USAGE, "--width", "0"),
    case("render-height-not-a-number", f"render {TINY} --height tall", USAGE, "--height", "tall"),
    case("render-exposure-zero", f"render {TINY} --png r.png --exposure 0", USAGE, "--exposure", "0"),
    case("render-thresholds-two", f"render {TINY} --thresholds 1,2", USAGE, "--thresholds", "fewer than three"),
    case("render-lmax-zero", f"render {TINY} --lmax 0", USAGE, "--lmax"),
    case("render-scene-unknown", f"render {TINY} --scene teapot", USAGE, "--scene", "teapot", "softshadow"),
    case("render-method-unknown", f"render {TINY} --method magic", USAGE, "--method", "magic"),
    case("render-sampler-unknown", f"render {TINY} --sampler dice", USAGE, "--sampler", "dice"),
    case("render-precision-unknown", f"render {TINY} --precision fp16", USAGE, "--precision", "fp16"),
    case("render-accum-fractional-spp", f"render {TINY} --method accum --spp 2.5", USAGE, "--spp", "2.5", "whole"),
    case("render-device-for-cpu-scene", f"render --scene softshadow {TINY} --device 3", USAGE, "--device", "analytic"),
    case("render-splitting-out-of-range", "render --scene cornell --width 8 --height 8 --splitting 99", USAGE,
         "--splitting", "99"),
    case("render-shadow-resolution-zero", "render --scene cornell --width 8 --height 8 --shadow-resolution 0", USAGE,
         "--shadow-resolution", "1 to 4096", "got 0"),
    case("render-shadow-resolution-too-large", "render --width 8 --height 8 --shadow-resolution 5000", USAGE,
         "--shadow-resolution", "got 5000"),
    case("render-shadow-resolution-not-a-number", "render --width 8 --height 8 --shadow-resolution big", USAGE,
         "--shadow-resolution", "big"),
    case("render-shadow-resolution-for-cpu-scene", f"render --scene softshadow {TINY} --shadow-resolution 64", USAGE,
         "--shadow-resolution", "analytic"),
    case("render-shadow-resolution-ray-cast-method",
         "render --method independent --width 8 --height 8 --spp 2 --shadow-resolution 64", USAGE,
         "--shadow-resolution", "independent", "shadow rays"),
    case("render-image-too-large", "render --width 100000 --height 100000", FAILURE, "100000x100000", "GiB"),
    case("render-budget-too-small", f"render {TINY} --spp 0.001", FAILURE, "N_0 = 0"),
    case("render-master-missing", f"render {TINY} --master {{dir}}/missing.exr", FAILURE, "missing.exr", "does not exist"),
    case("render-master-garbage", f"render {TINY} --master {{dir}}/garbage.exr", FAILURE, "garbage.exr", "not an OpenEXR"),
    case("render-master-truncated", f"render {TINY} --master {{dir}}/trunc_img.exr", FAILURE, "trunc_img.exr"),
    case("render-master-empty", f"render {TINY} --master {{dir}}/empty.exr", FAILURE, "empty.exr"),
    case("render-master-wrong-size", f"render --width 20 --height 10 --spp 2 --master {{dir}}/img.exr", FAILURE,
         "img.exr", "12x10", "20x10"),
    case("render-out-missing-directory", f"render {TINY} --out nodir/r.exr", FAILURE, "--out", "nodir", "does not exist"),
    case("render-out-under-a-file", f"render {TINY} --out {{dir}}/a_file/r.exr", FAILURE, "--out", "a_file",
         "not a directory"),
    case("render-out-unwritable", f"render {TINY} --out /proc/r.exr", FAILURE, "--out", "/proc", "cannot create"),
    case("render-out-is-a-directory", f"render {TINY} --out {{dir}}/a_dir", FAILURE, "--out", "a_dir", "is a directory"),
    case("render-png-unwritable", f"render {TINY} --png /proc/r.png", FAILURE, "--png", "/proc/r.png"),
    case("render-dump-unwritable", f"render {TINY} --dump /proc/d.exr", FAILURE, "--dump", "/proc/d.exr"),
    case("render-report-unwritable", f"render {TINY} --report /proc/r.json", FAILURE, "--report", "/proc/r.json"),
    # --- the geometry criterion and demodulated shading (ALGORITHM.md 9-10)
    case("render-primary-spp-zero", f"render {TINY} --geometry-criterion --primary-spp 0", USAGE, "--primary-spp", "0"),
    case("render-primary-spp-negative", f"render {TINY} --demodulate --primary-spp -2", USAGE, "--primary-spp"),
    case("render-primary-spp-zero-multiple", f"render {TINY} --demodulate --primary-spp 0x", USAGE, "--primary-spp", "0x"),
    case("render-tn-negative", f"render {TINY} --geometry-criterion --tn -5", USAGE, "--tn", "-5"),
    case("render-tn-too-large", f"render {TINY} --geometry-criterion --tn 200", USAGE, "--tn", "180"),
    case("render-tn-nan", f"render {TINY} --geometry-criterion --tn nan", USAGE, "--tn"),
    case("render-tz-negative", f"render {TINY} --geometry-criterion --tz -0.1", USAGE, "--tz"),
    case("render-tz-nan", f"render {TINY} --geometry-criterion --tz nan", USAGE, "--tz"),
    case("render-nfail-zero-multiple", f"render {TINY} --nfail 0x", USAGE, "--nfail", "0x"),
    case("render-nfail-not-a-multiple", f"render {TINY} --nfail 4y", USAGE, "--nfail", "4y"),
    case("render-nfail-fraction", f"render {TINY} --nfail 2.5", USAGE, "--nfail", "2.5"),
    case("render-geometry-nfail-zero", f"render {TINY} --geometry-criterion --nfail 0", USAGE, "n_fail"),
    case("render-demodulate-independent", f"render {TINY} --method independent --demodulate", USAGE, "--demodulate",
         "independent"),
    # --- emitter-edge samples (hab's extension, docs/design.md)
    case("render-edge-samples-zero", f"render {TINY} --emitter-edge-samples 0", USAGE, "--emitter-edge-samples", "'0'"),
    case("render-edge-samples-word", f"render {TINY} --emitter-edge-samples many", USAGE, "--emitter-edge-samples",
         "many"),
    case("render-edge-samples-no-demodulation", f"render {TINY} --no-demodulate --emitter-edge-samples 64", USAGE,
         "--emitter-edge-samples", "demodulation"),
    case("render-edge-samples-paper", f"render {TINY} --paper --emitter-edge-samples 64", USAGE,
         "--emitter-edge-samples", "demodulation"),
    case("render-edge-samples-independent", f"render {TINY} --method independent --emitter-edge-samples 64", USAGE,
         "--emitter-edge-samples", "independent"),
    case("sim-edge-samples-no-demodulation", f"sim {TINY} --no-demodulate --emitter-edge-samples 64", USAGE,
         "--emitter-edge-samples", "demodulation"),
    case("render-geometry-accum", f"render {TINY} --method accum --geometry-criterion", USAGE, "--geometry-criterion",
         "accum"),
    case("render-surface-both", f"render {TINY} --surface-predictor --no-surface-predictor", USAGE,
         "--surface-predictor", "give one"),
    case("render-surface-without-geometry", f"render {TINY} --surface-predictor --no-geometry-criterion", USAGE,
         "--surface-predictor", "geometry criterion"),
    case("render-level-samples-unknown", f"render {TINY} --level-samples round", USAGE, "--level-samples", "round"),
    case("sim-level-samples-unknown", f"sim {TINY} --level-samples POW2", USAGE, "--level-samples", "POW2"),
    case("render-surface-paper", f"render {TINY} --surface-predictor --paper", USAGE, "--surface-predictor"),
    case("render-flags-png-missing-directory", f"render {TINY} --flags-png nodir/f.png", FAILURE, "--flags-png", "nodir"),
    # --- master
    case("master-unknown-option", "master --bogus", USAGE, "--bogus"),
    case("master-spp-zero", "master --width 8 --height 8 --spp 0", USAGE, "--spp", "0"),
    case("master-spp-fraction", "master --width 8 --height 8 --spp 2.5", USAGE, "--spp", "whole"),
    case("master-spp-not-a-number", "master --spp many", USAGE, "--spp", "many"),
    case("master-width-negative", "master --width -2", USAGE, "--width", "-2"),
    case("master-splitting-out-of-range", "master --scene cornell --width 8 --height 8 --spp 4 --splitting 0", USAGE,
         "--splitting", "0"),
    case("master-out-missing-directory", "master --width 8 --height 8 --spp 4 --out nodir/m.exr", FAILURE, "--out", "nodir"),
    case("master-png-unwritable", "master --width 8 --height 8 --spp 4 --png /proc/m.png", FAILURE, "--png", "/proc/m.png"),
    # --- sim
    case("sim-unknown-option", "sim --word fp8", USAGE, "--word"),
    case("sim-spp-negative", f"sim {TINY} --spp -2", USAGE, "--spp", "-2"),
    case("sim-alpha-not-a-number", f"sim {TINY} --alpha x", USAGE, "--alpha", "x"),
    case("sim-levels-too-many", f"sim {TINY} --levels 99", USAGE, "--levels", "99"),
    case("sim-seed-negative", f"sim {TINY} --seed -3", USAGE, "--seed", "-3"),
    case("sim-thresholds-two", f"sim {TINY} --thresholds 1,2", USAGE, "--thresholds"),
    case("sim-schedule-unknown", f"sim {TINY} --schedule diagonal", USAGE, "--schedule", "diagonal"),
    case("sim-primary-spp-zero", f"sim {TINY} --geometry-criterion --primary-spp 0", USAGE, "--primary-spp"),
    case("sim-tz-negative", f"sim {TINY} --geometry-criterion --tz -1", USAGE, "--tz"),
    case("sim-nfail-bad-multiple", f"sim {TINY} --nfail -2x", USAGE, "--nfail"),
    case("sim-report-unwritable", f"sim {TINY} --report /proc/s.json", FAILURE, "--report", "/proc/s.json"),
    case("sim-master-missing", f"sim {TINY} --master missing.exr", FAILURE, "--master", "missing.exr"),
    case("sim-dump-after-malformed", f"sim {TINY} --dump d.exr --dump-after pass:x", USAGE, "--dump-after", "pass:x"),
    case("sim-dump-after-beyond", f"sim {TINY} --dump d.exr --dump-after level:7", USAGE, "--dump-after", "level 7"),
    case("sim-dump-after-without-dump", f"sim {TINY} --dump-after level:1", USAGE, "--dump-after", "--dump"),
    case("sim-trace-window-reversed", f"sim {TINY} --trace t.vcd --trace-window 5:1", USAGE, "--trace-window", "5:1"),
    case("sim-trace-window-too-long", f"sim {TINY} --trace t.vcd --trace-window 0:99999999999999999999", USAGE,
         "--trace-window", "99999999999999999999"),
    case("sim-view-scale-negative", f"sim {TINY} --view-scale -1", USAGE, "--view-scale", "-1"),
    case("sim-shadow-resolution-negative", "sim --width 8 --height 8 --shadow-resolution -4", USAGE,
         "--shadow-resolution", "-4"),
    case("sim-shadow-resolution-for-cpu-scene", f"sim --scene softshadow {TINY} --shadow-resolution 64", USAGE,
         "--shadow-resolution", "analytic"),
    case("sim-out-is-a-directory", f"sim {TINY} --out {{dir}}/a_dir", FAILURE, "--out", "a_dir", "is a directory"),
    case("sim-stats-missing-directory", f"sim {TINY} --stats nodir/s.json", FAILURE, "--stats", "nodir"),
    case("sim-trace-unwritable", f"sim {TINY} --trace /proc/t.vcd", FAILURE, "--trace", "/proc/t.vcd"),
    case("sim-chrome-trace-under-a-file", f"sim {TINY} --chrome-trace {{dir}}/a_file/t.json", FAILURE,
         "--chrome-trace", "a_file"),
    case("sim-hw-missing", f"sim {TINY} --hw {{dir}}/missing.json", FAILURE, "--hw", "missing.json", "cannot open"),
    case("sim-hw-directory", f"sim {TINY} --hw {{dir}}/a_dir", FAILURE, "--hw", "a_dir", "directory"),
    case("sim-hw-empty", f"sim {TINY} --hw {{dir}}/hw_empty.json", FAILURE, "--hw", "hw_empty.json", "not valid JSON"),
    case("sim-hw-truncated", f"sim {TINY} --hw {{dir}}/hw_trunc.json", FAILURE, "hw_trunc.json", "not valid JSON"),
    case("sim-hw-malformed", f"sim {TINY} --hw {{dir}}/hw_garbage.json", FAILURE, "hw_garbage.json", "not valid JSON"),
    case("sim-hw-number-overflow", f"sim {TINY} --hw {{dir}}/hw_overflow.json", FAILURE, "hw_overflow.json",
         "not valid JSON"),
    case("sim-hw-unknown-key", f"sim {TINY} --hw {{dir}}/hw_unknown.json", USAGE, "hw_unknown.json", "memroy",
         "unknown key"),
    case("sim-hw-unknown-nested-key", f"sim {TINY} --hw {{dir}}/hw_unknown_nested.json", USAGE, "memory.bankz",
         "unknown key"),
    case("sim-hw-out-of-range", f"sim {TINY} --hw {{dir}}/hw_range.json", USAGE, "hw_range.json", "memory.banks", "got 0"),
    case("sim-hw-negative", f"sim {TINY} --hw {{dir}}/hw_negative.json", USAGE, "refiner.compute_latency_cycles", "-3"),
    case("sim-hw-wrong-type", f"sim {TINY} --hw {{dir}}/hw_type.json", USAGE, "clock_mhz", "must be a number"),
    case("sim-hw-not-finite", f"sim {TINY} --hw {{dir}}/hw_nan.json", FAILURE, "hw_nan.json"),
    case("sim-hw-not-an-object", f"sim {TINY} --hw {{dir}}/hw_array.json", USAGE, "hw_array.json", "JSON object"),
    case("sim-hw-fixed-too-wide", f"sim {TINY} --hw {{dir}}/hw_fixed.json", USAGE, "word_format.integer_bits", "[1, 24]"),
    case("sim-hw-format-unknown", f"sim {TINY} --hw {{dir}}/hw_format.json", USAGE, "word_format.type", "fp8"),
    case("sim-hw-deeply-nested", f"sim {TINY} --hw {{dir}}/hw_deep.json", USAGE, "hw_deep.json", "clock_mhz"),
    case("sim-hw-huge", f"sim {TINY} --hw {{dir}}/hw_huge.json", USAGE, "hw_huge.json", "unknown key"),
    # --- inspect
    case("inspect-no-file", "inspect", USAGE, "file is required"),
    case("inspect-unknown-option", "inspect {dir}/dump.exr --bogus", USAGE, "--bogus"),
    case("inspect-missing", "inspect {dir}/missing.exr", FAILURE, "missing.exr", "does not exist"),
    case("inspect-directory", "inspect {dir}/a_dir", FAILURE, "a_dir"),
    case("inspect-empty", "inspect {dir}/empty.exr", FAILURE, "empty.exr", "not an OpenEXR file"),
    case("inspect-garbage", "inspect {dir}/garbage.exr", FAILURE, "garbage.exr", "not an OpenEXR file"),
    case("inspect-truncated-dump", "inspect {dir}/trunc_dump.exr", FAILURE, "trunc_dump.exr"),
    case("inspect-header-only-dump", "inspect {dir}/header_only_dump.exr", FAILURE, "header_only_dump.exr"),
    case("inspect-noisy-dump", "inspect {dir}/noisy_dump.exr", FAILURE, "noisy_dump.exr"),
    case("inspect-truncated-image", "inspect {dir}/trunc_img.exr", FAILURE, "trunc_img.exr"),
    case("inspect-image-not-a-dump", "inspect {dir}/img.exr", FAILURE, "img.exr", "not a hab level dump"),
    case("inspect-level-out-of-range", "inspect {dir}/dump.exr --level 9 --png x.png", USAGE, "--level", "9", "levels 0 to 2"),
    case("inspect-level-negative", "inspect {dir}/dump.exr --level -1 --png x.png", USAGE, "--level", "-1"),
    case("inspect-level-not-a-number", "inspect {dir}/dump.exr --level one --png x.png", USAGE, "--level", "one"),
    case("inspect-png-without-level", "inspect {dir}/dump.exr --png x.png", USAGE, "--png", "--level"),
    case("inspect-channel-unknown", "inspect {dir}/dump.exr --channel Q", USAGE, "--channel", "'Q'"),
    case("inspect-channel-d-plain", "inspect {dir}/dump.exr --level 1 --png p.png --channel D", USAGE, "--channel D",
         "no D"),
    case("inspect-channel-cone-plain", "inspect {dir}/dump.exr --level 1 --png p.png --channel cone", USAGE,
         "--channel cone", "no Z pyramid"),
    case("inspect-view-geometry-plain", "inspect {dir}/dump.exr --view geometry --png p.png", USAGE, "--view geometry",
         "no Z pyramid"),
    case("inspect-exposure-negative", "inspect {dir}/dump.exr --level 1 --png x.png --exposure -1", USAGE, "--exposure", "-1"),
    case("inspect-view-unknown", "inspect {dir}/dump.exr --view bogus --png x.png", USAGE, "--view", "bogus"),
    case("inspect-view-error-without-master", "inspect {dir}/dump.exr --view error --png x.png", USAGE, "--view", "--master"),
    case("inspect-view-master-garbage", "inspect {dir}/dump.exr --view error --master {dir}/garbage.exr --png x.png", FAILURE,
         "garbage.exr"),
    case("inspect-png-unwritable", "inspect {dir}/dump.exr --level 1 --png /proc/x.png", FAILURE, "--png", "/proc/x.png"),
    # --- view (bad arguments are found before any window opens)
    case("view-unknown-option", "view {dir}/dump.exr --bogus", USAGE, "--bogus"),
    case("view-missing", "view {dir}/missing.exr", FAILURE, "missing.exr", "does not exist"),
    case("view-garbage", "view {dir}/garbage.exr", FAILURE, "garbage.exr", "not an OpenEXR file"),
    case("view-truncated-dump", "view {dir}/trunc_dump.exr", FAILURE, "trunc_dump.exr"),
    case("view-view-unknown", "view {dir}/dump.exr --view bogus", USAGE, "--view", "bogus"),
    case("view-scale-negative", "view {dir}/dump.exr --scale -1", USAGE, "--scale", "-1"),
    case("view-level-out-of-range", "view {dir}/dump.exr --view level --level 9", USAGE, "--level", "9"),
    case("view-exposure-zero", "view {dir}/dump.exr --exposure 0", USAGE, "--exposure", "0"),
    case("view-frames-negative", "view {dir}/dump.exr --frames -1", USAGE, "--frames", "-1"),
    # --- scenes
    # --- config
    case("config-hw-missing", f"config --hw {{dir}}/missing.json", FAILURE, "--hw", "missing.json", "cannot open"),
    case("config-hw-directory", f"config --hw {{dir}}/a_dir", FAILURE, "--hw", "a_dir", "directory"),
    case("config-hw-malformed", f"config --hw {{dir}}/hw_garbage.json", FAILURE, "hw_garbage.json", "not valid JSON"),
    case("config-hash-and-markdown", "config --hash --markdown", USAGE, "--hash", "--markdown"),
    case("config-markdown-with-hw", f"config --markdown --hw {{dir}}/hw_garbage.json", USAGE, "--markdown", "--hw"),
    case("config-unknown-option", "config --bogus", USAGE, "--bogus"),
    case("scenes-unknown-option", "scenes --bogus", USAGE, "--bogus"),
    case("scenes-extra-argument", "scenes extra", USAGE, "extra", "not a scene file"),
    case("scenes-file-missing", "scenes nope.json", USAGE, "nope.json", "no such file"),
    # --- sweep
    case("sweep-no-file", "sweep", USAGE, "file"),
    case("sweep-missing", "sweep {dir}/missing.json", FAILURE, "missing.json", "cannot be read"),
    case("sweep-truncated", "sweep {dir}/sweep_trunc.json", USAGE, "sweep_trunc.json", "not valid JSON"),
    case("sweep-unknown-key", "sweep {dir}/sweep_unknown.json", USAGE, "sweep_unknown.json", "bogus", "unknown key"),
    # A bad value inside the grid: every run is checked as its command checks its options before
    # anything is rendered, so no master cache, results or progress file is made.
    case("sweep-spp-negative", "sweep {dir}/sweep_range.json", USAGE, "sweep_range.json", "run 0", "spp=-2",
         "--spp: must be a positive number"),
    case("sweep-scene-unknown", "sweep {dir}/sweep_scene.json", USAGE, "sweep_scene.json", "run 0", "scene=teapot",
         "--scene: unknown scene 'teapot'"),
    case("sweep-method-unknown", "sweep {dir}/sweep_method.json", USAGE, "sweep_method.json", "run 0", "method=magic",
         "--method: unknown method 'magic'"),
    case("sweep-shard-out-of-range", "sweep {dir}/sweep_ok.json --shard 3/2", USAGE, "--shard", "3/2"),
    case("sweep-shard-malformed", "sweep {dir}/sweep_ok.json --shard x", USAGE, "--shard", "x"),
    case("sweep-out-missing-directory", "sweep {dir}/sweep_ok.json --out nodir/r.json", FAILURE, "--out", "nodir"),
    # --- scene files (--scene FILE.json; the parser's own cases: tests/test_scene_file.cpp)
    case("scene-missing", "render --scene {dir}/scene_nope.json", USAGE, "--scene", "scene_nope.json"),
    case("scene-empty", "render --scene {dir}/scene_empty.json", USAGE, "--scene", "scene_empty.json"),
    case("scene-malformed", "render --scene {dir}/scene_garbage.json", USAGE, "scene_garbage.json", "line 1"),
    case("scene-truncated", "render --scene {dir}/scene_trunc.json", USAGE, "scene_trunc.json"),
    case("scene-huge", "render --scene {dir}/scene_huge.json", USAGE, "scene_huge.json", "bytes"),
    case("scene-unknown-key", "render --scene {dir}/scene_unknown_key.json", USAGE, "scene_unknown_key.json", "/bogus",
         "unknown key"),
    case("scene-out-of-range", "render --scene {dir}/scene_range.json", USAGE, "/camera/fov_degrees", "500"),
    case("scene-no-lights", "render --scene {dir}/scene_no_lights.json", USAGE, "/lights"),
    case("scene-missing-mesh", "render --scene {dir}/scene_missing_mesh.json", USAGE, "missing.obj"),
    case("scene-missing-texture", "render --scene {dir}/scene_missing_texture.json", USAGE, "missing.png"),
    case("scene-texture-not-an-image", "render --scene {dir}/scene_bad_texture.json", USAGE, "notpng.png"),
    case("scene-nan-vertex", "render --scene {dir}/scene_nan_vertex.json", USAGE, "nan.obj"),
    case("scene-no-faces", "render --scene {dir}/scene_no_faces.json", USAGE, "nofaces.obj"),
    case("scene-sim", "sim --scene {dir}/scene_unknown_key.json", USAGE, "scene_unknown_key.json", "/bogus"),
    case("scene-master", "master --scene {dir}/scene_range.json", USAGE, "/camera/fov_degrees"),
    # --- no Vulkan device (an ICD file that does not exist): a clear message, no file
    case("render-no-vulkan-device", "render --scene cornell --width 8 --height 8 --spp 2", FAILURE, "Vulkan",
         "no Vulkan 1.3 driver", env=NO_ICD),
    case("master-no-vulkan-device", "master --scene cornell --width 8 --height 8 --spp 2", FAILURE, "Vulkan", env=NO_ICD),
    case("sim-no-vulkan-device", "sim --scene cornell --width 8 --height 8 --spp 2", FAILURE, "Vulkan", env=NO_ICD),
    case("render-device-list-no-vulkan", "render --scene cornell --device list", FAILURE, "Vulkan", env=NO_ICD),
]


def listing(d):
    return sorted(str(p.relative_to(d)) for p in Path(d).rglob("*"))


def check_failure(run, c, inputs_dir, where):
    command = "hab" if not c.args or c.args[0].startswith("-") or c.args[0] == "paint" else f"hab {c.args[0]}"
    assert run.returncode == c.code, f"{where}: exit {run.returncode}, expected {c.code}\nstderr: {run.stderr}"
    assert run.returncode != 0
    assert f"{command}: error: " in run.stderr, run.stderr
    for part in c.parts:
        part = part.replace("{dir}", str(inputs_dir))
        assert part in run.stderr, f"{where}: {part!r} not in the message:\n{run.stderr}"
    assert "Traceback" not in run.stderr and "terminate called" not in run.stderr and "Sanitizer" not in run.stderr


def case_of(c):
    return c.values[0] if hasattr(c, "values") else c


@pytest.mark.parametrize("c", CASES, ids=[case_of(c).id for c in CASES])
def test_a_bad_input_fails_with_a_clear_message_and_leaves_nothing(tmp_path, inputs, c):
    before = listing(inputs)
    env = dict(os.environ)
    for k, v in c.env.items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = v
    args = [a.replace("{dir}", str(inputs)) for a in c.args]
    run = hab(args, tmp_path, env)
    check_failure(run, c, inputs, c.id)
    assert listing(tmp_path) == [], f"{c.id}: left {listing(tmp_path)} in the working directory"
    assert listing(inputs) == before, f"{c.id}: changed the inputs' directory: {set(listing(inputs)) ^ set(before)}"


def test_the_table_covers_every_command():
    commands = {case_of(c).args[0] for c in CASES if case_of(c).args}
    assert {"render", "master", "sim", "sweep", "inspect", "view", "scenes", "config"} <= commands
    assert len({case_of(c).id for c in CASES}) == len(CASES)


# --- a full disk: a 64 KiB tmpfs (root only; CI runs as root) ---------------------------------

@pytest.fixture
def full_disk(tmp_path):
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root (CI runs as root, where this test runs); as a user, "
                    "run it with sudo or in a container")
    mount_point = tmp_path / "full"
    mount_point.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount_point)], check=True)
    try:
        yield mount_point
    finally:
        subprocess.run(["umount", str(mount_point)], check=True)


BIG = ["--width", "200", "--height", "150", "--spp", "2"]
# (name, arguments, message parts, files that may stay: complete files written before the one
# that did not fit; each is checked to be whole)
FULL_DISK_CASES = [
    ("render-out", ["render", *BIG, "--out", "{full}/r.exr"], ["r.exr", "No space left on device"], []),
    ("render-dump", ["render", *BIG, "--out", "{full}/r.exr", "--dump", "{full}/d.exr"], ["No space left on device"], []),
    ("render-png", ["render", "--width", "400", "--height", "300", "--spp", "1", "--levels", "3",
                    "--out", "{full}/r.exr", "--png", "{full}/r.png"], ["{full}"], []),
    ("master-out", ["master", *BIG, "--out", "{full}/m.exr"], ["m.exr", "No space left on device"], []),
    # the statistics are written (and fit) before the image that does not: they stay, whole
    ("sim-out-and-stats", ["sim", "--scene", "softshadow", "--width", "100", "--height", "80", "--out", "{full}/s.exr", "--stats", "{full}/s.json"],
     ["s.exr", "No space left on device"], ["s.json"]),
    ("sim-trace", ["sim", "--width", "64", "--height", "48", "--out", "{full}/s.exr", "--trace", "{full}/t.vcd",
                   "--trace-window", "0:1000000"], ["t.vcd"], []),
    # "filled-": the disk is filled first, so that even files small enough to sit in a write
    # buffer until they are closed cannot be written (OpenEXR's destructors and stb ignore
    # those errors: hab checks the close)
    ("filled-sweep", ["sweep", "{inputs}/sweep_ok.json", "--out", "{full}/r.json", "--cache", "{full}/masters",
                      "--keep-images", "{full}/images"], ["{full}/masters"], ["r.json.progress.jsonl"]),
    ("filled-render-tiny", ["render", "--width", "4", "--height", "4", "--levels", "1", "--spp", "1", "--out", "{full}/r.exr"],
     ["r.exr"], []),
    # the image is written (to the working directory) before the dump that does not fit: it stays, whole
    ("filled-render-dump-tiny", ["render", "--width", "4", "--height", "4", "--levels", "1", "--spp", "1", "--out",
                                 "{full}/../r.exr", "--dump", "{full}/d.exr"], ["d.exr"], ["../r.exr"]),
    ("filled-master-tiny", ["master", "--width", "4", "--height", "4", "--spp", "1", "--out", "{full}/m.exr"], ["m.exr"], []),
    ("filled-inspect-png", ["inspect", "{inputs}/dump.exr", "--level", "1", "--png", "{full}/x.png"], ["x.png"], []),
    ("filled-sim-stats", ["sim", "--width", "8", "--height", "8", "--levels", "1", "--out", "{full}/s.exr", "--stats",
                          "{full}/s.json"], ["{full}/s."], []),
]


@pytest.mark.parametrize("name,args,parts,may_stay", FULL_DISK_CASES, ids=[c[0] for c in FULL_DISK_CASES])
def test_a_full_disk_fails_with_a_clear_message_and_leaves_no_partial_file(tmp_path, inputs, full_disk, name, args, parts,
                                                                           may_stay):
    if name == "filled-sweep":
        (full_disk / "masters").mkdir()
        (full_disk / "images").mkdir()
    if name.startswith("filled-"):
        fd = os.open(full_disk / "filler", os.O_WRONLY | os.O_CREAT)
        try:
            while os.write(fd, b"\0" * 512) > 0:
                pass
        except OSError:
            pass
        finally:
            os.close(fd)
        assert (full_disk / "filler").stat().st_size > 32 * 1024
    before = listing(full_disk)
    run = hab([a.replace("{full}", str(full_disk)).replace("{inputs}", str(inputs)) for a in args], tmp_path)
    assert run.returncode == FAILURE, f"exit {run.returncode}\n{run.stdout}\n{run.stderr}"
    assert ": error: " in run.stderr
    for part in parts:
        part = part.replace("{full}", str(full_disk))
        assert part in run.stderr, f"{part!r} not in:\n{run.stderr}"
    left = sorted(set(listing(full_disk)) - set(before))
    assert not any(".tmp-" in p for p in left), f"left temporary files {left} on the full disk"
    assert left == sorted(p for p in may_stay if not p.startswith("../")), f"left {left} on the full disk"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["full"] + [p[3:] for p in may_stay if p.startswith("../")])
    for p in may_stay:  # whole files: each reads back
        path = full_disk / p
        if p.endswith(".jsonl"):
            for line in path.read_text().splitlines():  # the progress file of a sweep, kept for resuming
                json.loads(line)
        elif p.endswith(".json"):
            json.loads(path.read_text())
        else:
            with OpenEXR.File(str(path)) as image:
                assert image.channels()["RGB"].pixels.shape[:2] == (4, 4)


def test_the_inputs_the_table_breaks_work_unbroken(tmp_path, inputs):
    """Controls: the good scene file, configuration, sweep and dump run, so each case above fails
    for the one thing it breaks."""
    default_config = Path(__file__).resolve().parent.parent / "hw_model" / "controller" / "default_config.json"
    for args in (["render", "--scene", str(inputs / "scene_ok.json"), "--width", "8", "--height", "8", "--spp", "2",
                  "--out", "scene.exr"],
                 ["sim", *TINY.split(), "--hw", str(default_config), "--out", "sim.exr"],
                 ["sweep", str(inputs / "sweep_ok.json"), "--out", "sweep.json"],
                 ["inspect", str(inputs / "dump.exr"), "--level", "1", "--png", "level.png", "--channel", "E"],
                 ["render", *TINY.split(), "--master", str(inputs / "img.exr"), "--out", "r.exr"]):
        run = hab(args, tmp_path)
        assert run.returncode == 0, f"{args}: {run.stderr}"
    assert {"scene.exr", "sim.exr", "sweep.json", "level.png", "r.exr"} <= {p.name for p in tmp_path.iterdir()}
