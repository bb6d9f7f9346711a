"""The before/after comparison of refactors, kept as a test: tools/compare_outputs's fixed set of
runs on the analytic scenes (`--cpu-only`: images, per-level dumps, PNGs, statistics, traces) and
its hardware configurations (`hab config --hw` on every file of tests/data/configs, valid and
refused) must give the SHA-256 recorded in tests/reference_outputs.json.

A change that is meant to change an output regenerates the file and says so in its commit:
    tools/compare_outputs run build/hab DIR --cpu-only
    tools/compare_outputs hashes DIR > tests/reference_outputs.json
"""
import json
import os
import subprocess
import sys
from pathlib import Path

TOP = Path(__file__).resolve().parent.parent
HAB = os.environ["HAB_EXE"]


def test_outputs_match_the_recorded_hashes(tmp_path):
    tool = TOP / "tools" / "compare_outputs"
    subprocess.run([sys.executable, str(tool), "run", HAB, str(tmp_path), "--cpu-only"], check=True, timeout=1200)
    got = json.loads(subprocess.run([sys.executable, str(tool), "hashes", str(tmp_path)], check=True,
                                    capture_output=True, text=True).stdout)
    want = json.loads((TOP / "tests" / "reference_outputs.json").read_text())
    assert len(want) > 50  # the runs' files and every configuration
    missing = sorted(set(want) - set(got))
    extra = sorted(set(got) - set(want))
    changed = sorted(name for name in set(want) & set(got) if want[name] != got[name])
    assert not (missing or extra or changed), f"missing {missing}, not recorded {extra}, changed {changed}"


def test_every_configuration_file_is_compared():
    configs = sorted(p.stem for p in (TOP / "tests" / "data" / "configs").glob("*.json"))
    want = json.loads((TOP / "tests" / "reference_outputs.json").read_text())
    assert [name[len("configs/"):-len(".txt")] for name in sorted(want) if name.startswith("configs/")] == configs
    # Both kinds are there: resolved configurations and refusals.
    assert {"default", "hbm", "sram", "unknown_mem", "not_json", "dram_flat"} <= set(configs)
