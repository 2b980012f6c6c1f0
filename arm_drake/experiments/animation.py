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

from ..config.constants import ANIMATIONS
from ..config.schema import Scenario
from ..errors import ConfigError, SimulationError, one_line
from ..model.linearize import linear_model
from ..model.plant import MakeArmPlant, joint_and_tip_positions
from ..systems.diagrams import MakeClosedLoopDiagram
from ..systems.kinds import controller_kinds, design_controller, design_state_feedback_of, sampled_design, spec_for
from .integrator import apply_simulator_config
from .sections import check_sections, loop_sections
from .simulate import check_stable_loop, integrator_for
from .tracking import desired_angles, trajectory_of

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


#: Meshcat's camera: its vertical field of view [deg] (three.js's default PerspectiveCamera, which Meshcat keeps).
CAMERA_FOV_DEG = 75.0
#: How much room the camera leaves around what it frames: 1.5 x the half extent.
CAMERA_MARGIN = 1.5
#: The opened controls cover the right of the view (245 px of an 800 px window): the camera looks this fraction
#: of the visible half width right of the framed centre, so what it frames sits left of them.
CONTROLS_SHIFT = 0.25
#: The desired tool path's line: width [px] and colour (green).
PATH_WIDTH = 4.0
PATH_RGBA = (0.1, 0.65, 0.2, 1.0)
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


#: Marks a page arm-drake wrote (``animate --out`` replaces only such a page, never a user's own file).
GENERATOR = '<meta name="generator" content="arm-drake">'


def signed(html: str) -> str:
    """The page with :data:`GENERATOR` first in its head (or first of all, for a page with no ``<head>``)."""
    head = html.find("<head>")
    if head < 0:
        return GENERATOR + "\n" + html
    return html[:head + len("<head>")] + GENERATOR + html[head + len("<head>"):]


def open_controls(html: str) -> str:
    """The page with :data:`OPEN_CONTROLS_JS` after the viewer's creation (unchanged if Meshcat's page differs)."""
    marker = "new MeshCat.Viewer("
    start = html.find(marker)
    end = html.find("</script>", start)
    if start < 0 or end < 0:
        return html
    return html[:end] + OPEN_CONTROLS_JS + html[end:]


def _frame_the_arm(meshcat, arm, poses, *, path=None) -> None:
    """Camera on the arm's plane, framing the arm at every pose of ``poses``; the last pose's tip marked with a
    red sphere; ``path`` (joint angles along the desired motion) drawn as the tool's desired path."""
    from pydrake.geometry import Rgba, Sphere
    from pydrake.math import RigidTransform

    plant = MakeArmPlant(arm)
    context = plant.CreateDefaultContext()
    shown = [joint_and_tip_positions(plant, context, q, arm) for q in poses]
    points = np.vstack(shown + [np.zeros((1, 3))])  # the base (joint 1) too
    if path is not None:
        tips = np.array([joint_and_tip_positions(plant, context, q, arm)[-1] for q in path])
        meshcat.SetLine("/desired_path", tips.T, PATH_WIDTH, Rgba(*PATH_RGBA))
        points = np.vstack([points, tips])
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (lo + hi)
    # the arm swings in the world's x-z plane: look at it along +y, level with its centre, from where the larger
    # half extent (x or z) fills the vertical field of view with a margin
    half = max(0.5 * float(max(hi[0] - lo[0], hi[2] - lo[2])), 0.25 * float(sum(arm.link_lengths)))
    distance = CAMERA_MARGIN * half / np.tan(np.radians(CAMERA_FOV_DEG / 2))
    look_at = centre + np.array([CONTROLS_SHIFT * half * CAMERA_MARGIN, 0.0, 0.0])
    meshcat.SetCameraPose(look_at + np.array([0.0, -distance, 0.0]), look_at)
    meshcat.SetProperty("/Grid", "visible", False)  # the floor grid lies in the plane the arm hangs through
    meshcat.SetObject("/target", Sphere(TARGET_RADIUS), Rgba(*TARGET_RGBA))
    meshcat.SetTransform("/target", RigidTransform(shown[-1][-1]))


