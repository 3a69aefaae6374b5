"""--quiet prints nothing but errors: no progress and no warnings on the terminal, the warnings
still in summary.json "warnings"; without it the warnings are printed."""

from __future__ import annotations

import json

from runner import BOX_SCENE, run_cli, run_pmm

#: an option nothing reads: the run ends with a warning naming it (log and summary.json)
UNUSED = ["-hygiene_nobody_reads_this", "1"]


def _warnings(out) -> list[str]:
    return json.loads((out / "summary.json").read_text())["warnings"]


def test_quiet_prints_no_warning_and_summary_keeps_it(tmp_path):
    (tmp_path / "box.toml").write_text(BOX_SCENE)
    loud = run_cli(["box.toml", "--out", "loud", *UNUSED], tmp_path, timeout=60)
    assert loud.returncode == 0, loud.stderr
    assert any("warning" in ln and "hygiene_nobody_reads_this" in ln
               for ln in loud.stdout.splitlines()), loud.stdout
    quiet = run_cli(["box.toml", "--quiet", "--out", "quiet", *UNUSED], tmp_path, timeout=60)
    assert quiet.returncode == 0, quiet.stderr
    assert quiet.stdout == "" and quiet.stderr == "", (quiet.stdout, quiet.stderr)
    assert any("hygiene_nobody_reads_this" in w for w in _warnings(tmp_path / "quiet"))
    assert _warnings(tmp_path / "quiet") == _warnings(tmp_path / "loud")


def test_quiet_still_prints_the_error(tmp_path):
    """A run that fails says why on stderr, quiet or not (one line, exit 1)."""
    (tmp_path / "box.toml").write_text(BOX_SCENE)
    r = run_cli(["box.toml", "--quiet", "--out", "out", "-ksp_type", "cg", "-pc_type", "none",
                 "-ksp_max_it", "1"], tmp_path, timeout=60)
    assert r.returncode == 1, r.stderr
    assert r.stdout == ""
    assert r.stderr.startswith("pmm: error: run failed: ") and len(r.stderr.splitlines()) == 1
    assert "residual" in r.stderr


def test_quiet_on_two_ranks(tmp_path):
    (tmp_path / "box.toml").write_text(BOX_SCENE)
    r = run_pmm(["box.toml", "--quiet", "--out", "out", *UNUSED], tmp_path, ranks=2, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "pmm:" not in r.stdout + r.stderr, (r.stdout, r.stderr)
    assert any("hygiene_nobody_reads_this" in w for w in _warnings(tmp_path / "out"))
