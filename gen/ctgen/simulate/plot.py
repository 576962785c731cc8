"""Simulate, plot: a closed-loop run as a figure a user reads at a glance, and a drawing of the arm.

A joint-space run (:func:`joint_figure`) is one panel of the tracking errors of every joint,
then one row per joint: its position beside the reference, with the joint's range where the
spec has one, and its torque, with the effort limit where the spec has one. Each row has its
own scale, so a wrist's 0.2 N m is as legible as a shoulder's 60 N m. An adaptive run
(:func:`adaptive_figure`) and a task-space run (:func:`task_figure`) keep their own panels.
The title names the arm, the law and its gains, and the plant's payload (:class:`RunLabels`);
legends stand beside the panels, never over the curves.

:func:`arm_figure` draws an :class:`ArmDrawing`: every frame of the chain (origin and axes)
at one posture, the links between successive frames, the joint axes, the tip frame
labelled, in 3-D at one scale on all axes (``ctgen draw``; the poses are computed from the
generated code by its command module).

Every text a figure shows passes :func:`plot_text`, which joint, link and frame names (input
text) need: matplotlib would read ``$...$`` in them as mathematics (and fail on an
unbalanced one), and its font draws neither control characters nor every script.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")  # files only; never needs a display
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import font_manager  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from ctgen.common.text import c_comment, one_line  # noqa: E402
from ctgen.spec.payload import Payload, body_index  # noqa: E402
from ctgen.spec.types import RobotSpec  # noqa: E402

#: Longest name (characters) a legend or a panel title shows; a longer one is cut, with an
#: ellipsis: a 128-character joint name would otherwise push the panels off the figure.
LABEL_MAX = 32
#: Longest line of a title (characters); ctgen's own text, with names in it cut to LABEL_MAX.
TITLE_MAX = 240
#: What a cut name ends with.
ELLIPSIS = "\u2026"
#: matplotlib settings every figure here is made under: no LaTeX (plot_text's escapes are
#: those of matplotlib's own text), mathtext read only between unescaped dollars, small type.
STYLE = {"text.usetex": False, "text.parse_math": True, "font.size": 8, "axes.titlesize": 8,
         "figure.titlesize": 9, "legend.fontsize": 7.5, "legend.title_fontsize": 7.5}
#: Resolution of the PNGs (dots per inch).
DPI = 110
#: Width of a joint-space run's figure (inches); its height: the error panel and the title,
#: then a row per joint.
FIGURE_WIDTH = 11.0
ERROR_PANEL_HEIGHT = 2.6
JOINT_ROW_HEIGHT = 1.25
#: The error panel's height in joint rows.
ERROR_PANEL_ROWS = 1.8
#: A limit line is kept in the view when the curve comes this far towards it: the largest
#: |tau| at least this fraction of the effort limit, the position at least this fraction of
#: the way from the middle of the range to its end. Further off, the panel fits the curve
#: (so its shape stays visible) and its title gives the limit and how much of it is used.
LIMIT_IN_VIEW = 0.5
#: Margin around a panel's curves and lines, as a fraction of their span.
VIEW_MARGIN = 0.08
#: Smallest span of a view (rad, m, N m or N): a constant curve still gets a readable axis.
MIN_SPAN = 1e-9
#: Colours: the reference, the limits, and x, y, z of a frame (red, green, blue).
REFERENCE_COLOUR = "0.3"
LIMIT_COLOUR = "C3"
AXIS_COLOURS = ("#d62728", "#2ca02c", "#1f77b4")
#: Colour and width of a joint axis in a drawing, and of the links.
JOINT_AXIS_COLOUR = "#ff7f0e"
JOINT_AXIS_WIDTH = 3.5
LINK_COLOUR = "0.35"
LINK_WIDTH = 4.0
#: A frame's axes are drawn this fraction of the arm's size long, a joint axis twice as
#: long (both ways); the arm's size is at least MIN_ARM_SIZE (m).
FRAME_AXIS_FRACTION = 0.1
JOINT_AXIS_FRACTION = 0.2
MIN_ARM_SIZE = 0.05
#: Most entries of theta_hat one plot shows (an adaptive run of ``--adapt base`` has 13 per joint).
MAX_ESTIMATES = 10


# -- text ------------------------------------------------------------------------------------


@functools.lru_cache(maxsize=1)
def _font_characters() -> frozenset:
    """The code points the figures' font has glyphs for."""
    path = font_manager.findfont(font_manager.FontProperties(family=matplotlib.rcParams["font.family"]))
    return frozenset(font_manager.get_font(path).get_charmap())


