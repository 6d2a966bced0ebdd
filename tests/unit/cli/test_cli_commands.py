"""`contourfollow list`, `check-gains` and `run` called in-process through ``main([...])``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from contourfollow.cli.main import COMMANDS, RecordingController, main
from contourfollow.controller.follower import ContourFollower
from contourfollow.controller.params import preset
from contourfollow.controller.saturation import analyse, scheduled_params
from contourfollow.errors import InputError
from contourfollow.scenarios import list_scenarios, load, runner


def test_list_prints_every_scenario_with_its_description(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["list"]) == 0
    out, err = capsys.readouterr()
    lines = out.splitlines()
    items = list_scenarios()
    assert len(lines) == len(items) >= 4
    for (name, description), line in zip(items, lines, strict=False):
        assert line.split()[0] == name
        assert description.splitlines()[0] in line
    assert err == ""


def test_check_gains_default_prints_the_numbers_of_analyse(capsys: pytest.CaptureFixture[str]) -> None:
    p = preset("default")
    w = scheduled_params(p).wall  # the gains the controller runs with at the preset's speed
    r = analyse(w, p.limits.omega_max_radps, p.v_mps)
    assert main(["check-gains"]) == 0
    out = capsys.readouterr().out
    assert "saturation-free: yes" in out
    assert f"heading term K: {r.heading_term_radps:.3f} rad/s" in out
    assert f"distance term k1 d_s v: {r.distance_term_radps:.3f} rad/s" in out
    assert f"admissible |theta_wall'|: {r.admissible_wall_rate_radps:.3f} rad/s" in out
    assert f"minimum wall radius: {r.min_wall_radius_m:.3f} m" in out
    assert f"natural frequency: {r.natural_frequency_radps:.3f} rad/s" in out
    assert f"damping ratio: {r.damping_ratio:.3f}" in out
    # the default gains scheduled to 0.2 m/s keep the distance term of 0.3 m/s: 1.0 - 0.35 - (1/0.09) * 0.105 * 0.3
    # = 0.3 rad/s left for the wall's turn rate, and the damping ratio of the design
    assert math.isclose(r.admissible_wall_rate_radps, 1.0 - 0.35 - 0.105 * 0.3 / 0.09, abs_tol=1e-9)
    assert math.isclose(r.damping_ratio, analyse(p.wall, 1.0, p.wall.v_design_mps).damping_ratio, rel_tol=1e-12)


@pytest.mark.parametrize(
    ("speed", "expected"),
    [
        # the scheduled gains leave 0.3 rad/s for the wall's turn rate at every speed: path radius v / 0.3
        ("0.3", "radius 0.600 m (round a smaller one the robot passes wide)"),  # 1.0 m
        ("0.2", "radius 0.267 m (round a smaller one the robot passes wide)"),  # 0.667 m
        ("0.01", "any radius"),  # 0.033 m, below d_des
    ],
)
def test_check_gains_names_the_smallest_round_object_followed_at_d_des(
    speed: str, expected: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["check-gains", "--speed", speed, "--distance", "0.4"]) == 0
    out = capsys.readouterr().out
    assert f"smallest round object at d_des 0.400 m: {expected}" in out


def test_check_gains_smallest_object_defaults_to_the_preset_distance(capsys: pytest.CaptureFixture[str]) -> None:
    p = preset("default")
    r = analyse(scheduled_params(p).wall, p.limits.omega_max_radps, p.v_mps)
    assert (p.v_mps, p.d_des_m) == (0.2, 0.5) and r.min_wall_radius_m == pytest.approx(0.2 / 0.3)
    assert main(["check-gains"]) == 0
    assert "smallest round object at d_des 0.500 m: radius 0.167 m" in capsys.readouterr().out


def test_check_gains_low_omega_max_is_not_saturation_free(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check-gains", "--omega-max", "0.4", "--speed", "0.5"]) == 0
    out = capsys.readouterr().out
    assert "saturation-free: no" in out
    assert "omega_max: 0.400 rad/s" in out and "speed v: 0.500 m/s" in out
    assert "minimum wall radius: inf" in out
    assert "smallest round object at d_des 0.500 m: none (no curvature admitted)" in out


def test_check_gains_paper_preset_uses_its_own_limits(capsys: pytest.CaptureFixture[str]) -> None:
    p = preset("paper-cf")
    r = analyse(p.wall, p.limits.omega_max_radps, p.v_mps)
    assert main(["check-gains", "--preset", "paper-cf"]) == 0
    out = capsys.readouterr().out
    assert f"omega_max: {p.limits.omega_max_radps:.3f} rad/s" in out
    assert f"admissible |theta_wall'|: {r.admissible_wall_rate_radps:.3f} rad/s" in out


def test_dispatch_table_has_the_contract_commands() -> None:
    assert {"demo", "list", "run", "check-gains"} <= set(COMMANDS)


def test_run_writes_outputs_and_summary(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    out_dir = tmp_path / "o"
    assert main(["run", "straight-wall", "--duration", "5", "--seed", "3", "--out", str(out_dir), "--no-plot"]) == 0
    stdout, stderr = capsys.readouterr()
    assert stderr == ""
    m = json.loads((out_dir / "metrics.json").read_text())
    assert m["scenario"] == "straight-wall" and m["seed"] == 3 and m["duration_s"] == 5.0
    # 5 s is within the settling time and short of the scenario's 150 s: the settled p95 fails; progress and the
    # whole-run criteria are not judged (the 5 s are all approach from 0.3 m off: no settled step, p95 0.296 m)
    assert m["acceptance"] == {
        "passed": False,
        "progress_judged": False,
        "failures": [
            "settled distance error p95 undefined: no settled sample "
            "(the robot never settled on a wall; limit 0.0200 m)"
        ],
        "criteria_failed": ["settled_p95_max_m"],
    }
    assert m["settled_fraction"] == 0.0 and m["distance_error_all_m"]["p95"] == pytest.approx(0.2960, abs=5e-5)
    assert (m["collisions"], m["collisions_robot_moving"], m["collisions_robot_stopped"]) == (0, 0, 0)
    rows = (out_dir / "trace.csv").read_text().splitlines()
    assert len(rows) == 1 + 50
    assert not (out_dir / "plot.png").exists()
    assert not list(out_dir.glob(".*tmp*")), "no temporary files left behind"
    # long output paths are folded over several table lines: compare without blanks and cell borders
    flat = "".join(ch for ch in stdout if not ch.isspace() and ch not in "│┃")
    for text in (
        "straight-wall",
        "min clearance",
        "settled error",
        "saturated steps",
        "path length",
        "acceptance",
        "FAILED: settled distance error p95 undefined",
        "(progress and whole-run criteria not judged: --duration)",
        "collided no (0 collisions: 0 robot moving, 0 robot stopped)",
        "settled share 0.00 % of steps (0 of 50)",
        "metrics.json",
        "trace.csv",
        str(out_dir / "metrics.json"),
    ):
        assert text.replace(" ", "") in flat


def test_run_overrides_reach_the_controller(tmp_path) -> None:
    out_dir = tmp_path / "o"
    args = [
        "run",
        "straight-wall",
        "--duration",
        "3",
        "--out",
        str(out_dir),
        "--no-plot",
        "--distance",
        "0.6",
        "--speed",
        "0.3",
        "--side",
        "right",
        "--start",
        "1,1.2,0",
    ]
    assert main(args) == 0
    trace = np.genfromtxt(out_dir / "trace.csv", delimiter=",", names=True)
    assert trace["x_true_m"][0] == pytest.approx(1.0) and trace["y_true_m"][0] == pytest.approx(1.2)
    assert np.nanmax(trace["v_cmd_mps"]) == pytest.approx(0.3, abs=1e-6)


def test_start_auto_overrides_the_scenario_start(tmp_path) -> None:
    out_dir = tmp_path / "o"
    assert main(["run", "straight-wall", "--duration", "1", "--out", str(out_dir), "--no-plot", "--start", "auto"]) == 0
    trace = np.genfromtxt(out_dir / "trace.csv", delimiter=",", names=True)
    sc = load("straight-wall")
    assert (trace["x_true_m"][0], trace["y_true_m"][0]) != pytest.approx((sc.start.x_m, sc.start.y_m))


def test_parameter_overrides_apply_after_the_preset_and_before_the_speed() -> None:
    sc = load("straight-wall")
    p = runner.controller_params(
        sc, preset_name="paper-cf", speed_mps=0.25, params={"turn": {"k_theta_per_rad": 7.5}, "v_mps": 0.1}
    )
    assert (p.turn.k_theta_per_rad, p.turn.K_theta_radps, p.v_mps) == (7.5, 0.25, 0.25)  # K of paper-cf kept
    assert p.wall == runner.controller_params(sc, preset_name="paper-cf").wall
    with pytest.raises(InputError, match="unknown key 'trun' in .*parameter overrides"):
        runner.controller_params(sc, params={"trun": {}})


def test_recording_controller_records_and_changes_nothing() -> None:
    sc = load("straight-wall")
    params = runner.controller_params(sc)
    rec = RecordingController(ContourFollower(params))
    with_rec = runner.run(sc, 1, duration_s=4, controller=rec)
    plain = runner.run(sc, 1, duration_s=4)
    assert len(rec.steps) == plain.result.n_steps == 40
    assert with_rec.metrics.to_json() == plain.metrics.to_json()
    np.testing.assert_array_equal(with_rec.result.omega_cmd_radps, plain.result.omega_cmd_radps)
    np.testing.assert_array_equal([s.cmd.omega_radps for s in rec.steps], plain.result.omega_cmd_radps)
    np.testing.assert_array_equal([s.odom_pose.x_m for s in rec.steps], plain.result.pose_odom[:, 0])
    assert [s.t_s for s in rec.steps] == pytest.approx(plain.result.t_s.tolist())
    assert json.loads(rec.steps[-1].status_json)["mode"] in ("wall_following", "reorientation", "circle")


def test_run_map_yaml_with_extra_fields_warns_on_stderr_and_runs(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    from contourfollow.sim.grid import shipped_map

    src = shipped_map("willow")
    text = src.read_text().replace("image: ", f"image: {src.parent}/") + "image_format: pgm\n"
    path = tmp_path / "willow-extra.yaml"
    path.write_text(text)
    assert main(["run", str(path), "--duration", "1", "--no-plot", "--out", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err
    assert "contourfollow: warning:" in err and "ignored unknown field 'image_format'" in err
    assert (tmp_path / "out" / "metrics.json").is_file()
