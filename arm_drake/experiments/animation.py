"""A Meshcat animation of the nonlinear arm, recorded and written as one standalone HTML file.

Drake's ``MeshcatVisualizer`` draws the URDF's visual geometry (blue links,
grey motors) from the arm's ``SceneGraph`` while the closed loop runs; its
recording is published into the ``Meshcat`` instance and
``Meshcat.StaticHtml()`` returns a page with the viewer, the scene and the
animation inlined: it opens in a browser with no server and no network.
The Meshcat server binds to localhost only and is shut down before returning.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, SimulationError, one_line
from ..model.linearize import linear_model
from ..model.plant import MakeArmPlant, joint_and_tip_positions
from ..systems.diagrams import MakeClosedLoopDiagram
from ..systems.kinds import design_controller

#: What can be animated.
ANIMATIONS = ("step", "disturbance")
#: Frames per second of the recording.
FRAME_RATE = 30.0
#: The longest recording [s]: the standalone page inlines every frame.
MAX_DURATION_S = 600.0


@dataclass
class Animation:
    """A recorded animation.

    Attributes
    ----------
    html : str
        The standalone page (``Meshcat.StaticHtml()``).
    url : str
        Where the Meshcat server listened while recording (localhost; closed since).
    frames : int
        Recorded frames.
    """

    html: str
    url: str
    frames: int


#: Where the camera stands off the arm's plane, as a multiple of the arm's reach (its total length).
CAMERA_DISTANCE = 1.1
#: Radius of the sphere that marks the target [m] and its colour (red, half transparent).
TARGET_RADIUS = 0.04
TARGET_RGBA = (0.85, 0.1, 0.1, 0.6)
#: Put into the page after the viewer is made: open the controls (play, pause, time) once the scene has loaded.
OPEN_CONTROLS_JS = """
    // arm_drake: open the viewer's controls (the animation's play, pause and time) once the scene has loaded
    window.addEventListener("load", function() {
      setTimeout(function() {
        try {
          viewer.gui.open();
          var folder = viewer.gui.__folders && viewer.gui.__folders["Animations"];
          if (folder) { folder.open(); }
        } catch (e) { console.log("arm_drake: the controls stay closed (" + e + ")"); }
      }, 300);
    });
"""


def open_controls(html: str) -> str:
    """The page with :data:`OPEN_CONTROLS_JS` after the viewer's creation (unchanged if Meshcat's page differs)."""
    marker = "new MeshCat.Viewer("
    start = html.find(marker)
    end = html.find("</script>", start)
    if start < 0 or end < 0:
        return html
    return html[:end] + OPEN_CONTROLS_JS + html[end:]


def _frame_the_arm(meshcat, model, arm, q_target) -> None:
    """Camera on the arm's plane, framing the arm at its operating point and at the target; the target marked."""
    from pydrake.geometry import Rgba, Sphere
    from pydrake.math import RigidTransform

    plant = MakeArmPlant(arm)
    context = plant.CreateDefaultContext()
    start = joint_and_tip_positions(plant, context, model.q0, arm)
    target = joint_and_tip_positions(plant, context, q_target, arm)
    points = np.vstack([start, target])
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    reach = float(sum(arm.link_lengths))
    # the arm swings in the world's x-z plane: look at it along +y, level with its centre
    meshcat.SetCameraPose(centre + np.array([0.0, -CAMERA_DISTANCE * reach, 0.0]), centre)
    meshcat.SetProperty("/Grid", "visible", False)  # the floor grid lies in the plane the arm hangs through
    meshcat.SetObject("/target", Sphere(TARGET_RADIUS), Rgba(*TARGET_RGBA))
    meshcat.SetTransform("/target", RigidTransform(target[-1]))