def plot_text(text: str, limit: int = LABEL_MAX) -> str:
    """``text`` as a figure shows it, character for character: the one gate of input text
    (joint, link and frame names) into a plot.

    Control and other non-printable characters are written as ``\\xHH``/``\\uXXXX``
    (:func:`ctgen.common.text.one_line`), characters the font cannot draw as
    ``\\uXXXX``/``\\UXXXXXXXX`` (as :func:`ctgen.common.text.c_comment` writes them),
    ``$`` as ``\\$``, which matplotlib shows as a dollar outside mathtext (under STYLE, with
    no unescaped dollar left, no text is mathtext); a text longer than ``limit`` characters
    is cut and ends in an ellipsis.

    Parameters
    ----------
    text : str
    limit : int
        Most characters shown (before the dollars' escapes).

    Returns
    -------
    str
        Text to hand to matplotlib (a title, a label, a legend entry).
    """
    drawable = _font_characters()
    shown = "".join(ch if ord(ch) in drawable else c_comment(ch) for ch in one_line(text))
    if len(shown) > limit:
        shown = shown[:limit - 1] + ELLIPSIS
    return shown.replace("$", "\\$")


# -- what a figure says about the run --------------------------------------------------------


@dataclass(frozen=True)
class JointLabel:
    """One joint as a figure names it and the limits it draws.

    Attributes
    ----------
    name : str
        The spec's name (input text: shown through :func:`plot_text`); empty when unknown.
    prismatic : bool
        Units m and N instead of rad and N m.
    lower, upper : float or None
        Position range (rad or m), where the spec has it.
    effort : float or None
        Effort limit (N m or N), where the spec has it.
    """

    name: str
    prismatic: bool = False
    lower: float | None = None
    upper: float | None = None
    effort: float | None = None

    @property
    def units(self) -> tuple[str, str]:
        """(position unit, effort unit)."""
        return ("m", "N") if self.prismatic else ("rad", "N m")


@dataclass(frozen=True)
class RunLabels:
    """What a run's figure says besides its numbers.

    Attributes
    ----------
    robot : str
        The robot's name (a validated identifier).
    law : str
        The law and its gains as ctgen's summary writes them (``ct_pd, kp = [100.0], kv = [20.0]``).
    joints : tuple of JointLabel
        Base to tip.
    payload : Payload or None
        The plant's payload.
    payload_body : int or None
        The 1-based joint whose body carries it.
    plant : str
        Anything else about the plant (``MuJoCo 3.3.7 rk4``, ``m2 = 1.5``), or empty.
    arm : ArmDrawing or None
        The arm at the run's start, for a task-space run's figure.
    plant_known : bool
        Whether the payload and ``plant`` describe the plant (False: the title leaves it out).
    """

    robot: str
    law: str
    joints: tuple
    payload: Payload | None = None
    payload_body: int | None = None
    plant: str = ""
    arm: ArmDrawing | None = None
    plant_known: bool = True


def joint_labels(spec: RobotSpec) -> tuple:
    """The JointLabel of every joint of ``spec``: names, units and limits."""
    return tuple(JointLabel(j.name, j.type == "prismatic", j.lower, j.upper, j.effort) for j in spec.joints)


def run_labels(spec: RobotSpec, law: str, payload: Payload | None, plant: str = "",
               arm: ArmDrawing | None = None) -> RunLabels:
    """The labels of a run of ``spec``.

    Parameters
    ----------
    spec : RobotSpec
        The plant's arm (joint names and limits).
    law : str
        The law and its gains, as the summary's first line has them.
    payload : Payload or None
        The plant's payload: ``--plant-payload``'s, else the spec's (``[payload]``, ``--payload``).
    plant : str
        The rest of what differs in the plant, or empty.
    arm : ArmDrawing or None
        For a task-space run, the arm at its start.
    """
    body = body_index(spec, spec.payload.link if spec.payload is not None else None) if payload else None
    return RunLabels(spec.name, law, joint_labels(spec), payload, None if body is None else body + 1, plant, arm)


