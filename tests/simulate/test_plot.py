"""``simulate --plot``: one title with the arm, the law, its gains and the plant's payload;
the joints' names in a legend beside the panels; one row per joint with the spec's range and
effort limits drawn; every name through plot_text. The figures are inspected as matplotlib
objects (ctgen.simulate.plot's *_figure functions), not as pixels."""

from __future__ import annotations

import io
import warnings

import matplotlib
import numpy as np
import pytest
from conftest import arm_spec
from matplotlib import cbook
from specs import planar2_with, replaced

import ctgen.spec
from ctgen import commands
from ctgen.common.run_log import SimulationResult
from ctgen.common.text import toml_string
from ctgen.simulate import plot
from ctgen.spec.payload import Payload

LAW = "ct_pd, kp = [100.0], kv = [20.0]"
#: Resolution the tests render at: what is parsed and looked up does not depend on it.
RENDER_DPI = 30
#: Names matplotlib would misread, and names its font cannot draw: balanced dollars around
#: mathtext that does not parse (savefig raises), mathtext that does (it would be typeset),
#: a backslash before a dollar, a comment terminator, CJK and an astral character (no glyph:
#: a warning per character), a leading underscore (a legend hides such labels) and the
#: longest name a spec may have.
HOSTILE = ("j$\\frac{1}{$", "$x$ and $y$", "a\\$b", "a */ int injected; /* b", "Gelenk \u00e4 \u95a2\u7bc0",
           "Arm \U0001F916", "_nolegend_", "n" * 128)


def joint_run(rows: int, amplitudes) -> SimulationResult:
    """A joint-space log without a simulation: q = qr - e, e small, tau_i = amplitude_i sin t."""
    n = len(amplitudes)
    t = np.linspace(0.0, 2.0, rows)
    qr = 0.1 * np.sin(np.outer(t, np.ones(n)) + np.arange(n))
    e = 1e-3 * np.cos(np.outer(t, np.ones(n)))
    tau = np.sin(np.outer(t, np.ones(n)) * 3) * np.asarray(amplitudes, float)
    q = qr - e
    blocks = {"q": q, "dq": np.zeros_like(q), "qr": qr, "e": e, "tau": tau}
    columns = ("t", *(f"{name}{i + 1}" for name in blocks for i in range(n)))
    return SimulationResult(columns, np.column_stack([t, *blocks.values()]), "")


def texts(figure) -> list[str]:
    return [text.get_text() for text in figure.findobj(matplotlib.text.Text) if text.get_text()]


def legend_labels(axes) -> list[str]:
    legend = axes.get_legend()
    return [] if legend is None else [text.get_text() for text in legend.get_texts()]


