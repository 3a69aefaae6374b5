"""scripts/bench_memory.py --timeline: resident size and peak at the entry and exit of the
static step's functions and of each linear solver set-up and solve, the phases' peaks kept
right (a timeline point is a phase boundary too). Run in a fresh process: the timeline wraps
pmm's functions for the rest of the process."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "bench_memory.py"


def test_timeline_of_the_cracked_column(tmp_path):
    out = tmp_path / "r.json"
    done = subprocess.run([sys.executable, str(SCRIPT), "--pieces", "2000", "--crack",
                           "--timeline", "--json", str(out)], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "timeline (MiB" in done.stdout
    r = json.loads(out.read_text())
    rank = r["per_rank"][0]
    names = [p[0] for p in rank["timeline"]]
    # a solve per open-close iteration, two steps around the event: set-ups inside solves
    setups = names.count("> KSP set-up")
    assert setups >= 2 and setups == names.count("< solve") == names.count("> solve_static")
    assert names.count("> stage._solve") == 2 and names.count("> stage._discretize") == 2
    assert all(peak >= rss - 0.5 for _, rss, peak in rank["timeline"])
    assert rank["peak"] >= max(peak for _, _, peak in rank["timeline"])
    assert max(rank["phases"].values()) >= max(peak for _, _, peak in rank["timeline"]) - 0.5
