"""The Python API keeps the CLI's promise: a result, or one line of the ArmDrakeError family.

Never Drake's assertion (pydrake raises it as ``SystemExit``, which passes ``except Exception``), never a
bare ``TypeError`` or ``ZeroDivisionError``, never a silent wrong result (NaN angles, a negative rise time,
a delay longer than the run reported as settled).
"""

import inspect
import math
import subprocess
import sys

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

import arm_drake as ad
from arm_drake.boundary import guarded

NAN = math.nan


@pytest.fixture(scope="module")
def parts(cfg):
    model = ad.linear_model(cfg, "eq15", "report")
    sf = ad.design_controller(model, cfg.design).sf
    cd = ad.MakeClosedLoopDiagram(model, sf, plant="linear")
    return model, sf, cd


def _builder_port():
    from pydrake.systems.primitives import ConstantVectorSource

    builder = DiagramBuilder()
    return builder, builder.AddSystem(ConstantVectorSource(np.zeros(3))).get_output_port()


def sampled(**fields):
    return ad.Implementation(**{"sample_period_s": 0.01, **fields})


# (what, call(model, sf, cd), match): each was Drake's abort, a bare Python error or a silent wrong result
HOSTILE = [
    ("NaN torque limits", lambda m, sf, cd: ad.MakeClosedLoopDiagram(m, sf, plant="linear", torque_limits=[NAN, 1, 1]),
     r"AddTorqueSaturation\(limits\): expected 3 torque limits \[N m\] > 0"),
    ("negative torque limits", lambda m, sf, cd: ad.AddTorqueSaturation(*_builder_port(), [-1, 1, 1]),
     r"AddTorqueSaturation\(limits\): expected 3 torque limits"),
    ("negative logger period", lambda m, sf, cd: ad.MakeClosedLoopDiagram(m, sf, plant="linear", loggers=-0.01),
     r"AddLoggers\(period\): expected a publish period \[s\] > 0, got -0.01"),
    ("negative t_final", lambda m, sf, cd: ad.run_step(cd, 1, 0.1, -1.0),
     r"run_reference\(t_final\): expected a horizon \[s\] > 0, got -1.0"),
    ("NaN t_final", lambda m, sf, cd: ad.run_step(cd, 1, 0.1, NAN), r"run_step\(t_final\): expected a finite number"),
    ("negative log period", lambda m, sf, cd: ad.run_step(cd, 1, 0.1, 1.0, log_period=-1e-3),
     r"run_reference\(log_period\): expected a logging period \[s\] > 0"),
    ("a log period longer than the run", lambda m, sf, cd: ad.run_step(cd, 1, 0.1, 1.0, log_period=2.0),
     r"run_reference\(log_period\): expected a period of at most t_final = 1 s"),
    ("negative tracking horizon", lambda m, sf, cd: ad.run_tracking(cd, None, -1.0),
     r"run_tracking\(t_final\): expected a horizon \[s\] > 0"),
    ("negative sample period", lambda m, sf, cd: ad.MakeClosedLoopDiagram(
        m, sf, plant="linear", implementation=sampled(sample_period_s=-0.001)),
     r"implementation.sample_period_s: expected a sample period \[s\] > 0, got -0.001"),
    ("negative delay (a negative discrete-state size)", lambda m, sf, cd: ad.MakeClosedLoopDiagram(
        m, sf, plant="linear", implementation=sampled(delay_samples=-2)),
     r"implementation.delay_samples: expected a whole number of samples >= 0, got -2"),
    ("negative delay in the sampled loop's matrix", lambda m, sf, cd: ad.sampled_loop_matrix(
        m, sf.K, T=0.01, velocity_source="ideal", delay_samples=-1),
     r"sampled_loop_matrix\(delay_samples\): expected a whole number of samples >= 0, got -1"),
    ("unknown velocity source (ran as ideal)", lambda m, sf, cd: ad.MakeClosedLoopDiagram(
        m, sf, plant="linear", implementation=sampled(velocity_source="tachometer")),
     r"implementation.velocity_source: expected one of ideal, difference, observer, got 'tachometer'"),
    ("unknown velocity source in the matrix", lambda m, sf, cd: ad.sampled_loop_matrix(
        m, sf.K, T=0.01, velocity_source="tachometer"), r"sampled_loop_matrix\(velocity_source\): expected one of"),
    ("a wrongly shaped gain in the matrix", lambda m, sf, cd: ad.sampled_loop_matrix(
        m, np.ones((2, 6)), T=0.01, velocity_source="ideal"), r"sampled_loop_matrix\(K\): expected an array of "
     r"shape \(3, 6\)"),
    ("negative period to the discrete gain", lambda m, sf, cd: ad.sampled_design(m, sf, T=-0.01, gain="discrete"),
     r"sampled_design\(T\): expected a sample period \[s\] > 0, got -0.01"),
    ("negative period to the zero-order hold", lambda m, sf, cd: ad.zoh_model(m.A, m.B, -0.01),
     r"zoh_model\(T\): expected a sample period \[s\] > 0, got -0.01"),
    ("negative period to the discrete observer", lambda m, sf, cd: ad.discrete_observer_gain(m, -np.ones(6), 0.0),
     r"discrete_observer_gain\(T\): expected a sample period \[s\] > 0, got 0.0"),
    ("a trajectory of negative duration (Drake's epsilon abort)", lambda m, sf, cd: ad.quintic_trajectory(
        [[0, 0, 0], [1, 1, 1]], -1.0), r"quintic_trajectory\(duration_s\): expected a segment of 0.001 to 5000 s"),
    ("a 1e-200 s segment", lambda m, sf, cd: ad.quintic_trajectory([[0, 0, 0], [1, 1, 1]], 1e-200),
     r"quintic_trajectory\(duration_s\)"),
    ("a waypoint with NaN", lambda m, sf, cd: ad.quintic_trajectory([[0, 0, NAN], [1, 1, 1]], 1.0),
     r"trajectory.waypoints_rad: expected waypoints of 3 finite angles"),
    ("a model's A that is not square", lambda m, sf, cd: ad.analyze(np.ones((6, 5)), m.B, m.C),
     r"analyze\(A\): expected a square matrix, got shape \(6, 5\)"),
    ("mismatched B", lambda m, sf, cd: ad.place_gain(m.A, np.ones((5, 3)), -np.arange(1, 7)),
     r"place_gain\(B\): expected an array of shape \(6, k\) of finite numbers, 6 rows as A, got shape \(5, 3\)"),
    ("mismatched C", lambda m, sf, cd: ad.design_state_feedback(m.A, m.B, np.ones((3, 4)), -np.arange(1, 7)),
     r"design_state_feedback\(C\): expected an array of shape \(k, 6\)"),
    ("mismatched exact-step targets", lambda m, sf, cd: ad.exact_step_metrics(
        m.A - m.B @ sf.K, m.B @ sf.G, m.C, targets=np.eye(2)), r"exact_step_metrics\(targets\): expected an array "
     r"of shape \(3, 3\)"),
    ("mismatched Kalman model", lambda m, sf, cd: ad.kalman_gain(m.A, m.B[:4], m.C, process_intensity=[1, 1, 1],
                                                                 measurement_intensity=[1, 1, 1]),
     r"kalman_gain\(B\): expected an array of shape \(6, k\)"),
    ("None where a design is expected", lambda m, sf, cd: ad.MakeClosedLoopDiagram(m, None, plant="linear"),
     r"MakeClosedLoopDiagram\(design\): expected a StateFeedbackDesign"),
    ("None where a model is expected", lambda m, sf, cd: ad.MakeClosedLoopDiagram(None, sf, plant="linear"),
     r"MakeClosedLoopDiagram\(model\): expected a LinearModel"),
    ("a section where a design is expected", lambda m, sf, cd: ad.design_controller(m, ad.default_scenario().arm),
     r"design_controller\(design\): expected a Design section \(scenario.design\), got Arm"),
    ("None as poles' design", lambda m, sf, cd: ad.closed_loop_poles(m, None),
     r"closed_loop_poles\(sf\): expected a StateFeedbackDesign, got NoneType"),
    ("a reference of the wrong size", lambda m, sf, cd: ad.run_reference(cd, [0.1, 0.2], 1.0),
     r"run_reference\(r\): expected an array of shape \(3,\) of 3 finite reference angles \[rad\], got shape \(2,\)"),
    ("an initial offset of the wrong size", lambda m, sf, cd: ad.run_step(cd, 1, 0.1, 1.0, x_initial_offset=[1, 2]),
     r"run_reference\(x_initial_offset\): expected an array of shape \(6,\)"),
    ("a bool where an input index is meant", lambda m, sf, cd: ad.run_step(cd, True, 0.1, 1.0),
     r"run_step\(input_index\): expected an integer, got True"),
    ("a string amplitude", lambda m, sf, cd: ad.run_step(cd, 1, "0.1", 1.0),
     r"run_step\(amplitude\): expected a number, got '0.1'"),
    ("an unknown keyword", lambda m, sf, cd: ad.run_step(cd, 1, 0.1, 1.0, t_end=2.0),
     r"run_step: got an unexpected keyword argument 't_end'"),
    ("a plain Drake diagram", lambda m, sf, cd: ad.run_step(cd.diagram, 1, 0.1, 1.0),
     r"diagram: expected a ControlDiagram"),
    ("an inverse kinematics of a NaN target (returned NaN angles)", lambda m, sf, cd: ad.inverse_kinematics(
        [NAN, 0.3, 0.0], [0.5, 0.4, 0.2]), r"trajectory.end_effector_targets_m: expected a target .* non-finite"),
    ("an inverse kinematics of two coordinates", lambda m, sf, cd: ad.inverse_kinematics([0.5, 0.3], [0.5, 0.4, 0.2]),
     r"expected an array of shape \(3,\)"),
    ("a forward kinematics of None (returned NaN)", lambda m, sf, cd: ad.forward_kinematics(None, [0.5, 0.4, 0.2]),
     r"forward_kinematics\(q\): expected an array of shape \(3,\) of 3 finite joint angles \[rad\], got None"),
    ("negative link lengths", lambda m, sf, cd: ad.forward_kinematics([0, 0, 0], [0.5, -0.4, 0.2]),
     r"forward_kinematics\(lengths\): expected 3 link lengths \[m\] > 0"),
    ("decreasing times (a negative rise time)", lambda m, sf, cd: ad.step_metrics([3.0, 2.0, 1.0, 0.0],
                                                                                  [0.0, 0.5, 1.0, 1.0]),
     r"step_metrics\(t\): expected finite, strictly increasing times"),
    ("repeated times", lambda m, sf, cd: ad.step_metrics([0.0, 1.0, 1.0, 2.0], [0.0, 0.5, 1.0, 1.0]),
     r"step_metrics\(t\): expected finite, strictly increasing times"),
    ("a negative difference period", lambda m, sf, cd: ad.AddBackwardDifference(*_builder_port(), -0.01),
     r"AddBackwardDifference\(period\): expected a sample period \[s\] > 0, got -0.01"),
    ("a noise of negative period", lambda m, sf, cd: ad.MeasurementNoise([1e-6] * 3, -1e-3),
     r"MeasurementNoise\(sample_period_s\): expected a period \[s\] > 0"),
    ("a noise of negative intensity", lambda m, sf, cd: ad.AddWhiteNoiseSource(DiagramBuilder(), [-1.0], 1e-3, "w"),
     r"AddWhiteNoiseSource\(w: intensity\): expected intensities >= 0"),
    ("a zero-resolution encoder", lambda m, sf, cd: ad.EncoderQuantizer([0.0, 1e-3, 1e-3]),
     r"EncoderQuantizer\(resolution_rad\): expected 3 resolutions \[rad\] > 0"),
]