def labels_of(robot, result) -> RunLabels:
    """``robot`` as RunLabels: itself, or for a bare robot name (``ctgen demo``) labels
    with the joints numbered, the law the run's options name and nothing said of the plant."""
    if isinstance(robot, RunLabels):
        return robot
    prepared = getattr(result, "prepared", None)
    law = prepared.law.controller if prepared is not None else "closed loop"
    joints = tuple(JointLabel("") for _ in range(result.block("tau").shape[1]))
    return RunLabels(robot, law, joints, plant_known=False)


def payload_text(labels: RunLabels) -> str:
    """The plant's payload in a few words: mass, centre and body."""
    payload = labels.payload
    if payload is None or payload.mass == 0:
        return "no payload"
    centre = ", ".join(f"{c:g}" for c in payload.com)
    return f"payload {payload.mass:g} kg at ({centre}) m on the body of joint {labels.payload_body}"


def title_text(labels: RunLabels) -> str:
    """The figure's title: the arm, the law and its gains; the plant's payload (and the rest
    of the plant); each line through :func:`plot_text`."""
    lines = [f"{labels.robot}: {labels.law}"]
    if labels.plant_known:
        lines.append(f"plant: {payload_text(labels)}" + (f", {labels.plant}" if labels.plant else ""))
    return "\n".join(plot_text(line, TITLE_MAX) for line in lines)


def joint_title(index: int, joint: JointLabel) -> str:
    """A joint as legends and panel titles name it: its number and its (escaped) name."""
    return f"{index + 1} {plot_text(joint.name)}" if joint.name else f"joint {index + 1}"


def colour(index: int) -> str:
    """The colour of joint ``index`` (0-based) in every panel of a figure."""
    return f"C{index % 10}"


# -- panels and limits -----------------------------------------------------------------------


def padded(low: float, high: float) -> tuple[float, float]:
    """The view of [low, high] with VIEW_MARGIN on each side (at least MIN_SPAN wide)."""
    span = max(high - low, MIN_SPAN, MIN_SPAN * max(abs(low), abs(high)))
    middle = 0.5 * (low + high)
    half = 0.5 * span * (1 + 2 * VIEW_MARGIN)
    return middle - half, middle + half


def limit_reach(values: np.ndarray, low: float, high: float) -> float:
    """How far ``values`` go towards the ends of [low, high]: the largest distance from the
    middle over half the width (1: a limit reached; 0.5: half way)."""
    middle, half = 0.5 * (low + high), 0.5 * (high - low)
    return float(np.abs(values - middle).max() / half) if half > 0 else float("inf")


def limit_lines(axes, values: np.ndarray, low: float | None, high: float | None, label: str) -> float | None:
    """Draw a panel's known limits as dotted lines and choose its view.

    Parameters
    ----------
    axes : matplotlib Axes
        The panel, its curve already drawn.
    values : ndarray, shape (rows,)
        The curve's values (with the reference's, for a position).
    low, high : float or None
        The limits (None: not known).
    label : str
        The lines' legend label.

    Returns
    -------
    float or None
        :func:`limit_reach` when both limits are known (the view includes them when it is at
        least LIMIT_IN_VIEW, else it fits the curve), else None (a lone limit is always in view).
    """
    known = [v for v in (low, high) if v is not None]
    for value in known:
        axes.axhline(value, color=LIMIT_COLOUR, linestyle=":", linewidth=1.2, label=label)
    reach = limit_reach(values, low, high) if len(known) == 2 else None
    shown = [values.min(), values.max()] + (known if reach is None or reach >= LIMIT_IN_VIEW else [])
    axes.set_ylim(*padded(float(min(shown)), float(max(shown))))
    return reach


