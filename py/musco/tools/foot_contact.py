"""Foot–ground contact for gait models: five spheres under each foot and a
ground half-space, joined by one OpenSim ``HuntCrossleyForce``.

The spheres sit at the medial and lateral heel, the first and fifth
metatarsal heads and the toe tip, the contact sites of Anderson & Pandy
(2001, *J Biomech Eng* 123:381; the 1999 model's foot–ground springs),
placed in the ``calcn`` and ``toes`` frames of OpenSim's gait2392-family
models so that, in the model's default pose, each sphere just touches the
ground. The default material is skin (heel pad) on concrete:

* ``stiffness`` 2 MPa (plane-strain modulus of the heel pad, Hunt–Crossley
  stiffness), ``dissipation`` 1 s/m;
* ``static_friction`` 0.9, ``dynamic_friction`` 0.8, ``viscous_friction`` 0
  (rubber-like skin on dry concrete), ``transition_velocity`` 0.05 m/s.

Every value can be overridden. The output loads in OpenSim 4.6 unchanged
(the text of the input is kept; only the contact elements are added).
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, replace
from pathlib import Path

__all__ = ["FootContactParameters", "FootSphere", "add_foot_contact", "default_foot_spheres"]


@dataclass(frozen=True)
class FootSphere:
    """One contact sphere: ``name``, the body it is fixed to, its centre in
    that body's frame [m] and its radius [m]."""

    name: str
    body: str
    location: tuple[float, float, float]
    radius: float


@dataclass(frozen=True)
class FootContactParameters:
    """Hunt–Crossley material and friction of the foot–ground contact."""

    stiffness: float = 2.0e6
    dissipation: float = 1.0
    static_friction: float = 0.9
    dynamic_friction: float = 0.8
    viscous_friction: float = 0.0
    transition_velocity: float = 0.05
    radius: float = 0.02
    floor_name: str = "floor"
    force_name: str = "foot_ground_contact"
    spheres: tuple[FootSphere, ...] | None = None

    def validate(self) -> None:
        for name in ("stiffness", "dissipation", "static_friction", "dynamic_friction",
                     "viscous_friction", "transition_velocity", "radius"):
            v = getattr(self, name)
            if not (v == v and v >= 0 and v != float("inf")):
                raise ValueError(f"foot contact: {name} must be finite and non-negative, got {v}")
        if self.stiffness <= 0 or self.transition_velocity <= 0 or self.radius <= 0:
            raise ValueError("foot contact: stiffness, transition_velocity and radius must be positive")
        if self.dynamic_friction > self.static_friction:
            raise ValueError("foot contact: dynamic_friction must not exceed static_friction")


# Sites in the right foot's frames (x forward, y up, z to the right); the
# left foot mirrors z. Heights: the sole is 0.0161 m below the calcn origin
# and 0.0141 m below the toes origin in gait2392's default pose.
_SITES_R = (
    ("heel_medial", "calcn", (0.020, -0.0161, -0.018)),
    ("heel_lateral", "calcn", (0.020, -0.0161, 0.012)),
    ("mt1", "calcn", (0.170, -0.0161, -0.030)),
    ("mt5", "calcn", (0.150, -0.0161, 0.055)),
    ("toe", "toes", (0.060, -0.0141, 0.000)),
)


def default_foot_spheres(radius: float = 0.02) -> tuple[FootSphere, ...]:
    """The ten default spheres (five per foot), touching the ground in the
    default pose of gait2392-family models."""
    out = []
    for side, zsign in (("r", 1.0), ("l", -1.0)):
        for site, body, (x, y_sole, z) in _SITES_R:
            out.append(FootSphere(f"{side}_{site}", f"{body}_{side}", (x, y_sole + radius, zsign * z), radius))
    return tuple(out)


def _num(v: float) -> str:
    return repr(float(v))


def _sphere_xml(s: FootSphere, indent: str) -> str:
    x, y, z = s.location
    return (f"{indent}<ContactSphere name=\"{s.name}\">\n"
            f"{indent}\t<socket_frame>/bodyset/{s.body}</socket_frame>\n"
            f"{indent}\t<location>{_num(x)} {_num(y)} {_num(z)}</location>\n"
            f"{indent}\t<orientation>0 0 0</orientation>\n"
            f"{indent}\t<radius>{_num(s.radius)}</radius>\n"
            f"{indent}</ContactSphere>\n")


def _floor_xml(name: str, indent: str) -> str:
    # OpenSim's half-space is x > 0 of its frame; rotating by −π/2 about z
    # makes ground's +y its outward normal (the floor is the plane y = 0).
    return (f"{indent}<ContactHalfSpace name=\"{name}\">\n"
            f"{indent}\t<socket_frame>/ground</socket_frame>\n"
            f"{indent}\t<location>0 0 0</location>\n"
            f"{indent}\t<orientation>0 0 -1.5707963267948966</orientation>\n"
            f"{indent}</ContactHalfSpace>\n")