@pytest.mark.parametrize("what, call, match", HOSTILE, ids=[h[0] for h in HOSTILE])
def test_hostile_arguments_are_one_line_naming_the_argument(parts, what, call, match):
    with pytest.raises(ad.ArmDrakeError, match=match) as info:
        call(*parts)
    assert "\n" not in str(info.value)


def test_a_delay_as_long_as_the_run_is_refused_not_reported_settled(cfg):
    # 50 samples of 0.02 s hold the arm still for the whole 1 s run: its "response" was the operating point,
    # which reads as settled
    model = ad.linear_model(cfg, "eq15", "report")
    sf = ad.design_controller(model, cfg.design).sf
    cd = ad.MakeClosedLoopDiagram(model, sf, plant="linear", implementation=sampled(sample_period_s=0.02,
                                                                                    delay_samples=50))
    with pytest.raises(ad.ArmDrakeError, match=r"run_reference\(t_final\): the controller's delay of 1 s is as long "
                                               r"as the run \(1 s\); expected a longer run"):
        ad.run_step(cd, 1, 0.1, 1.0)
    assert cd.delay_s == pytest.approx(1.0)


def test_sweep_and_map_sizes_are_counts(cfg):
    job = ad.make_job(cfg)
    with ad.InlineExecutor() as ex:
        with pytest.raises(ad.ArmDrakeError, match=r"run_sweep\(samples\): expected a number of samples >= 1"):
            ad.run_sweep(job, 0, block=1, executor=ex)
        with pytest.raises(ad.ArmDrakeError, match=r"run_sweep\(block\): expected samples per block >= 1"):
            ad.run_sweep(job, 2, block=0, executor=ex)
        with pytest.raises(ad.ArmDrakeError, match=r"run_workspace\(job\): expected a WorkspaceJob"):
            ad.run_workspace(job, executor=ex, block=1)
    with pytest.raises(ad.ArmDrakeError, match=r"evaluate_block\(ks\): expected sample indices >= 0, at least one"):
        ad.evaluate_block(job, [])