def record_animation(scenario: Scenario, experiment: str = "step", input_index: int = 1, amplitude: float = 0.3,
                     *, duration: float | None = None, torque_Nm: float | None = None,
                     design: str | None = None) -> Animation:
    """Simulate the scenario's controller on the nonlinear arm with a visualizer; the static HTML.

    Parameters
    ----------
    scenario : Scenario
    experiment : {"step", "disturbance", "tracking"}
        A reference step of ``amplitude`` [rad] on ``input_index``, the
        scenario's ``disturbance`` on the loop at rest, or the tracking
        experiment's large motion (``trajectory``) from its first waypoint,
        the tool's desired path drawn as a green line.
    duration : float, optional
        Simulated time [s] (default ``simulation.t_final``; for ``tracking``
        the trajectory and its hold).
    design : str, optional
        A registered controller kind (``computed_torque``) designed beside the
        scenario's (:func:`~arm_drake.systems.kinds.spec_for`); default the
        scenario's own controller.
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
        return _record(scenario, experiment, input_index, amplitude, duration, design)
    finally:
        gc.collect()


def _record(scenario: Scenario, experiment: str, input_index: int, amplitude: float, duration, design) -> Animation:
    """The recording itself: every Drake object a local of this frame, so all are freed together."""
    import logging

    from pydrake.geometry import Meshcat, MeshcatParams
    from pydrake.systems.analysis import Simulator

    if experiment not in ANIMATIONS:
        raise ConfigError(f"--experiment: expected one of {', '.join(ANIMATIONS)}, got {experiment!r}")
    if input_index not in (1, 2, 3):
        raise ConfigError(f"--input: expected 1, 2 or 3, got {input_index}")
    if design is not None and design not in controller_kinds():
        raise ConfigError(f"--design: expected one of {', '.join(controller_kinds())}, got {design!r}")
    check_sections(scenario, "animate")
    model = linear_model(scenario, "drake", "equilibrium")
    if design is None:
        sf = design_controller(model, scenario.design, noise=scenario.noise).sf
    else:
        sf = design_state_feedback_of(model, spec_for(design, scenario), name_errors=True)
    sections = loop_sections(scenario, "nonlinear")
    im = sections["implementation"]
    if im is not None:
        sf = sampled_design(model, sf, T=im.sample_period_s, gain=im.gain, spec=spec_for(sf.kind, scenario))
    traj = None
    if experiment == "tracking":
        traj, t_end = trajectory_of(scenario)
        duration = t_end if duration is None else duration
    duration = scenario.simulation.t_final if duration is None else float(duration)
    if not duration > 0:
        raise ConfigError(f"--duration: expected a time > 0 s, got {duration}")
    if not duration <= MAX_DURATION_S:
        raise ConfigError(f"--duration: expected at most {MAX_DURATION_S:g} s (the page holds every frame), "
                          f"got {duration}")
    r = np.zeros(3)
    if experiment == "step":
        r[input_index - 1] = amplitude
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.WARNING)  # not Meshcat's "listening at" note: the server is internal and closed
    meshcat = Meshcat(MeshcatParams(host="localhost", show_stats_plot=False))
    try:
        cd = MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=scenario.arm,
                                   reference=None if traj is not None else r, trajectory=traj,
                                   disturbance=scenario.disturbance if experiment == "disturbance" else None,
                                   t_final=duration, meshcat=meshcat, meshcat_publish_period=1.0 / FRAME_RATE,
                                   name=f"animation_{experiment}", **sections)
        check_stable_loop(cd.linear_closed_loop_poles(), cd.name, "its motion diverges; the page would show a "
                          "loop that is not one")
        q0 = np.asarray(model.q0, dtype=float)
        dx0 = None
        if traj is not None:
            path = desired_angles(traj, np.linspace(traj.start_time(), traj.end_time(), 121)).T
            _frame_the_arm(meshcat, scenario.arm, [path[0], path[len(path) // 2], path[-1]], path=path)
            dx0 = np.concatenate([path[0] - q0, np.zeros(3)])  # from rest on the first waypoint
        else:
            # the target: the step's pose (y = y0 + r: C picks the joint angles), or the operating point to hold
            _frame_the_arm(meshcat, scenario.arm, [q0, q0 + r])
        simulator = Simulator(cd.diagram)
        apply_simulator_config(integrator_for(cd, scenario.simulation), simulator)
        context = simulator.get_mutable_context()
        if cd.diagram.HasInputPort("torque_disturbance"):  # a step: no disturbance
            cd.diagram.GetInputPort("torque_disturbance").FixValue(context, np.zeros(3))
        cd.loop.set_initial_state(context, dx0)
        cd.visualizer.StartRecording(False)
        try:
            simulator.AdvanceTo(duration)
        except RuntimeError as exc:
            raise SimulationError(f"animation: the simulation failed ({one_line(exc)})") from None
        cd.visualizer.StopRecording()
        cd.visualizer.PublishRecording()
        frames = int(round(duration * FRAME_RATE)) + 1
        return Animation(signed(open_controls(meshcat.StaticHtml())), meshcat.web_url(), frames)
    finally:
        drake_log.setLevel(level)
        # the server thread ends with the last reference to the Meshcat instance
        meshcat.Delete()
        del meshcat


__all__ = ["ANIMATIONS", "FRAME_RATE", "Animation", "record_animation"]