def limit_note(what: str, interval: str, reach: float | None) -> str:
    """A panel title's note on a limit (``, limit ±28``; ``what`` and ``interval`` as the title
    writes them, its unit given before), and when the limit is off the panel's scale how much
    of it the run used (:func:`limit_reach`, in %)."""
    if reach is not None and reach < LIMIT_IN_VIEW:
        return f", {what} {interval} off scale (used {100 * reach:.2g} %)"
    return f", {what} {interval}"


def outside_legend(axes, handles=None, title: str | None = None) -> None:
    """A legend to the right of ``axes``, outside it (constrained layout makes room): of
    ``handles``, or (None) of the panel's labelled lines."""
    axes.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, title=title)


def _units(joints: tuple) -> str:
    kinds = {j.prismatic for j in joints}
    return "rad or m" if len(kinds) > 1 else ("m" if kinds == {True} else "rad")


# -- a joint-space run -----------------------------------------------------------------------


def joint_figure(result, labels: RunLabels):
    """A joint-space run: the tracking errors, then one row per joint (position and
    reference with the range; torque with the effort limit).

    Parameters
    ----------
    result : SimulationResult
        Blocks ``q``, ``qr``, ``e`` (rad or m) and ``tau`` (N m or N), shape (rows, n), and ``t`` (s).
    labels : RunLabels
        With n joints.

    Returns
    -------
    matplotlib Figure
        The caller saves and closes it (:func:`errors_and_torques`).
    """
    t, q, qr, e, tau = result.t, result.block("q"), result.block("qr"), result.block("e"), result.block("tau")
    joints = labels.joints
    n = len(joints)
    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=(FIGURE_WIDTH, ERROR_PANEL_HEIGHT + n * JOINT_ROW_HEIGHT), layout="constrained")
        fig.suptitle(title_text(labels))
        grid = fig.add_gridspec(n + 1, 2, height_ratios=[ERROR_PANEL_ROWS, *[1] * n])
        errors = fig.add_subplot(grid[0, :])
        for i, joint in enumerate(joints):
            errors.plot(t, e[:, i], color=colour(i), linewidth=1, label=joint_title(i, joint))
        errors.set_title("tracking error e = qr - q", loc="left")
        errors.set_ylabel(_units(joints))
        outside_legend(errors, title="joint")
        panels = [errors]
        for i, joint in enumerate(joints):
            position_unit, effort_unit = joint.units
            position = fig.add_subplot(grid[i + 1, 0], sharex=errors)
            position.plot(t, qr[:, i], "--", color=REFERENCE_COLOUR, linewidth=1, label="reference qr")
            position.plot(t, q[:, i], color=colour(i), linewidth=1, label="q")
            reach = limit_lines(position, np.concatenate([q[:, i], qr[:, i]]), joint.lower, joint.upper, "range")
            note = limit_note("range", f"[{joint.lower:.4g}, {joint.upper:.4g}]", reach) if reach is not None else ""
            position.set_title(f"{joint_title(i, joint)}: position ({position_unit}){note}", loc="left")
            torque = fig.add_subplot(grid[i + 1, 1], sharex=errors)
            torque.plot(t, tau[:, i], color=colour(i), linewidth=1, label="tau")
            effort = joint.effort
            reach = limit_lines(torque, tau[:, i], None if effort is None else -effort, effort, "effort limit")
            note = limit_note("limit", f"\u00b1{effort:.4g}", reach) if effort is not None else ""
            torque.set_title(f"torque ({effort_unit}){note}", loc="left")
            panels += [position, torque]
        styles = [Line2D([], [], color=REFERENCE_COLOUR, linestyle="--", label="reference qr"),
                  Line2D([], [], color="C0", label="q, tau (joint's colour)")]
        if any(v is not None for j in joints for v in (j.lower, j.upper, j.effort)):
            styles.append(Line2D([], [], color=LIMIT_COLOUR, linestyle=":", label="range, effort limit"))
        outside_legend(panels[2], handles=styles)
        for axes in panels[:-2]:
            axes.tick_params(labelbottom=False)
        for axes in panels[-2:]:
            axes.set_xlabel("time (s)")
        _grid(panels)
    return fig