def rendered(figure) -> None:
    """Draw the figure into memory as its PNG would be: mathtext is parsed and glyphs looked
    up only now; a warning (a missing glyph) is an error here."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        figure.savefig(io.BytesIO(), format="png", dpi=RENDER_DPI)


def limit_values(axes) -> list[float]:
    """The y of every horizontal dotted line of a panel (the limits)."""
    return sorted(float(line.get_ydata()[0]) for line in axes.get_lines() if line.get_linestyle() == ":")


def test_plot_text_leaves_names_as_they_are_and_escapes_what_matplotlib_would_misread():
    assert plot.plot_text("shoulder_pan_joint") == "shoulder_pan_joint"
    for name in HOSTILE:
        shown = plot.plot_text(name)
        assert not cbook.is_math_text(shown), shown  # never mathtext
        assert len(shown.replace("\\$", "$")) <= plot.LABEL_MAX
        assert all(ord(ch) in plot._font_characters() for ch in shown)
    # outside mathtext matplotlib shows \$ as $: the name itself, character for character
    assert plot.plot_text("a\\$b").replace("\\$", "$") == "a\\$b"
    assert plot.plot_text("Gelenk \u00e4 \u95a2\u7bc0") == "Gelenk \u00e4 \\u95a2\\u7bc0"
    assert plot.plot_text("n" * 128) == "n" * (plot.LABEL_MAX - 1) + plot.ELLIPSIS
    assert plot.plot_text("a\tb") == "a\\x09b"


def test_a_raw_name_would_break_the_figure():
    # what the escaping is for: the first name of HOSTILE, unescaped, fails savefig
    figure = matplotlib.figure.Figure()
    figure.add_subplot().set_title(HOSTILE[0])
    with pytest.raises(ValueError):
        figure.savefig(io.BytesIO(), format="png")


def test_the_title_names_the_arm_the_law_its_gains_and_the_plants_payload():
    ur5 = arm_spec("ur5")
    labels = plot.run_labels(ur5, LAW, Payload(2.0, (0.0, 0.0, 0.05)), "m2 = 1.5")
    figure = plot.joint_figure(joint_run(50, [5, 100, 20, 0.1, 0.004, 0.07]), labels)
    try:
        title = figure.get_suptitle()
        assert title == ("ur5: ct_pd, kp = [100.0], kv = [20.0]\n"
                         "plant: payload 2 kg at (0, 0, 0.05) m on the body of joint 6, m2 = 1.5")
        assert sum(LAW in text for text in texts(figure)) == 1  # one title, not one per panel
    finally:
        matplotlib.pyplot.close(figure)
    labels = plot.run_labels(ur5, LAW, None)
    assert plot.title_text(labels).endswith("plant: no payload")


def test_joint_names_label_the_legend_beside_the_panels_and_every_row(tmp_path):
    ur5 = arm_spec("ur5")
    amplitudes = [5, 100, 20, 0.1, 0.004, 0.07]  # N m: 3 % of 150 to 0.01 % of 28
    figure = plot.joint_figure(joint_run(200, amplitudes), plot.run_labels(ur5, LAW, None))
    try:
        errors, *rows = figure.axes
        names = [j.name for j in ur5.joints]
        assert legend_labels(errors) == [f"{i + 1} {name}" for i, name in enumerate(names)]
        for i, name in enumerate(names):
            assert rows[2 * i].get_title(loc="left").startswith(f"{i + 1} {name}: position (rad)")
        # every legend lies beside the panels: its box meets no panel's
        figure.canvas.draw()
        renderer = figure.canvas.get_renderer()
        boxes = [axes.get_window_extent(renderer) for axes in figure.axes]
        legends = [axes.get_legend() for axes in figure.axes if axes.get_legend() is not None]
        assert len(legends) == 2
        for legend in legends:
            extent = legend.get_window_extent(renderer)
            assert not any(extent.overlaps(box) for box in boxes), legend
        # each torque has its own scale: the wrist's 0.004 N m fills its panel
        wrist = rows[2 * 4 + 1]
        low, high = wrist.get_ylim()
        assert high - low < 0.02
    finally:
        matplotlib.pyplot.close(figure)


def test_limits_are_drawn_where_the_spec_has_them():
    ur5 = arm_spec("ur5")
    amplitudes = [5, 140, 20, 0.1, 0.004, 27]  # joint 2 at 93 % of its 150 N m, joint 6 at 96 % of 28
    figure = plot.joint_figure(joint_run(200, amplitudes), plot.run_labels(ur5, LAW, None))
    try:
        rows = figure.axes[1:]
        for i, joint in enumerate(ur5.joints):
            position, torque = rows[2 * i], rows[2 * i + 1]
            assert limit_values(position) == [joint.lower, joint.upper]
            assert limit_values(torque) == [-joint.effort, joint.effort]
        # near a limit the view shows it; far from one (joint 1 at 3 %) the view fits the
        # curve and the title gives the limit and how much of it the run used
        for k in (1, 5):
            assert rows[2 * k + 1].get_ylim()[1] > ur5.joints[k].effort
            assert "off scale" not in rows[2 * k + 1].get_title(loc="left")
        assert rows[1].get_ylim()[1] < 10
        assert rows[1].get_title(loc="left") == "torque (N m), limit \u00b1150 off scale (used 3.3 %)"
        assert "range [-6.283, 6.283] off scale" in rows[0].get_title(loc="left")
    finally:
        matplotlib.pyplot.close(figure)
    planar2 = arm_spec("planar2")
    figure = plot.joint_figure(joint_run(50, [30, 10]), plot.run_labels(planar2, LAW, None))
    try:
        assert all(limit_values(axes) == [] for axes in figure.axes)  # planar2 has no limits
        assert not any("limit" in text or "range" in text for text in texts(figure))
    finally:
        matplotlib.pyplot.close(figure)


@pytest.mark.parametrize("n", [2, 7])
def test_the_figure_stays_readable_from_two_to_seven_joints(n):
    # a Panda's joints (names and limits, without reading its URDF) or planar2's
    joints = tuple(plot.JointLabel(f"panda_joint{i + 1}", False, -2.9, 2.9, 87.0) for i in range(n))
    figure = plot.joint_figure(joint_run(100, [1.0] * n), plot.RunLabels("arm", LAW, joints))
    try:
        figure.canvas.draw()
        width, height = figure.get_size_inches()
        assert height <= 12 and width <= 12
        # every panel keeps a readable height (pixels at the PNG's resolution)
        heights = [axes.get_position().height * height * plot.DPI for axes in figure.axes]
        assert min(heights) > 60, heights
        rendered(figure)
    finally:
        matplotlib.pyplot.close(figure)


@pytest.mark.parametrize("names", [HOSTILE[k:k + 2] for k in range(0, len(HOSTILE), 2)],
                         ids=[f"pair{k // 2}" for k in range(0, len(HOSTILE), 2)])
def test_hostile_joint_names_are_escaped_in_the_plot(names, tmp_path):
    # as tests/test_hostile_names.py does: the names in a spec file, read by ctgen's loader
    text = planar2_with('name = "theta1"', f"name = {toml_string(names[0])}")
    path = tmp_path / "arm.toml"
    path.write_text(replaced(text, 'name = "theta2"', f"name = {toml_string(names[1])}"), encoding="utf-8")
    spec = ctgen.spec.load(str(path))
    assert [j.name for j in spec.joints] == list(names)
    shown = [plot.plot_text(name) for name in names]
    labels = plot.run_labels(spec, LAW, None)
    figure = plot.joint_figure(joint_run(50, [30, 10]), labels)
    try:
        rendered(figure)  # no mathtext error, no missing glyph
        assert legend_labels(figure.axes[0]) == [f"{i + 1} {name}" for i, name in enumerate(shown)]
        for i, name in enumerate(shown):
            assert figure.axes[1 + 2 * i].get_title(loc="left") == f"{i + 1} {name}: position (rad)"
        assert not any(raw in text for text in texts(figure) for raw, name in zip(names, shown) if raw != name)
    finally:
        matplotlib.pyplot.close(figure)


def adaptive_run() -> SimulationResult:
    """An adaptive log of planar2 without a simulation: joint_run's and two entries of theta_hat."""
    base = joint_run(50, [30, 10])
    estimate = np.column_stack([1.0 + 0.5 * (1 - np.exp(-base.t)), 0.1 * base.t])
    return SimulationResult((*base.columns, "theta_hat.m2", "theta_hat.mx2"), np.column_stack([base.data, estimate]), "")