def _force_xml(p: FootContactParameters, spheres: tuple[FootSphere, ...], indent: str) -> str:
    geoms = " ".join([p.floor_name] + [s.name for s in spheres])
    i1, i2, i3 = indent + "\t", indent + "\t\t", indent + "\t\t\t"
    return (f"{indent}<HuntCrossleyForce name=\"{p.force_name}\">\n"
            f"{i1}<HuntCrossleyForce::ContactParametersSet name=\"contact_parameters\">\n"
            f"{i2}<objects>\n"
            f"{i3}<HuntCrossleyForce::ContactParameters>\n"
            f"{i3}\t<geometry>{geoms}</geometry>\n"
            f"{i3}\t<stiffness>{_num(p.stiffness)}</stiffness>\n"
            f"{i3}\t<dissipation>{_num(p.dissipation)}</dissipation>\n"
            f"{i3}\t<static_friction>{_num(p.static_friction)}</static_friction>\n"
            f"{i3}\t<dynamic_friction>{_num(p.dynamic_friction)}</dynamic_friction>\n"
            f"{i3}\t<viscous_friction>{_num(p.viscous_friction)}</viscous_friction>\n"
            f"{i3}</HuntCrossleyForce::ContactParameters>\n"
            f"{i2}</objects>\n"
            f"{i2}<groups />\n"
            f"{i1}</HuntCrossleyForce::ContactParametersSet>\n"
            f"{i1}<transition_velocity>{_num(p.transition_velocity)}</transition_velocity>\n"
            f"{indent}</HuntCrossleyForce>\n")


def _insert_objects(text: str, set_tag: str, xml: str, path: str) -> str:
    """Inserts ``xml`` at the end of ``<set_tag>``'s own ``<objects>`` list
    (nested lists, e.g. a muscle's PathWrapSet, are skipped), creating the
    set before ``</Model>`` or its objects list if needed."""
    m = re.search(rf"<{set_tag}\b[^>]*?(/?)>", text)
    if m is None:
        end = text.rfind("</Model>")
        if end < 0:
            raise ValueError(f"{path}: no </Model> element")
        block = (f"\t<{set_tag} name=\"{set_tag.lower()}\">\n\t\t\t<objects>\n{xml}"
                 f"\t\t\t</objects>\n\t\t\t<groups />\n\t\t</{set_tag}>\n\t")
        return text[:end] + block + text[end:]
    if m.group(1) == "/":  # <ForceSet name="..."/>
        new = f"<{set_tag} name=\"{set_tag.lower()}\">\n\t\t\t<objects>\n{xml}\t\t\t</objects>\n\t\t</{set_tag}>"
        return text[:m.start()] + new + text[m.end():]
    first = re.compile(r"<objects\s*/>|<objects\s*>").search(text, m.end())
    if first is None:
        raise ValueError(f"{path}: <{set_tag}> has no <objects>")
    if first.group(0).endswith("/>"):
        return text[:first.start()] + "<objects>\n" + xml + "\t\t\t</objects>" + text[first.end():]
    # Find the matching </objects>, skipping nested lists.
    depth = 1
    tag = re.compile(r"<objects\s*/>|<objects\s*>|</objects\s*>")
    pos = first.end()
    while depth:
        t = tag.search(text, pos)
        if t is None:
            raise ValueError(f"{path}: unterminated <objects> in <{set_tag}>")
        if t.group(0).startswith("</"):
            depth -= 1
        elif not t.group(0).endswith("/>"):
            depth += 1
        pos = t.end()
        close = t.start()
    return text[:close] + xml + "\t\t\t" + text[close:]


def add_foot_contact(model_path: str | os.PathLike[str], out_path: str | os.PathLike[str],
                     params: FootContactParameters | None = None) -> Path:
    """Writes a copy of ``model_path`` with five contact spheres per foot, a
    ground half-space and a HuntCrossleyForce joining them; returns the path.

    Raises ``ValueError`` naming the file if the model lacks the foot bodies
    (``calcn_r``, ``toes_r``, ``calcn_l``, ``toes_l``, or those named by
    custom ``params.spheres``) or already has geometry of the same names.
    """
    p = params or FootContactParameters()
    p.validate()
    spheres = p.spheres if p.spheres is not None else default_foot_spheres(p.radius)
    src = Path(model_path)
    text = src.read_text(encoding="utf-8")
    for s in spheres:
        if not re.search(rf"<Body\s+name=\"{re.escape(s.body)}\"", text):
            raise ValueError(f"{src}: add-foot-contact needs a body named '{s.body}' (for sphere '{s.name}')")
    for name in [p.floor_name, p.force_name] + [s.name for s in spheres]:
        if re.search(rf"name=\"{re.escape(name)}\"", text):
            raise ValueError(f"{src}: the model already has a component named '{name}'")
    geom_xml = _floor_xml(p.floor_name, "\t\t\t\t") + "".join(_sphere_xml(s, "\t\t\t\t") for s in spheres)
    text = _insert_objects(text, "ContactGeometrySet", geom_xml, str(src))
    text = _insert_objects(text, "ForceSet", _force_xml(p, tuple(spheres), "\t\t\t\t"), str(src))
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding="utf-8")
    return out


def with_overrides(params: FootContactParameters, **kw: float) -> FootContactParameters:
    """``params`` with some fields replaced (CLI helper)."""
    return replace(params, **{k: v for k, v in kw.items() if v is not None})

