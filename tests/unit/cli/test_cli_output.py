"""Atomic writes, the quiet progress bar, the summary table and the plots."""

from __future__ import annotations

import io
from pathlib import Path

import pytest

from contourfollow.cli import output as cli_output
from contourfollow.evaluation import plotting
from contourfollow.scenarios import load
from contourfollow.scenarios.runner import run


def test_atomic_path_replaces_on_success_and_keeps_old_on_error(tmp_path: Path) -> None:
    final = tmp_path / "metrics.json"
    final.write_text("old")
    with pytest.raises(RuntimeError):
        with cli_output.atomic_path(final) as tmp:
            tmp.write_text("half")
            raise RuntimeError("disk full")
    assert final.read_text() == "old"
    with cli_output.atomic_path(final) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".json" and tmp != final
        tmp.write_text("new")
    assert final.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json"]


def test_progress_is_silent_off_a_terminal() -> None:
    stream = io.StringIO()
    with cli_output.Progress("x", delay_s=0.0, stream=stream) as progress:
        for i in range(11):
            progress(i / 10)
    assert stream.getvalue() == ""


def test_progress_draws_when_enabled() -> None:
    stream = io.StringIO()
    with cli_output.Progress("run", delay_s=0.0, stream=stream, enabled=True) as progress:
        progress(0.5)
    assert stream.getvalue() != ""


def test_plain_table_without_rich(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(cli_output, "_have_rich", lambda: False)
    stream = io.StringIO()
    cli_output.print_table("t", [("a", "1"), ("longer", "2")], stream)
    assert stream.getvalue() == "t\n  a       1\n  longer  2\n"


@pytest.fixture(scope="module")
def box_run():  # type: ignore[no-untyped-def]
    return run(load("box"), 0, duration_s=30)


def test_plot_run_writes_a_png(box_run, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    path = plotting.plot_run(box_run, tmp_path / "plot.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from PIL import Image

    with Image.open(path) as im:
        assert im.size[0] > 1000 and im.size[1] > 600


def test_animate_run_writes_a_gif_with_max_frames(box_run, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    path = plotting.animate_run(box_run, tmp_path / "a.gif", fps=5, max_frames=12)
    from PIL import Image

    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == 12


def test_missing_matplotlib_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    import builtins

    real_import = builtins.__import__

    def no_mpl(name: str, *args, **kwargs):  # type: ignore[no-untyped-def]
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_mpl)
    with pytest.raises(plotting.InputError, match=r"contourfollow\[plot\]"):
        plotting.require_matplotlib()