def task_run() -> SimulationResult:
    """A task-space log without a simulation: a circle of the tip and small errors."""
    base = joint_run(80, [1.0] * 6)
    angle = 2 * np.pi * base.t / 2
    x = np.column_stack([0.5 + 0.05 * np.cos(angle), 0.1 + 0.05 * np.sin(angle), 0.3 + 0 * angle, np.zeros((80, 3))])
    blocks = [x, x, 1e-4 * np.outer(np.exp(-base.t), np.ones(6))]
    columns = (*base.columns, *(f"{name}{k + 1}" for name in ("x", "xr", "ex") for k in range(6)))
    return SimulationResult(columns, np.column_stack([base.data, *blocks]), "")


def test_adaptive_and_task_runs_keep_their_panels_under_the_title():
    planar2 = arm_spec("planar2")
    labels = plot.run_labels(planar2, "slotine_li, lambda = [10.0], kd = 10 M_ii(q0)", Payload(0.5))
    figure = plot.adaptive_figure(adaptive_run(), joint_run(50, [30, 10]), {"m2": 1.5}, labels)
    try:
        assert figure.get_suptitle() == ("planar2: slotine_li, lambda = [10.0], kd = 10 M_ii(q0)\n"
                                         "plant: payload 0.5 kg at (0, 0, 0) m on the body of joint 2")
        top, bottom = figure.axes
        assert top.get_yscale() == "log" and legend_labels(bottom) == ["theta_hat.m2", "theta_hat.mx2"]
    finally:
        matplotlib.pyplot.close(figure)
    ur5 = arm_spec("ur5")
    law = "osc, kp = [100.0], kv = [20.0], damping 0"
    figure = plot.task_figure(task_run(), plot.run_labels(ur5, law, None))
    try:
        assert figure.get_suptitle() == f"ur5: {law}\nplant: no payload"
        assert [axes.name for axes in figure.axes] == ["3d", "rectilinear", "rectilinear"]
    finally:
        matplotlib.pyplot.close(figure)
    # with the arm at the start: a second 3-D panel, the tip's path drawn in it too
    frame = plot.FramePose("tool0", np.array([0.5, 0.15, 0.3]), np.eye(3))
    arm = plot.ArmDrawing("ur5", (0.0,) * 6, (frame,), 0, np.array([[0, 0, 0], [0.5, 0.15, 0.3]]),
                          (plot.JointAxis("shoulder_pan_joint", np.zeros(3), np.array([0.0, 0.0, 1.0])),))
    figure = plot.task_figure(task_run(), plot.run_labels(ur5, law, None, arm=arm))
    try:
        assert [axes.name for axes in figure.axes] == ["3d", "3d", "rectilinear", "rectilinear"]
        path = task_run().block("x")[:, :3]
        assert any(np.array_equal(np.column_stack(line.get_data_3d()), path) for line in figure.axes[1].get_lines())
        rendered(figure)
    finally:
        matplotlib.pyplot.close(figure)


