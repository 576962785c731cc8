"""``ctgen draw SPEC [--q V] -o F.png``: the frames drawn are where the generated fk puts
them, which is where independent references put them (the planar arm's closed form,
Pinocchio's oMf for the UR5); names reach the figure through plot_text; bad input is one
line, exit 2, and an existing output survives."""

from __future__ import annotations

import io
import math
import warnings

import matplotlib
import numpy as np
import pytest
from conftest import arm_spec

import ctgen.spec
from ctgen import commands
from ctgen.commands import draw
from ctgen.common.text import xml_attribute
from ctgen.simulate import drawing as drawings
from ctgen.simulate import plot

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: Exact in theory; the generated C and the references round differently.
TOLERANCE = 1e-12


def _status(argv) -> int:
    try:
        return commands.main(argv)
    except SystemExit as exc:  # argparse's own errors
        return exc.code


def test_planar2s_frames_are_the_closed_form(capsys, tmp_path):
    # Lewis et al. Example 2.2-2: x = a1 c1 + a2 c12, y = a1 s1 + a2 s12 (a1 = a2 = 1 m)
    q1, q2 = 0.3, -1.1
    drawing = drawings.arm_drawing(arm_spec("planar2"), [q1, q2])
    elbow = [math.cos(q1), math.sin(q1), 0.0]
    tip = [math.cos(q1) + math.cos(q1 + q2), math.sin(q1) + math.sin(q1 + q2), 0.0]
    assert [f.name for f in drawing.frames] == ["theta1", "theta2"] and drawing.tip == 1
    np.testing.assert_allclose(drawing.frames[0].position, elbow, atol=TOLERANCE)
    np.testing.assert_allclose(drawing.frames[1].position, tip, atol=TOLERANCE)
    # the frame's x axis along its link, z out of the plane
    np.testing.assert_allclose(drawing.frames[1].rotation[:, 0], [math.cos(q1 + q2), math.sin(q1 + q2), 0],
                               atol=TOLERANCE)
    np.testing.assert_allclose(drawing.links, [[0, 0, 0], elbow, tip, tip], atol=TOLERANCE)
    # the joint axes: z through the base and through the elbow
    for axis, point in zip(drawing.axes, ([0, 0, 0], elbow)):
        np.testing.assert_allclose(axis.direction, [0, 0, 1], atol=TOLERANCE)
        np.testing.assert_allclose(axis.point, point, atol=TOLERANCE)
    # the command: the default posture said, the PNG written
    out = tmp_path / "planar2.png"
    assert commands.main(["draw", "planar2", "-o", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "planar2: 2 frames at --q 0.0,0.0 (0: no joint has a range)"
    assert lines[1] == "tip 'theta2' at (2, 0, 0) m" and lines[-1] == f"wrote {out}"
    assert out.read_bytes()[:8] == PNG_MAGIC


def test_the_figure_draws_the_frames_where_the_drawing_has_them():
    drawing = drawings.arm_drawing(arm_spec("planar2"), [0.3, -1.1])
    figure = plot.arm_figure(drawing, drawings.SOURCE)
    try:
        (space,) = figure.axes
        lines = [np.column_stack(line.get_data_3d()) for line in space.get_lines()]
        assert any(np.array_equal(line, drawing.links) for line in lines)  # the links
        for frame in drawing.frames:  # three axes from every origin
            starts = [line for line in lines if len(line) == 2 and np.allclose(line[0], frame.position)]
            assert len(starts) >= 3
        spans = [np.ptp(limits) for limits in (space.get_xlim(), space.get_ylim(), space.get_zlim())]
        assert max(spans) - min(spans) < 1e-9  # one scale on all axes
        assert "tip theta2" in [text.get_text() for text in space.texts]
        assert figure.get_suptitle().startswith("planar2: 2 frames at q = [0.3, -1.1] (rad or m)\n")
    finally:
        matplotlib.pyplot.close(figure)


@pytest.mark.slow
def test_the_ur5s_frames_are_pinocchios():
    pytest.importorskip("pinocchio")
    from ctgen.verify.pinocchio_reference import reference_for

    spec = arm_spec("ur5")
    q = [0.3, -1.2, 1.4, -0.8, 0.5, 0.4]
    drawing = drawings.arm_drawing(spec, q)
    reference = reference_for(spec)
    compared = 0
    for frame in drawing.frames:
        try:
            p, R, J, _ = reference.frame(frame.name, q, np.zeros(6))
        except KeyError:
            continue
        np.testing.assert_allclose(frame.position, p, atol=TOLERANCE, err_msg=frame.name)
        np.testing.assert_allclose(frame.rotation, R, atol=TOLERANCE, err_msg=frame.name)
        compared += 1
    assert compared == len(drawing.frames) == 11
    assert drawing.frames[drawing.tip].name == "ee_link"
    # each joint's axis is Pinocchio's: its direction (the angular column of Pinocchio's J of
    # the tip), and the origin of Pinocchio's joint frame on the line
    _, _, J, _ = reference.frame("ee_link", q, np.zeros(6))
    data = reference.data
    for j, axis in enumerate(drawing.axes):
        np.testing.assert_allclose(axis.direction, J[3:, j], atol=TOLERANCE)
        offset = data.oMi[j + 1].translation - axis.point
        assert np.linalg.norm(offset - axis.direction * (axis.direction @ offset)) < TOLERANCE


def test_the_default_posture_is_the_middle_of_each_range():
    ur5 = arm_spec("ur5")
    q, source = drawings.default_posture(ur5)
    assert q == [0.5 * (j.lower + j.upper) for j in ur5.joints] and source == "the middle of each joint's range"
    assert draw.posture(ur5, [0.5]) == ([0.5] * 6, "as given by --q")


HOSTILE_JOINT = "j$\\frac{1}{$ */"
HOSTILE_LINK = "tool \u95a2\u7bc0 $x$"


def hostile_urdf() -> str:
    return f"""<robot name="arm">
  <link name="base"/>
  <link name="upper"><inertial><origin xyz="0 0 0.2"/><mass value="2.0"/>
    <inertia ixx="0.03" iyy="0.03" izz="0.002"/></inertial></link>
  <link name="{xml_attribute(HOSTILE_LINK)}"><inertial><origin xyz="0.1 0 0"/><mass value="1.0"/>
    <inertia ixx="0.001" iyy="0.004" izz="0.004"/></inertial></link>
  <joint name="{xml_attribute(HOSTILE_JOINT)}" type="revolute"><parent link="base"/><child link="upper"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="1" effort="50" velocity="2"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="{xml_attribute(HOSTILE_LINK)}"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/></joint>
</robot>
"""


def test_hostile_names_are_escaped_in_the_drawing(tmp_path, capsys):
    # a joint and the tip link whose names are no C names and would be mathtext, CJK
    path = tmp_path / "arm.urdf"
    path.write_text(hostile_urdf(), encoding="utf-8")
    out = tmp_path / "arm.png"
    assert commands.main(["draw", str(path), "-o", str(out)]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first == "arm: 3 frames at --q -0.5,0.0 (the middle of the range of joints 1, 0 for the others)"
    spec = ctgen.spec.load(str(path))
    drawing = drawings.arm_drawing(spec, [-0.5, 0.0])
    assert [a.name for a in drawing.axes] == [HOSTILE_JOINT, "elbow"]
    assert drawing.frames[drawing.tip].name == HOSTILE_LINK
    figure = plot.arm_figure(drawing, drawings.SOURCE)
    try:
        shown = [text.get_text() for text in figure.axes[0].texts]
        assert f"1 {plot.plot_text(HOSTILE_JOINT)}" in shown and f"tip {plot.plot_text(HOSTILE_LINK)}" in shown
        assert not any(HOSTILE_JOINT in text or HOSTILE_LINK in text for text in shown)
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a missing glyph would warn
            figure.savefig(io.BytesIO(), format="png", dpi=30)
    finally:
        matplotlib.pyplot.close(figure)


@pytest.mark.parametrize("argv, message", [
    (["draw", "egeland3", "-o", "{out}"], "egeland3 (built-in): an explicit-dynamics spec has no chain"),
    (["draw", "planar2", "--q", "1,2,3", "-o", "{out}"], "--q: expected 1 or 2 values"),
    (["draw", "planar2", "--q", "1e9", "-o", "{out}"], "--q: every value must be at most 1000"),
    (["draw", "planar2", "--q", "nan", "-o", "{out}"], "--q: non-finite value"),
    (["draw", "planar2", "-o", "{folder}/arm.txt"], "must end in .png"),
    (["draw", "planar2", "-o", "{folder}/missing/arm.png"], "does not exist"),
    (["draw", "planar2"], "the following arguments are required: -o/--output"),
])
def test_bad_input_is_one_line_and_leaves_the_output_as_it_was(argv, message, tmp_path, capsys):
    out = tmp_path / "arm.png"
    out.write_bytes(b"the previous drawing")
    argv = [a.format(out=out, folder=tmp_path) for a in argv]
    assert _status(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert out.read_bytes() == b"the previous drawing"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm.png"]


def test_a_drawing_that_fails_leaves_the_file_it_would_replace(tmp_path, capsys, monkeypatch):
    out = tmp_path / "arm.png"
    out.write_bytes(b"the previous drawing")

    def broken(drawing, source, path):
        path.write_bytes(b"half a PNG")
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setattr(plot, "write_arm", broken)
    assert commands.main(["draw", "planar2", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "No space left on device" in err[0]
    assert out.read_bytes() == b"the previous drawing"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["arm.png"]  # no temporary left