def test_drakes_assertion_becomes_one_line_of_the_family():
    # the boundary's second line, met by a function with no check of its own: pydrake raises the failed
    # condition as SystemExit, which `except Exception` does not catch
    from pydrake.systems.primitives import Saturation

    def unchecked(low, high):
        return Saturation(np.asarray(low, float), np.asarray(high, float))

    with pytest.raises(SystemExit):
        unchecked([1.0], [0.0])
    with pytest.raises(ad.ArgumentError, match=r"^unchecked: Drake refused the arguments: Failure at .*saturation"):
        guarded(unchecked, "unchecked")([1.0], [0.0])


def test_a_bare_python_error_becomes_one_line_naming_the_function():
    def divide(x):
        return 1 / x

    with pytest.raises(ad.ArgumentError, match=r"^divide: cannot be done with the arguments given "
                                               r"\(ZeroDivisionError: division by zero\); expected the arguments "
                                               r"its docstring lists$"):
        guarded(divide, "divide")(0)

    def scale(x: float, n: int = 1):
        return n * x

    with pytest.raises(ad.ArgumentError, match=r"^scale\(x\): expected a finite number, got nan"):
        guarded(scale, "scale")(NAN)
    with pytest.raises(ad.ArgumentError, match=r"^scale\(n\): expected an integer, got 1.5"):
        guarded(scale, "scale")(1.0, 1.5)
    assert guarded(scale, "scale")(np.float64(2.0), np.int64(3)) == 6.0