def errors_and_torques(result, robot, path: Path) -> None:
    """:func:`joint_figure` as a PNG at ``path`` (written directly: the caller stages it,
    see ctgen.common.files). ``robot``: RunLabels, or a bare robot name (:func:`labels_of`)."""
    _save(joint_figure(result, labels_of(robot, result)), path)


# -- an adaptive run -------------------------------------------------------------------------


def adaptive_figure(result, fixed, truth: dict, labels: RunLabels):
    """An adaptive run: the worst |e_i| against time beside ``fixed``'s (the same run under
    ct_pd), on a log scale, and the entries of theta_hat that adapted against time, each
    with the plant's true value (``truth``: {name: value}) dashed in its colour.

    Returns
    -------
    matplotlib Figure
    """
    with plt.rc_context(STYLE):
        fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 7), sharex=True, layout="constrained")
        fig.suptitle(title_text(labels))
        top.semilogy(fixed.t, np.abs(fixed.block("e")).max(axis=1), color="0.5", label="ct_pd, the model fixed")
        top.semilogy(result.t, np.abs(result.block("e")).max(axis=1), color="C0", label="the adaptive law")
        top.set_ylabel("worst |e_i| (rad or m)")
        top.set_title("tracking with the model estimated on line", loc="left")
        for k, name in enumerate(result.adapted[:MAX_ESTIMATES]):
            bottom.plot(result.t, result.theta_hat(name), color=colour(k), label=plot_text(f"theta_hat.{name}"))
            if name in truth:
                bottom.axhline(truth[name], color=colour(k), linestyle="--", linewidth=0.8)
        bottom.set_ylabel("estimate (SI units of each entry)\ndashed: the plant's")
        bottom.set_xlabel("time (s)")
        for axes in (top, bottom):
            outside_legend(axes)
        _grid((top, bottom))
    return fig


def adaptive_run(result, fixed, truth: dict, robot, path: Path) -> None:
    """:func:`adaptive_figure` as a PNG at ``path``; ``robot`` as for :func:`errors_and_torques`."""
    _save(adaptive_figure(result, fixed, truth, labels_of(robot, result)), path)


# -- a task-space run ------------------------------------------------------------------------


def task_figure(result, labels: RunLabels):
    """A task-space run: the tip's path and its reference in 3-D (m); with ``labels.arm``,
    the arm at the start with the path, at the arm's scale; the task errors against time,
    position (m) and rotation vector (rad) of Rr R^T.

    Returns
    -------
    matplotlib Figure
    """
    x, xr, ex = result.block("x"), result.block("xr"), result.block("ex")
    columns = 3 if labels.arm is not None else 2
    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=(5.5 * columns, 5.5), layout="constrained")
        fig.suptitle(title_text(labels))
        grid = fig.add_gridspec(2, columns)
        space = fig.add_subplot(grid[:, 0], projection="3d")
        space.plot(xr[:, 0], xr[:, 1], xr[:, 2], "--", color="0.5", label="reference")
        space.plot(x[:, 0], x[:, 1], x[:, 2], color="C0", label="tip")
        # one scale on all three axes, so a flat circle looks flat (matplotlib would stretch
        # a 1e-13 spread in z to the full height)
        equal_scaling(space, np.vstack([x[:, :3], xr[:, :3]]))
        space.set_title("path of the tip", loc="left")
        space.legend(loc="upper left")
        if labels.arm is not None:
            arm = fig.add_subplot(grid[:, 1], projection="3d")
            draw_arm(arm, labels.arm, x[:, :3])
            arm.set_title("the arm at the start, the tip's path", loc="left")
        position = fig.add_subplot(grid[0, columns - 1])
        rotation = fig.add_subplot(grid[1, columns - 1], sharex=position)
        for k, name in enumerate(("x", "y", "z")):
            position.plot(result.t, ex[:, k], label=f"e_{name}")
            rotation.plot(result.t, ex[:, 3 + k], label=f"e_r{name}")
        position.set_ylabel("position error (m)")
        rotation.set_ylabel("rotation error (rad)")
        rotation.set_xlabel("time (s)")
        for axes in (position, rotation):
            outside_legend(axes)
        _grid((position, rotation))
    return fig


