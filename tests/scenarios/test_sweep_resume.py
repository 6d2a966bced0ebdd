"""`contourfollow sweep` interrupted (SIGINT, SIGKILL) and resumed: every run recorded exactly once; Dask too."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from contourfollow.cli.main import main
from contourfollow.evaluation.sweep import campaign

# long enough that the sweep cannot finish between the third recorded run and the signal (the compiled controller
# makes a run take tens of milliseconds once the workers have compiled it)
CAMPAIGN = """name: tiny
scenarios: [straight-wall]
seeds: 40
duration_s: 20
faults:
  dropout: {default: 0.1, ladder: [0.3]}
  latency: 0.1
"""


def _keys(db: Path) -> list[str]:
    try:
        with sqlite3.connect(db) as con:
            return [r[0] for r in con.execute("SELECT key FROM runs")]
    except sqlite3.OperationalError:  # the file exists but its table is not made yet
        return []


def _count_while_running(db: Path) -> int:
    """Runs recorded so far; 0 while the sweep has opened the file but not yet made its table."""
    try:
        return len(_keys(db))
    except sqlite3.OperationalError:
        return 0


def _gone(pgid: int, within_s: float = 15.0) -> bool:
    end = time.monotonic() + within_s
    while time.monotonic() < end:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    return False


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL])
def test_interrupted_sweep_resumes_with_every_run_recorded_once(tmp_path: Path, sig: signal.Signals) -> None:
    yaml_path = tmp_path / "tiny.yaml"
    yaml_path.write_text(CAMPAIGN)
    expected = {s.key for s in campaign.expand(campaign.load(yaml_path))}
    assert len(expected) == 4 * 40
    out = tmp_path / "out"
    db = out / "results.sqlite"
    cmd = [
        sys.executable,
        "-m",
        "contourfollow.cli.main",
        "sweep",
        str(yaml_path),
        "--out",
        str(out),
        "--workers",
        "2",
        "--no-plot",
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline and proc.poll() is None:
            if db.exists() and _count_while_running(db) >= 3:
                break
            time.sleep(0.05)
        assert proc.poll() is None, f"the sweep ended before it could be killed: {proc.communicate()}"
        proc.send_signal(sig)  # the parent only: workers must stop or exit by themselves
        _, err = proc.communicate(timeout=60)
        assert _gone(proc.pid), "worker processes outlived the killed sweep"
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    if sig == signal.SIGINT:
        assert proc.returncode == 130 and "interrupted" in err
    else:
        assert proc.returncode == -signal.SIGKILL
    first = _keys(db)
    assert 3 <= len(first) < len(expected) and len(set(first)) == len(first)
    # a second start without --resume refuses to mix campaigns
    assert main(["sweep", str(yaml_path), "--out", str(out), "--workers", "1", "--no-plot"]) == 2
    assert main(["sweep", str(yaml_path), "--out", str(out), "--workers", "1", "--no-plot", "--resume"]) == 0
    final = _keys(db)
    assert len(final) == len(expected) and set(final) == expected
    assert set(first) <= set(final)
    # a third start has nothing left to do
    assert main(["sweep", str(yaml_path), "--out", str(out), "--workers", "1", "--no-plot", "--resume"]) == 0
    assert len(_keys(db)) == len(expected)


def test_sweep_on_a_dask_local_cluster(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    distributed = pytest.importorskip("distributed", reason="dask.distributed (the 'sweep' extra) is not installed")
    yaml_path = tmp_path / "tiny.yaml"
    yaml_path.write_text(CAMPAIGN.replace("seeds: 40", "seeds: 2"))
    out = tmp_path / "dask"
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, host="127.0.0.1", protocol="tcp", dashboard_address=None
    ) as cluster:
        code = main(
            [
                "sweep",
                str(yaml_path),
                "--out",
                str(out),
                "--scheduler",
                cluster.scheduler_address,
                "--report",
                str(tmp_path / "R.md"),
            ]
        )
    assert code == 0
    keys = _keys(out / "results.sqlite")
    assert len(keys) == len(set(keys)) == 4 * 2
    text = capsys.readouterr().out
    assert "contourfollow sweep: tiny (8 runs)" in text and "dropout" in text
    assert sorted(p.name for p in out.glob("sweep-*.png")) == [
        "sweep-broke_rate.png",
        "sweep-collision_rate.png",
        "sweep-completion_rate.png",
        "sweep-p95_median_mm.png",
    ]
    report = (tmp_path / "R.md").read_text()
    assert "## Where each fault starts to break" in report and "| dropout | 0.3 | 2 |" in report


def test_sweep_bad_input_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from contourfollow.evaluation.sweep import execute

    monkeypatch.setattr(execute, "CONNECT_TIMEOUT_S", 1.0)
    p = tmp_path / "c.yaml"
    p.write_text("scenarios: [box]\nfaults: {latncy: 0.1}\n")
    assert main(["sweep", str(p), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "did you mean 'latency'" in err
    assert main(["sweep", str(tmp_path / "missing.yaml")]) == 2
    assert main(["sweep", str(p).replace("c.yaml", "x.yaml"), "--workers", "0"]) == 2
    p.write_text("scenarios: [box]\nseeds: 1\n")
    assert main(["sweep", str(p), "--workers", "0"]) == 2
    assert "--workers must be >= 1" in capsys.readouterr().err
    assert main(["sweep", str(p), "--scheduler", "tcp://127.0.0.1:9", "--out", str(tmp_path / "o2"), "--no-plot"]) == 2
    assert "cannot connect to the Dask scheduler" in capsys.readouterr().err