def test_a_deliberate_exit_passes_the_boundary():
    def leave():
        raise SystemExit(2)

    with pytest.raises(SystemExit) as info:
        guarded(leave, "leave")()
    assert info.value.code == 2


#: Functions whose contract is to exit the process (a script's error handling) or that need a live terminal.
EXITS = {"run_script", "script_parser", "scenario_of"}


def _required(fn) -> list:
    return [p for p in inspect.signature(fn).parameters.values()
            if p.default is p.empty and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]


def _functions():
    """The API's functions that take a required argument (the others have none to get wrong)."""
    return [n for n in ad.__all__ if inspect.isfunction(getattr(ad, n)) and n not in EXITS
            and _required(getattr(ad, n))]


@pytest.mark.parametrize("name", _functions())
def test_every_api_function_refuses_none_in_one_line(name, tmp_path, monkeypatch):
    # None for every required argument: a one-line ArmDrakeError, never a bare Python error or Drake's abort
    monkeypatch.chdir(tmp_path)  # nothing a function might write lands in the checkout
    fn = getattr(ad, name)
    params = _required(fn)
    args = [None for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    kwargs = {p.name: None for p in params if p.kind == p.KEYWORD_ONLY}
    try:
        fn(*args, **kwargs)
    except ad.ArmDrakeError as exc:
        assert "\n" not in str(exc)
        assert str(exc).startswith(name) or ":" in str(exc).split(" ")[0]


def test_ad_search_is_the_search_even_after_its_package_is_imported():
    # importing any module of arm_drake.search makes Python set the package as arm_drake.search, the API's
    # name of the search function: the package calls the function, behind the same boundary
    code = ("import arm_drake as ad\nimport inspect\nfirst = ad.search\n"
            "import arm_drake.search.batched as bt\n"  # the package's modules still import by their dotted names
            "assert ad.search is first and inspect.ismodule(ad.search) and callable(ad.search)\n"
            "s = ad.load_scenario(text='search: {alpha1: [5, 5, 1], alpha2: [7.5, 7.5, 1], alpha3: [7.3, 7.3, 1]}')\n"
            "r = ad.search(ad.linear_model(s, 'eq15', 'report'), s.search)\n"
            "print(tuple(r.best.alpha))\n"
            "try:\n    ad.search(None)\nexcept ad.ArgumentError as exc:\n    print(exc)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    first, second = done.stdout.strip().splitlines()
    assert first == "(5.0, 7.5, 7.3)"
    assert second == "search(model): expected a LinearModel (from arm_drake.linear_model), got NoneType None"