def task_path_and_errors(result, robot, path: Path) -> None:
    """:func:`task_figure` as a PNG at ``path``; ``robot`` as for :func:`errors_and_torques`."""
    _save(task_figure(result, labels_of(robot, result)), path)


# -- a drawing of the arm --------------------------------------------------------------------


@dataclass(frozen=True)
class FramePose:
    """A frame of the chain at a posture.

    Attributes
    ----------
    name : str
        The spec's name (input text).
    position : ndarray, shape (3,)
        Its origin in the base frame (m).
    rotation : ndarray, shape (3, 3)
        Its axes (columns x, y, z) in base coordinates.
    """

    name: str
    position: np.ndarray
    rotation: np.ndarray


@dataclass(frozen=True)
class JointAxis:
    """A joint's axis at a posture: a line in the base frame.

    Attributes
    ----------
    name : str
        The joint's name (input text).
    point : ndarray, shape (3,)
        A point of the axis near the joint's body (m).
    direction : ndarray, shape (3,)
        Its unit direction, positive q's (base coordinates).
    prismatic : bool
    """

    name: str
    point: np.ndarray
    direction: np.ndarray
    prismatic: bool = False


@dataclass(frozen=True)
class ArmDrawing:
    """An arm at a posture, as :func:`arm_figure` draws it.

    Attributes
    ----------
    robot : str
    q : tuple of float
        The posture (rad or m).
    frames : tuple of FramePose
        Every frame of the spec, in its order.
    tip : int
        The index of the tip frame in ``frames``.
    links : ndarray, shape (m, 3)
        The chain as a polyline: the base's origin, each joint's body frame, the tip (m).
    axes : tuple of JointAxis
        One per joint, base to tip.
    payload : ndarray, shape (3,), or None
        The payload's centre of mass (m).
    payload_mass : float
        kg.
    """

    robot: str
    q: tuple
    frames: tuple
    tip: int
    links: np.ndarray
    axes: tuple
    payload: np.ndarray | None = None
    payload_mass: float = 0.0

    @property
    def points(self) -> np.ndarray:
        """Every point the drawing must show, shape (k, 3): the base, the frames' origins,
        the links', the joint axes' and the payload's (m)."""
        parts = [np.zeros((1, 3)), self.links, np.array([f.position for f in self.frames]).reshape(-1, 3),
                 np.array([a.point for a in self.axes]).reshape(-1, 3)]
        if self.payload is not None:
            parts.append(self.payload.reshape(1, 3))
        return np.vstack(parts)

    @property
    def size(self) -> float:
        """The arm's size (m): the largest distance between two of its points, at least MIN_ARM_SIZE."""
        points = self.points
        return max(float(np.ptp(points, axis=0).max()), MIN_ARM_SIZE)


def equal_scaling(space, points: np.ndarray) -> None:
    """One scale on the three axes of a 3-D panel: a cube about ``points`` (k, 3), m."""
    high, low = points.max(axis=0), points.min(axis=0)
    centre, half = 0.5 * (high + low), max(0.5 * float((high - low).max()), 1e-3)
    space.set_xlim(centre[0] - half, centre[0] + half)
    space.set_ylim(centre[1] - half, centre[1] + half)
    space.set_zlim(centre[2] - half, centre[2] + half)
    space.set_box_aspect((1, 1, 1))
    space.set_xlabel("x (m)")
    space.set_ylabel("y (m)")
    space.set_zlabel("z (m)")


def draw_frame(space, origin: np.ndarray, rotation: np.ndarray, length: float) -> None:
    """A frame's x, y and z axes (red, green, blue) from ``origin``, ``length`` m long."""
    for k in range(3):
        end = origin + length * rotation[:, k]
        space.plot(*np.column_stack([origin, end]), color=AXIS_COLOURS[k], linewidth=1.2)


