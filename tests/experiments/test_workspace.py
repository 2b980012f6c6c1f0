"""The workspace map: point-to-point moves from the design pose, per design where the spec still holds."""

import json

import numpy as np
import pytest

import arm_drake as ad
from arm_drake.experiments.parallel import default_executor
from arm_drake.experiments.workspace import (clear_caches, make_workspace_job, move_metrics, run_workspace,
                                             scheduled_node_plan, with_scheduled_nodes, workspace_offsets)
from arm_drake.systems.kinds.gain_scheduled import table_for

#: Six cells: q1 offsets -1.5, 1.5 and q2 offsets -1.2, 0.15, 1.5 (no null move).
SMALL = "workspace: {cells: [2, 3], q2_offsets_rad: [-1.2, 1.5], designs: [pole_placement, computed_torque]}"


@pytest.fixture(scope="module")
def small():
    return ad.run_experiment("workspace", ad.load_scenario(text=SMALL)).payload


def test_the_default_grid_has_at_least_fifty_targets_and_no_null_move():
    s = ad.default_scenario()
    d1, d2 = workspace_offsets(s)
    assert d1.size * d2.size >= 50
    assert np.all(np.abs(d1) > 0.1) and np.all(np.abs(d2) > 0.1)  # every cell moves both joints


def test_the_json_has_cells_with_targets_and_a_fraction_per_design(small):
    assert [d["name"] for d in small["designs"]] == ["pole_placement", "computed_torque"]
    assert len(small["cells"]) == 6
    q0 = np.array(small["model"]["x0"][:3])
    for i, c in enumerate(small["cells"]):
        assert c["index"] == i and set(c["designs"]) == set(c["metrics"]) == {"pole_placement", "computed_torque"}
        assert all(isinstance(v, bool) for v in c["designs"].values())
        assert c["target_q_rad"][2] == pytest.approx(q0[2])  # q3 held
    for d in small["designs"]:
        assert d["fraction_meeting_spec"] == sum(c["designs"][d["name"]] for c in small["cells"]) / 6


def test_computed_torque_meets_the_spec_everywhere_with_its_analytic_overshoot(small):
    s = ad.default_scenario()
    model = ad.linear_model(s, "drake", "equilibrium")
    ct = ad.controller_kind("computed_torque").design(model, ad.controller_kind("computed_torque").schema())
    # e'' + kd e' + kp e = 0 from e(0) = r: the step response of kp / (s^2 + kd s + kp), overshoot exp(-pi z/sqrt(1-z^2))
    zeta = ct.kd / (2 * np.sqrt(ct.kp))
    want = np.where(zeta < 1, 100 * np.exp(-np.pi * zeta / np.sqrt(np.maximum(1 - zeta ** 2, 1e-300))), 0.0)
    for c in small["cells"]:
        e = c["metrics"]["computed_torque"]
        assert c["designs"]["computed_torque"]
        moved = np.abs(np.subtract(c["target_q_rad"], small["model"]["x0"][:3])) > 0
        np.testing.assert_allclose(np.array(e["overshoot_pct"])[moved], want[moved], atol=2e-3)


def test_the_fixed_point_design_ends_off_target_and_more_so_on_larger_moves(small):
    pp = [(np.max(np.abs(np.subtract(c["target_q_rad"], small["model"]["x0"][:3]))),
           max(c["metrics"]["pole_placement"]["final_error_rad"])) for c in small["cells"]]
    assert small["designs"][0]["fraction_meeting_spec"] < small["designs"][1]["fraction_meeting_spec"]
    # the step experiments' 0.05 rad move against these: the gravity torque of the design pose, held everywhere
    near = ad.load_scenario(text="workspace: {cells: [2, 2], q1_offsets_rad: [-0.05, 0.05], "
                                 "q2_offsets_rad: [-0.05, 0.05], designs: [pole_placement]}")
    close = ad.run_experiment("workspace", near).payload
    assert close["designs"][0]["fraction_meeting_spec"] == 1.0
    worst_near = max(max(c["metrics"]["pole_placement"]["final_error_rad"]) for c in close["cells"])
    assert worst_near < 0.1 * min(err for _, err in pp)