def record_animation(scenario, experiment: str = "step", input_index: int = 1, amplitude: float = 0.3,
                     *, duration: float | None = None, torque_Nm: float | None = None) -> Animation:
    """Simulate the scenario's controller on the nonlinear arm with a visualizer; the static HTML.

    Parameters
    ----------
    scenario : Scenario
    experiment : {"step", "disturbance"}
        A reference step of ``amplitude`` [rad] on ``input_index``, or the
        scenario's ``disturbance`` on the loop at rest.
    duration : float, optional
        Simulated time [s] (default ``simulation.t_final``).
    torque_Nm : float, optional
        With ``disturbance``: the disturbance's size instead of the scenario's
        (the CLI shows 10 N m by default: the scenario's 1 N m moves the stiff
        arm by about 0.6 degrees, which no one sees).

    Returns
    -------
    Animation
        The Meshcat server is shut down before this returns: its last
        references sit in reference cycles of the diagram (Python
        keep-alives), which only the garbage collector frees.

    Raises
    ------
    ConfigError
        For an unknown animation, input or a non-positive duration, or a
        torque given for a step.
    """
    import dataclasses
    import gc

    if torque_Nm is not None:
        if experiment != "disturbance":
            raise ConfigError("--torque: sizes the disturbance; expected it with --experiment disturbance only")
        if not np.isfinite(torque_Nm):
            raise ConfigError(f"--torque: expected a finite torque [N m], got {torque_Nm}")
        scenario = dataclasses.replace(scenario, disturbance=dataclasses.replace(scenario.disturbance,
                                                                                  torque_Nm=float(torque_Nm)))
    try:
        return _record(scenario, experiment, input_index, amplitude, duration)
    finally:
        gc.collect()


def _record(scenario, experiment: str, input_index: int, amplitude: float, duration) -> Animation:
    """The recording itself: every Drake object a local of this frame, so all are freed together."""
    import logging

    from pydrake.geometry import Meshcat, MeshcatParams
    from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

    if experiment not in ANIMATIONS:
        raise ConfigError(f"--experiment: expected one of {', '.join(ANIMATIONS)}, got {experiment!r}")
    if input_index not in (1, 2, 3):
        raise ConfigError(f"--input: expected 1, 2 or 3, got {input_index}")
    duration = scenario.simulation.t_final if duration is None else float(duration)
    if not duration > 0:
        raise ConfigError(f"--duration: expected a time > 0 s, got {duration}")
    if not duration <= MAX_DURATION_S:
        raise ConfigError(f"--duration: expected at most {MAX_DURATION_S:g} s (the page holds every frame), "
                          f"got {duration}")
    model = linear_model(scenario, "drake", "equilibrium")
    sf = design_controller(model, scenario.design, noise=scenario.noise).sf
    r = np.zeros(3)
    if experiment == "step":
        r[input_index - 1] = amplitude
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.WARNING)  # not Meshcat's "listening at" note: the server is internal and closed
    meshcat = Meshcat(MeshcatParams(host="localhost", show_stats_plot=False))
    try:
        cd = MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=scenario.arm, reference=r,
                                   disturbance=scenario.disturbance if experiment == "disturbance" else None,
                                   t_final=duration, torque_limits=scenario.arm.effort_limits, meshcat=meshcat,
                                   meshcat_publish_period=1.0 / FRAME_RATE, name=f"animation_{experiment}")
        # the target: the step's pose (y = y0 + r: C picks the joint angles), or the operating point to hold
        _frame_the_arm(meshcat, model, scenario.arm, np.asarray(model.q0, dtype=float) + r)
        simulator = Simulator(cd.diagram)
        ApplySimulatorConfig(scenario.simulation.simulator, simulator)
        context = simulator.get_mutable_context()
        if cd.diagram.HasInputPort("torque_disturbance"):  # a step: no disturbance
            cd.diagram.GetInputPort("torque_disturbance").FixValue(context, np.zeros(3))
        cd.loop.set_initial_state(context)
        cd.visualizer.StartRecording(False)
        try:
            simulator.AdvanceTo(duration)
        except RuntimeError as exc:
            raise SimulationError(f"animation: the simulation failed ({one_line(exc)})") from None
        cd.visualizer.StopRecording()
        cd.visualizer.PublishRecording()
        frames = int(round(duration * FRAME_RATE)) + 1
        return Animation(open_controls(meshcat.StaticHtml()), meshcat.web_url(), frames)
    finally:
        drake_log.setLevel(level)
        # the server thread ends with the last reference to the Meshcat instance
        meshcat.Delete()
        del meshcat


__all__ = ["ANIMATIONS", "FRAME_RATE", "Animation", "record_animation"]
