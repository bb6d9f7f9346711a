"""hab sim's traces read by tools nobody here wrote: the VCD with pyvcd's tokenizer, the
Chrome trace with Python's json (the Trace Event Format Perfetto loads)."""
import json
import os
import subprocess
from pathlib import Path

import pytest
from vcd.reader import TokenKind, tokenize

HAB = os.environ.get("HAB_EXE")
UNITS = {"pass_scheduler", "renderer_port", "geometry_builder", "sample_accumulator", "refiner", "failsafe_requester",
         "scan_out", "pyramid_memory"}  # the geometry builder: the default hierarchy has the geometry criterion


def hab(*args, cwd, expect=0):
    assert HAB, "set HAB_EXE to the hab binary (ctest does)"
    result = subprocess.run([HAB, *args], cwd=cwd, capture_output=True, text=True, timeout=300)
    assert result.returncode == expect, f"hab {' '.join(args)}: {result.stderr}"
    return result


def sim(tmp_path, *extra):
    return hab("sim", "--width", "33", "--height", "17", "--levels", "3", "--spp", "4", "--out", "sim.exr",
               "--stats", "stats.json", *extra, cwd=tmp_path)


def read_vcd(path: Path):
    """Variables by name (scope.name -> (id, width)), and the changes as (time, id, value)."""
    variables, scopes, changes, time = {}, [], [], None
    timescale = None
    with open(path, "rb") as stream:
        for token in tokenize(stream):
            if token.kind is TokenKind.TIMESCALE:
                timescale = token.timescale
            elif token.kind is TokenKind.SCOPE:
                scopes.append(token.scope.ident)
            elif token.kind is TokenKind.UPSCOPE:
                scopes.pop()
            elif token.kind is TokenKind.VAR:
                variables[".".join(scopes + [token.var.reference])] = (token.var.id_code, token.var.size)
            elif token.kind is TokenKind.CHANGE_TIME:
                time = token.time_change
            elif token.kind is TokenKind.CHANGE_VECTOR:
                changes.append((time, token.vector_change.id_code, token.vector_change.value))
    return timescale, variables, changes


def test_vcd_holds_unit_states_and_link_occupancy_inside_the_window(tmp_path):
    sim(tmp_path, "--trace", "trace.vcd", "--trace-window", "100:5000")
    timescale, variables, changes = read_vcd(tmp_path / "trace.vcd")
    assert int(timescale.magnitude) == 1 and str(timescale.unit.value) == "ns"
    units = {name.split(".")[-1] for name in variables if name.startswith("controller.units.")}
    assert units == UNITS
    links = {name.split(".")[-1] for name in variables if name.startswith("controller.links.")}
    assert {"pass_requests", "fragments", "accumulator_memory_requests", "level_done"} <= links
    assert changes, "no value changes in the window"
    times = [t for t, _, _ in changes]
    assert min(times) == 100 and max(times) <= 5000
    assert times == sorted(times)

    stats = json.loads((tmp_path / "stats.json").read_text())
    capacity = {
        "fragments": stats["configuration"]["hardware"]["links"]["fragments"]["capacity"],
        "pass_requests": stats["configuration"]["hardware"]["links"]["pass_requests"]["capacity"],
    }
    ids = {name.split(".")[-1]: ident for name, (ident, _) in variables.items()}
    states_seen = set()
    for _, ident, value in changes:
        for unit in UNITS:
            if ident == ids[unit]:
                assert value in (0, 1, 2), f"{unit}: state {value}"
                states_seen.add(value)
        for link, cap in capacity.items():
            if ident == ids[link]:
                assert 0 <= value <= cap, f"{link}: occupancy {value} beyond capacity {cap}"
    assert 1 in states_seen  # something was busy


def test_chrome_trace_is_trace_event_json_inside_the_window(tmp_path):
    sim(tmp_path, "--chrome-trace", "trace.json", "--trace-window", "0:20000")
    trace = json.loads((tmp_path / "trace.json").read_text())
    events = trace["traceEvents"]
    names = {e["args"]["name"] for e in events if e["ph"] == "M"}
    assert names == UNITS
    spans = [e for e in events if e["ph"] == "X"]
    counters = [e for e in events if e["ph"] == "C"]
    assert spans and counters
    # 1000 MHz by default: one cycle is 1e-3 microseconds
    assert all(0 <= e["ts"] and e["ts"] + e["dur"] <= 20001 * 1e-3 + 1e-9 for e in spans)
    assert {e["name"] for e in spans} <= {"busy", "stalled"}


def test_no_trace_unless_asked_and_a_bad_window_is_a_usage_error(tmp_path):
    sim(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sim.exr", "stats.json"]
    result = hab("sim", "--trace", "t.vcd", "--trace-window", "9:3", "--out", "x.exr", cwd=tmp_path, expect=2)
    assert "--trace-window" in result.stderr
    assert not (tmp_path / "t.vcd").exists() and not (tmp_path / "x.exr").exists()