def test_the_metrics_of_a_move_against_analytic_responses():
    t = np.linspace(0.0, 4.0, 2001)
    r = np.array([1.0, -0.5, 0.0])
    tau = 0.5
    y = np.outer(r, 1 - np.exp(-t / tau))  # first order, no overshoot
    m = move_metrics(t, y, r, (5.0, 3.0, 2.0))
    assert m["meets_spec"] and m["overshoot_pct"][:2] == [0.0, 0.0]
    # the band is 2 % of the largest |y - y(end)| (stepinfo's): e^(-t/tau) - e^(-8) = 0.02 (1 - e^(-8))
    ts = -tau * np.log(0.02 + 0.98 * np.exp(-4.0 / tau))
    np.testing.assert_allclose(m["settling_time_s"][:2], ts, atol=1e-4)
    slow = move_metrics(t, np.outer(r, 1 - np.exp(-t / 0.9)), r, (5.0, 3.0, 2.0))  # 3.52 s > 3 s
    assert not slow["meets_spec"]
    offset = move_metrics(t, 0.95 * y, r, (5.0, 3.0, 2.0))  # settles, but 5 % short of the target
    assert not offset["meets_spec"] and offset["final_error_rad"][0] == pytest.approx(0.05, abs=1e-3)


def test_inline_two_processes_and_dask_give_the_same_map():
    from distributed import Client, LocalCluster

    job = make_workspace_job(ad.load_scenario(text=SMALL))
    inline = run_workspace(job, executor=ad.InlineExecutor(), block=2)
    with default_executor(2) as ex:
        two = run_workspace(job, executor=ex, block=2)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        dask = run_workspace(job, executor=client.get_executor(), block=2)
    assert json.dumps(inline, sort_keys=True) == json.dumps(two, sort_keys=True) == json.dumps(dask, sort_keys=True)


#: Four moves of gain scheduling on a coarse table (9 poses a joint: a few dozen nodes).
SCHEDULED = ("design: {controller: !GainScheduled {poses_per_joint: [9, 9, 9]}}\n"
             "workspace: {cells: [2, 2], q1_offsets_rad: [-0.6, 0.6], q2_offsets_rad: [-0.6, 0.6], "
             "designs: [gain_scheduled]}")


def test_workers_start_from_the_gain_table_the_moves_need_and_map_what_inline_maps():
    job = make_workspace_job(ad.load_scenario(text=SCHEDULED))
    name, sf = job.designs[0]
    clear_caches()
    inline = run_workspace(job, executor=ad.InlineExecutor(), block=2)
    used = set(table_for(job.arm, sf.spec()).nodes())  # what the inline runs designed, each when first needed
    [(planned_for, planned)] = scheduled_node_plan(job)
    assert planned_for == name and used and used <= set(planned), sorted(used - set(planned))
    seeded = with_scheduled_nodes(job, executor=ad.InlineExecutor())
    assert dict(seeded.scheduled_nodes)[name].keys() == set(planned)
    clear_caches()
    again = run_workspace(seeded, executor=ad.InlineExecutor(), block=2)
    # the runs read the seeded table and designed no node of their own
    assert table_for(job.arm, sf.spec()).nodes().keys() == set(planned)
    clear_caches()  # forked workers start with no table of their parent's
    with default_executor(2) as ex:
        two = run_workspace(job, executor=ex, block=2)
    assert json.dumps(inline, sort_keys=True) == json.dumps(again, sort_keys=True) == json.dumps(two, sort_keys=True)


