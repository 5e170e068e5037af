"""Write small OpenSim 4.x models as ``.osim`` text (no OpenSim needed).

:func:`inverted_pendulum_osim` gives the model of the inverted-pendulum reflex
experiment: a rigid rod on a PinJoint (rotation about the ground's z axis,
θ = 0 upright, θ > 0 leaning towards −x) balanced by two Thelen2003Muscles
that run from the ground on either side of the pin to one point on the rod.
The file loads in OpenSim 4.6 (``opensim.Model(path).initSystem()``) and in
musco. ``python -m musco.tools.builder OUT.osim`` writes the bundled model
(``models/InvertedPendulum/inverted_pendulum_2muscles.osim``).
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import escape

__all__ = ["ArmPoleParameters", "InvertedPendulumParameters", "MuscleParameters", "PointOnLine", "add_pinned_body",
           "arm_pole_osim", "cylinder_inertia", "inverted_pendulum_osim", "set_coordinate_defaults",
           "set_transform_axis", "write_inverted_pendulum"]


def _num(x: float) -> str:
    return repr(float(x))


def _vec(v: tuple[float, ...]) -> str:
    return " ".join(_num(x) for x in v)


@dataclass(frozen=True)
class MuscleParameters:
    """Thelen 2003 muscle parameters (OpenSim's defaults where not stated)."""

    max_isometric_force: float = 1000.0  # [N]
    optimal_fiber_length: float = 0.15  # [m]
    tendon_slack_length: float = 0.06  # [m]
    pennation_angle_at_optimal: float = 0.0  # [rad]
    max_contraction_velocity: float = 10.0  # [optimal fibre lengths / s]
    activation_time_constant: float = 0.01  # [s]
    deactivation_time_constant: float = 0.04  # [s]
    minimum_activation: float = 0.01  # also the muscle's min_control
    default_activation: float = 0.05


@dataclass(frozen=True)
class InvertedPendulumParameters:
    """Geometry and inertia of the inverted pendulum (SI units).

    The rod (length ``rod_length``, mass ``mass``, uniform) stands on the pin
    at the ground origin; muscle ``left`` runs from the ground at
    (−``origin_offset``, 0, 0) and ``right`` from (+``origin_offset``, 0, 0) to
    the rod at height ``insertion_height``.
    """

    name: str = "inverted_pendulum_2muscles"
    mass: float = 2.0
    rod_length: float = 1.0
    origin_offset: float = 0.15
    insertion_height: float = 0.15
    default_angle: float = 0.0  # [rad]
    default_speed: float = 0.0  # [rad/s]
    angle_range: tuple[float, float] = (-math.pi / 2, math.pi / 2)
    gravity: float = 9.80665
    muscle: MuscleParameters = MuscleParameters()


def _frame(name: str, parent: str) -> str:
    return f"""<PhysicalOffsetFrame name="{name}">
\t\t\t\t\t\t\t<socket_parent>{parent}</socket_parent>
\t\t\t\t\t\t\t<translation>0 0 0</translation>
\t\t\t\t\t\t\t<orientation>0 0 0</orientation>
\t\t\t\t\t\t</PhysicalOffsetFrame>"""


def _muscle(name: str, origin: tuple[float, float, float], insertion: tuple[float, float, float],
            m: MuscleParameters) -> str:
    return f"""\t\t\t\t<Thelen2003Muscle name="{name}">
\t\t\t\t\t<appliesForce>true</appliesForce>
\t\t\t\t\t<min_control>{_num(m.minimum_activation)}</min_control>
\t\t\t\t\t<max_control>1</max_control>
\t\t\t\t\t<GeometryPath name="geometrypath">
\t\t\t\t\t\t<PathPointSet>
\t\t\t\t\t\t\t<objects>
\t\t\t\t\t\t\t\t<PathPoint name="{name}-origin">
\t\t\t\t\t\t\t\t\t<socket_parent_frame>/ground</socket_parent_frame>
\t\t\t\t\t\t\t\t\t<location>{_vec(origin)}</location>
\t\t\t\t\t\t\t\t</PathPoint>
\t\t\t\t\t\t\t\t<PathPoint name="{name}-insertion">
\t\t\t\t\t\t\t\t\t<socket_parent_frame>/bodyset/rod</socket_parent_frame>
\t\t\t\t\t\t\t\t\t<location>{_vec(insertion)}</location>
\t\t\t\t\t\t\t\t</PathPoint>
\t\t\t\t\t\t\t</objects>
\t\t\t\t\t\t\t<groups />
\t\t\t\t\t\t</PathPointSet>
\t\t\t\t\t\t<PathWrapSet>
\t\t\t\t\t\t\t<objects />
\t\t\t\t\t\t\t<groups />
\t\t\t\t\t\t</PathWrapSet>
\t\t\t\t\t</GeometryPath>
\t\t\t\t\t<optimal_force>1</optimal_force>
\t\t\t\t\t<max_isometric_force>{_num(m.max_isometric_force)}</max_isometric_force>
\t\t\t\t\t<optimal_fiber_length>{_num(m.optimal_fiber_length)}</optimal_fiber_length>
\t\t\t\t\t<tendon_slack_length>{_num(m.tendon_slack_length)}</tendon_slack_length>
\t\t\t\t\t<pennation_angle_at_optimal>{_num(m.pennation_angle_at_optimal)}</pennation_angle_at_optimal>
\t\t\t\t\t<max_contraction_velocity>{_num(m.max_contraction_velocity)}</max_contraction_velocity>
\t\t\t\t\t<ignore_tendon_compliance>false</ignore_tendon_compliance>
\t\t\t\t\t<ignore_activation_dynamics>false</ignore_activation_dynamics>
\t\t\t\t\t<default_activation>{_num(m.default_activation)}</default_activation>
\t\t\t\t\t<default_fiber_length>{_num(m.optimal_fiber_length)}</default_fiber_length>
\t\t\t\t\t<activation_time_constant>{_num(m.activation_time_constant)}</activation_time_constant>
\t\t\t\t\t<deactivation_time_constant>{_num(m.deactivation_time_constant)}</deactivation_time_constant>
\t\t\t\t</Thelen2003Muscle>
"""


def inverted_pendulum_osim(p: InvertedPendulumParameters = InvertedPendulumParameters()) -> str:
    """The ``.osim`` text of the two-muscle inverted pendulum ``p``."""
    if not (p.mass > 0 and p.rod_length > 0 and p.origin_offset > 0 and 0 < p.insertion_height <= p.rod_length):
        raise ValueError("mass, rod_length, origin_offset must be positive and 0 < insertion_height <= rod_length")
    half = p.rod_length / 2
    i_com = p.mass * p.rod_length**2 / 12  # uniform thin rod about its centre, x and z axes
    i_axial = 1e-3 * i_com  # thin rod: nearly none about its own axis (positive for a valid inertia)
    ins = (0.0, p.insertion_height, 0.0)
    credits = "written for musco (musco.tools.builder.inverted_pendulum_osim)"
    muscles = (_muscle("left", (-p.origin_offset, 0.0, 0.0), ins, p.muscle)
               + _muscle("right", (p.origin_offset, 0.0, 0.0), ins, p.muscle))
    return f"""<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
\t<Model name="{escape(p.name)}">
\t\t<credits>{escape(credits)}</credits>
\t\t<publications>none</publications>
\t\t<length_units>meters</length_units>
\t\t<force_units>N</force_units>
\t\t<gravity>0 {_num(-p.gravity)} 0</gravity>
\t\t<Ground name="ground" />
\t\t<BodySet name="bodyset">
\t\t\t<objects>
\t\t\t\t<Body name="rod">
\t\t\t\t\t<mass>{_num(p.mass)}</mass>
\t\t\t\t\t<mass_center>0 {_num(half)} 0</mass_center>
\t\t\t\t\t<inertia>{_num(i_com)} {_num(i_axial)} {_num(i_com)} 0 0 0</inertia>
\t\t\t\t</Body>
\t\t\t</objects>
\t\t\t<groups />
\t\t</BodySet>
\t\t<JointSet name="jointset">
\t\t\t<objects>
\t\t\t\t<PinJoint name="ankle">
\t\t\t\t\t<socket_parent_frame>ground_offset</socket_parent_frame>
\t\t\t\t\t<socket_child_frame>rod_offset</socket_child_frame>
\t\t\t\t\t<coordinates>
\t\t\t\t\t\t<Coordinate name="theta">
\t\t\t\t\t\t\t<default_value>{_num(p.default_angle)}</default_value>
\t\t\t\t\t\t\t<default_speed_value>{_num(p.default_speed)}</default_speed_value>
\t\t\t\t\t\t\t<range>{_vec(p.angle_range)}</range>
\t\t\t\t\t\t\t<clamped>false</clamped>
\t\t\t\t\t\t\t<locked>false</locked>
\t\t\t\t\t\t</Coordinate>
\t\t\t\t\t</coordinates>
\t\t\t\t\t<frames>
\t\t\t\t\t\t{_frame("ground_offset", "/ground")}
\t\t\t\t\t\t{_frame("rod_offset", "/bodyset/rod")}
\t\t\t\t\t</frames>
\t\t\t\t</PinJoint>
\t\t\t</objects>
\t\t\t<groups />
\t\t</JointSet>
\t\t<ForceSet name="forceset">
\t\t\t<objects>
{muscles}\t\t\t</objects>
\t\t\t<groups />
\t\t</ForceSet>
\t</Model>
</OpenSimDocument>
"""


def write_inverted_pendulum(out: str | os.PathLike[str],
                            p: InvertedPendulumParameters = InvertedPendulumParameters()) -> Path:
    """Writes :func:`inverted_pendulum_osim` to ``out``; returns its path."""
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(inverted_pendulum_osim(p), encoding="utf-8", newline="\n")
    return path


# --------------------------------------------------------------------------- adding to an existing model


@dataclass(frozen=True)
class PointOnLine:
    """A PointOnLineConstraint: ``point_on_follower`` of ``follower_body`` stays on the line through
    ``point_on_line`` (in ``line_body``) along ``line_direction`` (in ``line_body``)."""

    name: str
    line_body: str  # a component path, e.g. "/ground"
    line_direction: tuple[float, float, float]
    point_on_line: tuple[float, float, float]
    follower_body: str  # e.g. "/bodyset/r_ulna_radius_hand"
    point_on_follower: tuple[float, float, float]


def cylinder_inertia(mass: float, length: float, radius: float) -> tuple[float, float, float]:
    """Inertia (Ixx, Iyy, Izz) of a uniform solid cylinder about its centre, axis along y."""
    transverse = mass * (3 * radius**2 + length**2) / 12
    return (transverse, mass * radius**2 / 2, transverse)


def _insert_into_set(text: str, set_tag: str, items: str) -> str:
    """``items`` appended to the ``<objects>`` of the model's ``<set_tag>`` (created if needed)."""
    start = text.find(f"<{set_tag}")
    if start < 0:
        end_model = text.rfind("</Model>")
        if end_model < 0:
            raise ValueError("not an .osim model: no </Model>")
        block = f"\t\t<{set_tag} name=\"{set_tag.lower()}\">\n\t\t\t<objects>\n{items}\t\t\t</objects>\n\t\t\t<groups />\n\t\t</{set_tag}>\n\t"
        return text[:end_model] + block + text[end_model:]
    close = text.find(f"</{set_tag}>", start)
    head = text.find(">", start)
    if close < 0 or head < 0:
        raise ValueError(f"malformed <{set_tag}>")
    if text[head - 1] == "/":  # <ConstraintSet name="..."/>
        tag = text[start:head - 1].rstrip()
        return text[:start] + f"{tag}>\n\t\t\t<objects>\n{items}\t\t\t</objects>\n\t\t</{set_tag}>" + text[head + 1:]
    section = text[start:close]
    i = section.rfind("</objects>")
    if i >= 0:
        pos = start + i
        line = text.rfind("\n", 0, pos) + 1  # the start of the </objects> line (if only indentation precedes it)
        if text[line:pos].strip() == "":
            pos = line
        return text[:pos] + items + text[pos:]
    j = section.find("<objects />")
    if j < 0:
        j = section.find("<objects/>")
    if j < 0:
        raise ValueError(f"<{set_tag}> has no <objects>")
    pos = start + j
    empty = "<objects />" if section.startswith("<objects />", j) else "<objects/>"
    return text[:pos] + f"<objects>\n{items}\t\t\t</objects>" + text[pos + len(empty):]


def set_coordinate_defaults(text: str, defaults: dict[str, float]) -> str:
    """The model text with each named coordinate's ``default_value`` set."""
    import re

    for coord, value in defaults.items():
        m = re.search(r'<Coordinate\s+name="' + re.escape(coord) + r'"\s*>(.*?)</Coordinate>', text, re.S)
        if m is None:
            raise ValueError(f"no coordinate {coord!r} in the model")
        block, k = re.subn(r"<default_value>[^<]*</default_value>", f"<default_value>{_num(value)}</default_value>",
                           m.group(1), count=1)
        if k == 0:
            block = f"<default_value>{_num(value)}</default_value>" + block
        text = text[: m.start(1)] + block + text[m.end(1):]
    return text


def set_transform_axis(text: str, joint: str, transform_axis: str, axis: tuple[float, float, float]) -> str:
    """The model text with the ``axis`` of TransformAxis ``transform_axis`` of CustomJoint ``joint`` replaced."""
    import re

    m = re.search(r'<CustomJoint\s+name="' + re.escape(joint) + r'"\s*>(.*?)</CustomJoint>', text, re.S)
    if m is None:
        raise ValueError(f"no CustomJoint {joint!r} in the model")
    block, k = re.subn(r'(<TransformAxis\s+name="' + re.escape(transform_axis) + r'"\s*>.*?<axis>)[^<]*(</axis>)',
                       lambda a: a.group(1) + _vec(axis) + a.group(2), m.group(1), count=1, flags=re.S)
    if k == 0:
        raise ValueError(f"CustomJoint {joint!r} has no TransformAxis {transform_axis!r}")
    return text[: m.start(1)] + block + text[m.end(1):]


def add_pinned_body(text: str, *, body: str, mass: float, mass_center: tuple[float, float, float],
                    inertia: tuple[float, float, float], parent: str, joint: str, coordinate: str,
                    location_in_parent: tuple[float, float, float],
                    orientation_in_parent: tuple[float, float, float] = (0.0, 0.0, 0.0),
                    location_in_child: tuple[float, float, float] = (0.0, 0.0, 0.0),
                    default_angle: float = 0.0, default_speed: float = 0.0,
                    angle_range: tuple[float, float] = (-math.pi, math.pi),
                    constraint: PointOnLine | None = None) -> str:
    """``text`` (an OpenSim 4 ``.osim``) with a new body ``body`` on a PinJoint ``joint`` to ``parent``
    (a component path such as ``/bodyset/r_ulna_radius_hand``), rotating about the z axis of a frame
    at ``location_in_parent`` with body-fixed XYZ ``orientation_in_parent`` [rad]; the child frame is
    at ``location_in_child`` of the new body (same orientation as the body). ``inertia`` is the
    principal moments about the centre of mass. With ``constraint`` a PointOnLineConstraint is added.
    """
    if not (mass > 0 and all(i > 0 for i in inertia)):
        raise ValueError("mass and inertia must be positive")
    if f'name="{body}"' in text or f'name="{joint}"' in text or f'name="{coordinate}"' in text:
        raise ValueError(f"the model already has a component named {body!r}, {joint!r} or {coordinate!r}")
    pname = parent.rsplit("/", 1)[-1]
    body_xml = f"""\t\t\t\t<Body name="{escape(body)}">
\t\t\t\t\t<mass>{_num(mass)}</mass>
\t\t\t\t\t<mass_center>{_vec(mass_center)}</mass_center>
\t\t\t\t\t<inertia>{_vec(inertia)} 0 0 0</inertia>
\t\t\t\t</Body>
"""
    joint_xml = f"""\t\t\t\t<PinJoint name="{escape(joint)}">
\t\t\t\t\t<socket_parent_frame>{escape(pname)}_{escape(joint)}_offset</socket_parent_frame>
\t\t\t\t\t<socket_child_frame>{escape(body)}_{escape(joint)}_offset</socket_child_frame>
\t\t\t\t\t<coordinates>
\t\t\t\t\t\t<Coordinate name="{escape(coordinate)}">
\t\t\t\t\t\t\t<default_value>{_num(default_angle)}</default_value>
\t\t\t\t\t\t\t<default_speed_value>{_num(default_speed)}</default_speed_value>
\t\t\t\t\t\t\t<range>{_vec(angle_range)}</range>
\t\t\t\t\t\t\t<clamped>false</clamped>
\t\t\t\t\t\t\t<locked>false</locked>
\t\t\t\t\t\t</Coordinate>
\t\t\t\t\t</coordinates>
\t\t\t\t\t<frames>
\t\t\t\t\t\t<PhysicalOffsetFrame name="{escape(pname)}_{escape(joint)}_offset">
\t\t\t\t\t\t\t<socket_parent>{escape(parent)}</socket_parent>
\t\t\t\t\t\t\t<translation>{_vec(location_in_parent)}</translation>
\t\t\t\t\t\t\t<orientation>{_vec(orientation_in_parent)}</orientation>
\t\t\t\t\t\t</PhysicalOffsetFrame>
\t\t\t\t\t\t<PhysicalOffsetFrame name="{escape(body)}_{escape(joint)}_offset">
\t\t\t\t\t\t\t<socket_parent>/bodyset/{escape(body)}</socket_parent>
\t\t\t\t\t\t\t<translation>{_vec(location_in_child)}</translation>
\t\t\t\t\t\t\t<orientation>0 0 0</orientation>
\t\t\t\t\t\t</PhysicalOffsetFrame>
\t\t\t\t\t</frames>
\t\t\t\t</PinJoint>
"""
    text = _insert_into_set(text, "BodySet", body_xml)
    text = _insert_into_set(text, "JointSet", joint_xml)
    if constraint is not None:
        c = constraint
        c_xml = f"""\t\t\t\t<PointOnLineConstraint name="{escape(c.name)}">
\t\t\t\t\t<isEnforced>true</isEnforced>
\t\t\t\t\t<socket_line_body>{escape(c.line_body)}</socket_line_body>
\t\t\t\t\t<socket_follower_body>{escape(c.follower_body)}</socket_follower_body>
\t\t\t\t\t<line_direction_vec>{_vec(c.line_direction)}</line_direction_vec>
\t\t\t\t\t<point_on_line>{_vec(c.point_on_line)}</point_on_line>
\t\t\t\t\t<point_on_follower>{_vec(c.point_on_follower)}</point_on_follower>
\t\t\t\t</PointOnLineConstraint>
"""
        text = _insert_into_set(text, "ConstraintSet", c_xml)
    return text


@dataclass(frozen=True)
class ArmPoleParameters:
    """The arm-and-pole experiment on arm26 (SI units, radians).

    The arm starts with the shoulder at ``shoulder_elev`` and the elbow at ``elbow_flex`` (forearm
    horizontal); a uniform solid cylinder (``pole_mass``, ``pole_length``, ``pole_radius``) stands on
    a PinJoint at ``hand_point`` of ``r_ulna_radius_hand``, upright at ``pole_angle`` = 0. The hand
    point is held on a horizontal ground line through its start position ``hand_start`` along
    ``line_direction`` (the horizontal direction in the plane of the arm's motion at the start pose).
    ``pin_orientation`` (body-fixed XYZ in the hand's frame) makes the pin frame's y axis vertical and
    its x axis the line direction at the start pose, so the pole swings in the vertical plane of the
    line. ``hand_start``, ``line_direction`` and ``pin_orientation`` were computed with OpenSim 4.6
    from arm26 at the start pose (``tests/test_scenarios.py`` checks them).
    """

    name: str = "arm26_pole"
    shoulder_elev: float = 0.0
    elbow_flex: float = math.pi / 2
    pole_mass: float = 10.0
    pole_length: float = 0.30
    pole_radius: float = 0.025
    hand_point: tuple[float, float, float] = (0.0, -0.24, 0.0)
    hand_start: tuple[float, float, float] = (0.22855499999999998, 0.5026, 0.1577)
    line_direction: tuple[float, float, float] = (1.0, 0.0, 0.0)
    pin_orientation: tuple[float, float, float] = (0.0, 0.0, -math.pi / 2)
    pole_angle_range: tuple[float, float] = (-math.pi / 2, math.pi / 2)
    planar_arm: bool = True


def arm_pole_osim(arm26_text: str, p: ArmPoleParameters = ArmPoleParameters()) -> str:
    """The arm-and-pole model: ``arm26_text`` (``models/Arm26/arm26.osim``) with the pole, its pin
    joint ``hand_pole`` (coordinate ``pole_angle``) and the PointOnLineConstraint ``hand_on_line``."""
    import re

    text = set_coordinate_defaults(arm26_text, {"r_shoulder_elev": p.shoulder_elev, "r_elbow_flex": p.elbow_flex})
    if p.planar_arm:  # shoulder and elbow about the ground z axis (arm26 tilts them 3.4° and 3.7° apart)
        for joint in ("r_shoulder", "r_elbow"):
            text = set_transform_axis(text, joint, "rotation1", (0.0, 0.0, 1.0))
            text = set_transform_axis(text, joint, "rotation3", (1.0, 0.0, 0.0))
    text = re.sub(r'<Model name="[^"]*">', f'<Model name="{escape(p.name)}">', text, count=1)
    text = re.sub(r"<credits>(.*?)</credits>",
                  lambda m: f"<credits>{m.group(1)} Pole and point-on-line constraint added by musco "
                            f"(musco.tools.builder.arm_pole_osim).</credits>", text, count=1, flags=re.S)
    return add_pinned_body(
        text, body="pole", mass=p.pole_mass, mass_center=(0.0, p.pole_length / 2, 0.0),
        inertia=cylinder_inertia(p.pole_mass, p.pole_length, p.pole_radius),
        parent="/bodyset/r_ulna_radius_hand", joint="hand_pole", coordinate="pole_angle",
        location_in_parent=p.hand_point, orientation_in_parent=p.pin_orientation,
        angle_range=p.pole_angle_range,
        constraint=PointOnLine("hand_on_line", "/ground", p.line_direction, p.hand_start,
                               "/bodyset/r_ulna_radius_hand", p.hand_point))


if __name__ == "__main__":  # pragma: no cover
    if len(sys.argv) > 1 and sys.argv[1] == "--arm-pole":
        src, dst = Path(sys.argv[2]), Path(sys.argv[3])
        dst.parent.mkdir(parents=True, exist_ok=True)
        dst.write_text(arm_pole_osim(src.read_text(encoding="utf-8")), encoding="utf-8", newline="\n")
        print(dst)
    else:
        print(write_inverted_pendulum(sys.argv[1] if len(sys.argv) > 1 else "inverted_pendulum_2muscles.osim",
                                      InvertedPendulumParameters(default_speed=-2.0)))