def test_simulate_hands_the_plot_the_runs_labels(tmp_path, monkeypatch, capsys):
    # the command's side alone: the run is a log made here (the C runtime's own run with
    # --plot is tests/simulate/test_closed_loop.py's), the plotter records what it is given
    from ctgen.commands import simulate

    seen = {}

    def capture(result, robot, path):
        seen["labels"] = robot
        path.write_bytes(b"\x89PNG\r\n\x1a\n")

    monkeypatch.setattr(simulate, "simulate_spec", lambda spec, settings: joint_run(50, [30, 10]))
    monkeypatch.setattr(plot, "errors_and_torques", capture)
    png = tmp_path / "run.png"
    argv = ["simulate", "planar2", "--kp", "64", "--kv", "16", "--plant-payload", "0.5,0.1,0,0", "--plot", str(png)]
    assert commands.main(argv) == 0
    labels = seen["labels"]
    assert isinstance(labels, plot.RunLabels)
    assert [j.name for j in labels.joints] == ["theta1", "theta2"]
    assert plot.title_text(labels) == ("planar2: ct_pd, kp = [64.0], kv = [16.0]\n"
                                       "plant: payload 0.5 kg at (0.1, 0, 0) m on the body of joint 2")
    assert png.exists() and f"wrote {png}" in capsys.readouterr().out