@pytest.mark.parametrize(("text", "message"), [
    ("workspace: {cells: [1, 8]}", r"workspace\.cells\[0\]: expected an integer >= 2 \(targets over the range\), got 1"),
    ("workspace: {cells: [200, 200]}", r"workspace\.cells: expected at most 10000 cells, got 200 x 200 = 40000"),
    ("workspace: {q1_offsets_rad: [1.0, -1.0]}", r"workspace\.q1_offsets_rad: expected lower < upper, got \[1\.0, -1\.0\]"),
    ("workspace: {q2_offsets_rad: [0.0]}", r"workspace\.q2_offsets_rad: expected a list of 2 offsets \[lower, upper\] rad"),
    ("workspace: {max_final_error_pct: 0}", r"workspace\.max_final_error_pct: expected a final error \[%\] > 0, got 0"),
    ("workspace: {designs: [nope]}", r"workspace\.designs\[0\]: expected one of pole_placement"),
    ("workspace: {block: 0}", r"workspace\.block: expected cells per block > 0, got 0"),
    ("workspace: {cells: [3, 5]}", r"workspace\.cells: the grid 3 x 5 over q1_offsets_rad \[-1\.5, 1\.5\] and "
                                   r"q2_offsets_rad \[-1\.5, 1\.5\] has a cell at the design pose itself, which is no move"),
])
def test_bad_workspace_sections_are_refused_naming_the_field(text, message):
    with pytest.raises(ad.ConfigError, match=message):
        ad.load_scenario(text=text)


def test_the_command_writes_a_heat_map_per_design_and_checks_its_options(tmp_path, capsys):
    from arm_drake.cli import main

    assert main(["experiment", "workspace", "--workers", "2", "--out", str(tmp_path), "--set", SMALL]) == 0
    table = capsys.readouterr().out
    assert "cells meeting spec" in table and "6/6" in table  # computed torque's row
    folder = tmp_path / "workspace"
    for name in ("pole_placement", "computed_torque"):
        assert (folder / f"workspace_map_{name}.png").stat().st_size > 10_000
    saved = json.loads((folder / "results.json").read_text())
    assert len(saved["cells"]) == 6 and saved["spec"]["max_final_error_pct"] == 2.0
    for argv, message in ((["experiment", "workspace", "--plant", "linear"],
                           "--plant: the workspace map moves the nonlinear arm far from its design pose"),
                          (["experiment", "workspace", "--scheduler", "nonsense://"],
                           "--scheduler: 'nonsense://' is not a network address a Dask scheduler listens on"),
                          (["experiment", "workspace", "--workers", "0"], "--workers: expected")):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith(f"arm-drake: error: {message}"), err


def test_the_map_honours_the_torque_limits_and_reports_command_and_applied_peaks(small):
    # without limits the arm gets what the law asks, in every cell
    for c in small["cells"]:
        for name, m in c["metrics"].items():
            assert m["peak_applied_Nm"] == m["peak_command_Nm"]
    free = {d["name"]: d for d in small["designs"]}["computed_torque"]
    assert free["effort_limits_Nm"] is None
    limits = [12.0, 8.0, 2.0]
    assert max(free["peak_command_Nm"]) > 12.0  # a 1.5 rad move asks more than the limits give
    text = SMALL.replace("designs: [pole_placement, computed_torque]", "designs: [computed_torque]")
    limited = ad.run_experiment("workspace", ad.load_scenario(text=[text, "arm: {effort_limits: [12, 8, 2]}"])).payload
    d = limited["designs"][0]
    assert d["effort_limits_Nm"] == limits
    for c in limited["cells"]:
        m = c["metrics"]["computed_torque"]
        if m["diverged"]:
            continue
        assert np.all(np.array(m["peak_applied_Nm"]) <= np.array(limits) + 1e-9)  # the Saturation held
    assert np.any(np.array(d["peak_command_Nm"]) > np.array(limits))  # and the law asked for more
    assert np.all(np.array(d["peak_applied_Nm"]) <= np.array(limits) + 1e-9)