def draw_arm(space, drawing: ArmDrawing, path: np.ndarray | None = None) -> None:
    """``drawing`` in a 3-D panel: links, every frame, the base frame at the origin, the
    joint axes (thick, labelled with the joints' names, positive end marked) and the tip
    labelled; with ``path`` (k, 3, m), the tip's path too. One scale on all axes."""
    size = drawing.size
    frame_length, axis_length = FRAME_AXIS_FRACTION * size, JOINT_AXIS_FRACTION * size
    links = drawing.links
    space.plot(links[:, 0], links[:, 1], links[:, 2], color=LINK_COLOUR, linewidth=LINK_WIDTH, alpha=0.6,
               marker="o", markersize=3, label="links")
    draw_frame(space, np.zeros(3), np.eye(3), frame_length)
    space.text(0, 0, 0, "base", fontsize=7, color="0.2")
    for frame in drawing.frames:
        draw_frame(space, frame.position, frame.rotation, frame_length)
    for i, axis in enumerate(drawing.axes):
        ends = np.column_stack([axis.point - axis_length * axis.direction, axis.point + axis_length * axis.direction])
        space.plot(*ends, color=JOINT_AXIS_COLOUR, linewidth=JOINT_AXIS_WIDTH, alpha=0.85,
                   linestyle="--" if axis.prismatic else "-")
        space.plot(*ends[:, 1:], color=JOINT_AXIS_COLOUR, marker="^", markersize=5)
        space.text(*ends[:, 1], joint_title(i, JointLabel(axis.name)), fontsize=7, color="0.15")
    tip = drawing.frames[drawing.tip]
    space.text(*tip.position, f"tip {plot_text(tip.name)}", fontsize=8, fontweight="bold")
    shown = [drawing.points]
    if drawing.payload is not None:
        space.plot(*drawing.payload.reshape(3, 1), marker="s", color="C4", markersize=6, linestyle="")
        space.text(*drawing.payload, f"payload {drawing.payload_mass:g} kg", fontsize=7, color="C4")
    if path is not None:
        space.plot(path[:, 0], path[:, 1], path[:, 2], color="C0", linewidth=1.5)
        shown.append(path)
    equal_scaling(space, np.vstack(shown))
    handles = [Line2D([], [], color=c, label=f"{name} axis of a frame") for c, name in zip(AXIS_COLOURS, "xyz")]
    handles += [Line2D([], [], color=JOINT_AXIS_COLOUR, linewidth=JOINT_AXIS_WIDTH, label="joint axis (^: q > 0)"),
                Line2D([], [], color=LINK_COLOUR, linewidth=LINK_WIDTH, alpha=0.6, label="links")]
    if path is not None:
        handles.append(Line2D([], [], color="C0", label="tip's path"))
    space.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), borderaxespad=0.0)


def posture_text(q) -> str:
    """A posture as the drawing's title writes it (rad or m)."""
    return ", ".join(f"{v:.4g}" for v in q)


def arm_figure(drawing: ArmDrawing, source: str):
    """The arm drawn in 3-D (:func:`draw_arm`), its title naming the posture and
    ``source`` (where the poses came from, ctgen's own text).

    Returns
    -------
    matplotlib Figure
    """
    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=(8.5, 7), layout="constrained")
        fig.suptitle("\n".join(plot_text(line, TITLE_MAX) for line in (
            f"{drawing.robot}: {len(drawing.frames)} frames at q = [{posture_text(drawing.q)}] (rad or m)", source)))
        space = fig.add_subplot(projection="3d")
        draw_arm(space, drawing)
    return fig


def write_arm(drawing: ArmDrawing, source: str, path: Path) -> None:
    """:func:`arm_figure` as a PNG at ``path`` (written directly: the caller stages it)."""
    _save(arm_figure(drawing, source), path)


# -- files -----------------------------------------------------------------------------------


def _grid(panels) -> None:
    for axes in panels:
        axes.grid(True, alpha=0.3)


def _save(fig, path: Path) -> None:
    """The figure as a PNG without the matplotlib version in its metadata (so the file is
    the same for the same run), then closed."""
    try:
        with plt.rc_context(STYLE):
            fig.savefig(path, dpi=DPI, format="png", metadata={"Software": None})
    finally:
        plt.close(fig)
