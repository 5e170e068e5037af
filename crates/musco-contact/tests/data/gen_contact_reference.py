#!/usr/bin/env python3
"""Reference contact forces from OpenSim 4.6 for the musco-contact tests.

Deterministic: fixed models, fixed grids, no randomness. Run from anywhere:

    python3 gen_contact_reference.py

Writes, next to this script:

* ``contact_configs.csv``  one row per model configuration (parameters).
* ``hc_reference.csv``     HuntCrossleyForce, one sphere vs. one half-space.
* ``smooth_reference.csv`` SmoothSphereHalfSpaceForce, same kind of grid.
* ``hc_set_reference.csv`` HuntCrossleyForce with two spheres in one force
  element (Simbody's contact ordering and early return).
* ``hc_ss_surfaces.csv`` / ``hc_ss_reference.csv`` HuntCrossleyForce with a
  half-space and spheres on three free bodies that also touch each other
  (sphere-sphere contacts, their place in Simbody's contact list, the early
  return before/after them, two overlapping spheres on one body).

Every kinematic input the Rust test needs is *read back from OpenSim* after
the state has been set (body origins, angular and linear velocities in
ground, sphere centres in ground, half-space frames in ground), so the grid
targets (depth, normal speed, slip speed) only steer the state; they are not
used as inputs by the test. The forces are OpenSim's ``getRecordValues``:
for each geometry (HuntCrossleyForce) or for sphere and half-space
(SmoothSphereHalfSpaceForce) the force on the geometry's body and the torque
about that body's origin, both in ground. A frictionless twin of each force
element (same stiffness and dissipation, zero friction) is evaluated in the
same state: its force is along the normal, so its torque pins the two
tangential coordinates of the point of application and, together with the
frictional force's torque, the whole point.
"""

import math
import os
import tempfile

import opensim as osim

HERE = os.path.dirname(os.path.abspath(__file__))
osim.Logger.removeFileSink()           # no opensim.log in the working directory
osim.Logger.setLevelString("warn")
PI = math.pi


# --------------------------------------------------------------------------
# small vector helpers (pure Python, deterministic)
def add(a, b):
    return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]


def sub(a, b):
    return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]


def scale(s, a):
    return [s * a[0], s * a[1], s * a[2]]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0]]


def v3(v):
    return [v.get(0), v.get(1), v.get(2)]


def fmt(x):
    return repr(float(x))


# --------------------------------------------------------------------------
# configurations
SPHERE_LOC = (0.02, -0.01, 0.015)      # sphere centre in the ball body
BALL_ROT = (0.3, -0.2, 0.5)            # ball FreeJoint rotation coordinates
PLATE_Q = (0.1, 0.05, -0.1, 0.0, -0.02, 0.01)
PLATE_U = (0.5, -0.3, 0.8, 0.1, 0.05, -0.2)
SPIN = (3.0, -5.0, 4.0)

# kind, radius, hs material (k,c,us,ud,uv), sphere material, vt,
# half-space (frame: 'ground'|'plate', location, orientation),
# smooth extras (cf, bd, bv) for the smooth kind.
CONFIGS = [
    dict(id=0, kind="hc", radius=0.05,
         hs=(1e6, 1.0, 0.9, 0.7, 0.3), sp=None, vt=0.1,
         frame="ground", loc=(0.0, 0.0, 0.0), ori=(0.0, 0.0, -PI / 2)),
    dict(id=1, kind="hc", radius=0.035,
         hs=(2e7, 0.3, 1.0, 0.6, 0.05), sp=(5e6, 1.5, 0.8, 0.5, 0.0), vt=0.05,
         frame="ground", loc=(0.1, -0.05, 0.2), ori=(0.25, -0.15, -PI / 2 + 0.2)),
    dict(id=2, kind="hc", radius=0.05,
         hs=(3e6, 0.8, 0.8, 0.4, 0.1), sp=(1e6, 0.4, 0.6, 0.6, 0.2), vt=0.2,
         frame="plate", loc=(0.05, 0.01, -0.03), ori=(0.1, 0.2, -PI / 2 - 0.1)),
    dict(id=3, kind="smooth", radius=0.05,
         hs=(1e6, 2.0, 0.8, 0.6, 0.2), sp=None, vt=0.2, smooth=(1e-5, 300.0, 50.0),
         frame="ground", loc=(0.0, 0.0, 0.0), ori=(0.0, 0.0, -PI / 2)),
    dict(id=4, kind="smooth", radius=0.04,
         hs=(3e6, 0.5, 0.9, 0.7, 0.1), sp=None, vt=0.1, smooth=(1e-4, 500.0, 20.0),
         frame="plate", loc=(0.05, 0.01, -0.03), ori=(0.3, -0.2, -PI / 2 + 0.3)),
]


def hc_params_xml(materials):
    """materials: list of (geometry names, (k, c, us, ud, uv))."""
    out = []
    for names, (k, c, us, ud, uv) in materials:
        out.append(
            "<HuntCrossleyForce::ContactParameters>"
            "<geometry>%s</geometry><stiffness>%s</stiffness>"
            "<dissipation>%s</dissipation><static_friction>%s</static_friction>"
            "<dynamic_friction>%s</dynamic_friction>"
            "<viscous_friction>%s</viscous_friction>"
            "</HuntCrossleyForce::ContactParameters>"
            % (" ".join(names), fmt(k), fmt(c), fmt(us), fmt(ud), fmt(uv)))
    return "".join(out)


def patch_hc(xml, force_name, materials, vt):
    """Replace the contact_parameters objects of HuntCrossleyForce force_name
    (the Python bindings do not wrap ContactParameters)."""
    start = xml.index('<HuntCrossleyForce name="%s">' % force_name)
    end = xml.index("</HuntCrossleyForce>", start)
    block = xml[start:end]
    o = block.index("<objects>") + len("<objects>")
    c = block.index("</objects>")
    block = block[:o] + hc_params_xml(materials) + block[c:]
    block = block.replace(
        "<HuntCrossleyForce name=\"%s\">" % force_name,
        "<HuntCrossleyForce name=\"%s\"><transition_velocity>%s</transition_velocity>"
        % (force_name, fmt(vt)), 1)
    return xml[:start] + block + xml[end:]


def free_body(model, name):
    b = osim.Body(name, 1.0, osim.Vec3(0), osim.Inertia(0.01))
    model.addBody(b)
    j = osim.FreeJoint(name + "_free", model.getGround(), b)
    model.addJoint(j)


def load_patched(model, patches):
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "m.osim")
        model.finalizeConnections()
        model.printToXML(path)
        with open(path) as f:
            xml = f.read()
        for name, materials, vt in patches:
            xml = patch_hc(xml, name, materials, vt)
        with open(path, "w") as f:
            f.write(xml)
        m = osim.Model(path)
    return m


def build_single(cfg):
    model = osim.Model()
    model.setGravity(osim.Vec3(0))
    free_body(model, "ball")
    if cfg["frame"] == "plate":
        free_body(model, "plate")
        hs_frame = model.getBodySet().get("plate")
    else:
        hs_frame = model.getGround()
    ball = model.getBodySet().get("ball")
    hs = osim.ContactHalfSpace(osim.Vec3(*cfg["loc"]), osim.Vec3(*cfg["ori"]),
                               hs_frame, "floor")
    sp = osim.ContactSphere(cfg["radius"], osim.Vec3(*SPHERE_LOC), ball, "s1")
    model.addContactGeometry(hs)
    model.addContactGeometry(sp)
    if cfg["kind"] == "hc":
        for name in ("hc", "hc0"):
            f = osim.HuntCrossleyForce()
            f.setName(name)
            f.setStiffness(1.0)
            f.addGeometry("floor")
            model.addForce(f)
        hsm = cfg["hs"]
        spm = cfg["sp"] if cfg["sp"] is not None else cfg["hs"]
        if cfg["sp"] is None:
            mats = [(["floor", "s1"], hsm)]
        else:
            mats = [(["floor"], hsm), (["s1"], spm)]
        mats0 = [(n, (m[0], m[1], 0.0, 0.0, 0.0)) for n, m in mats]
        model = load_patched(model, [("hc", mats, cfg["vt"]),
                                     ("hc0", mats0, cfg["vt"])])
    else:
        k, c, us, ud, uv = cfg["hs"]
        cf, bd, bv = cfg["smooth"]
        for name, fr in (("ss", (us, ud, uv)), ("ss0", (0.0, 0.0, 0.0))):
            f = osim.SmoothSphereHalfSpaceForce(name, sp, hs)
            f.set_stiffness(k)
            f.set_dissipation(c)
            f.set_static_friction(fr[0])
            f.set_dynamic_friction(fr[1])
            f.set_viscous_friction(fr[2])
            f.set_transition_velocity(cfg["vt"])
            f.set_constant_contact_force(cf)
            f.set_hertz_smoothing(bd)
            f.set_hunt_crossley_smoothing(bv)
            model.addForce(f)
    state = model.initSystem()
    return model, state


def set_free(model, body_name, state, q, u):
    j = model.getJointSet().get(body_name + "_free")
    for i in range(6):
        j.upd_coordinates(i).setValue(state, q[i], False)
    for i in range(6):
        j.upd_coordinates(i).setSpeedValue(state, u[i])


def body_kin(model, state, name):
    if name == "ground":
        return [0.0] * 3, [0.0] * 3, [0.0] * 3
    b = model.getBodySet().get(name)
    X = b.getTransformInGround(state)
    V = b.getVelocityInGround(state)
    return v3(X.p()), v3(V.get(0)), v3(V.get(1))


def hs_frame_in_ground(model, state):
    hs = model.getContactGeometrySet().get("floor")
    X_GF = hs.getFrame().getTransformInGround(state)
    X = X_GF.compose(hs.getTransform())
    R = X.R()
    return [[R.get(i, k) for k in range(3)] for i in range(3)], v3(X.p())


def record(force, state, n):
    vals = force.getRecordValues(state)
    assert vals.getSize() == n, (vals.getSize(), n)
    return [vals.get(i) for i in range(n)]


def place(model, state, cfg, depth, vn, slip, theta, spin):
    """Set the state so that the sphere penetrates `depth`, approaches the
    surface at `vn` and slips at `slip` along angle `theta` (targets)."""
    if cfg["frame"] == "plate":
        set_free(model, "plate", state, PLATE_Q, PLATE_U)
    # ball rotation first (translation irrelevant for the frame of the plate)
    set_free(model, "ball", state, list(BALL_ROT) + [0.0, 0.0, 0.0],
             [0.0] * 6)
    model.realizePosition(state)
    R, p = hs_frame_in_ground(model, state)
    col = lambda k: [R[0][k], R[1][k], R[2][k]]
    n_out, t1, t2 = scale(-1.0, col(0)), col(1), col(2)
    r = cfg["radius"]
    c = add(add(add(p, scale(0.13, t1)), scale(-0.07, t2)), scale(r - depth, n_out))
    ball = model.getBodySet().get("ball")
    off = v3(ball.getTransformInGround(state).xformFrameVecToBase(osim.Vec3(*SPHERE_LOC)))
    o = sub(c, off)
    pc = sub(c, scale(r - 0.5 * depth, n_out))
    model.realizeVelocity(state)
    po, pw, pv = body_kin(model, state, "plate" if cfg["frame"] == "plate" else "ground")
    v_hs = add(pv, cross(pw, sub(pc, po)))
    v_rel = add(scale(-vn, n_out),
                scale(slip, add(scale(math.cos(theta), t1), scale(math.sin(theta), t2))))
    v_sp = add(v_hs, v_rel)
    v_o = sub(v_sp, cross(list(spin), sub(pc, o)))
    set_free(model, "ball", state, list(BALL_ROT) + o, list(spin) + v_o)
    model.realizeDynamics(state)


def inputs_row(model, state, cfg):
    bo, bw, bv = body_kin(model, state, "ball")
    ball = model.getBodySet().get("ball")
    c = v3(ball.findStationLocationInGround(state, osim.Vec3(*SPHERE_LOC)))
    ho, hw, hv = body_kin(model, state, "plate" if cfg["frame"] == "plate" else "ground")
    R, p = hs_frame_in_ground(model, state)
    return c + bo + bw + bv + ho + hw + hv + [x for row in R for x in row] + p


INPUT_COLS = (["c_x", "c_y", "c_z", "bo_x", "bo_y", "bo_z", "bw_x", "bw_y", "bw_z",
               "bv_x", "bv_y", "bv_z", "ho_x", "ho_y", "ho_z", "hw_x", "hw_y", "hw_z",
               "hv_x", "hv_y", "hv_z"]
              + ["hR%d%d" % (i, k) for i in range(3) for k in range(3)]
              + ["hp_x", "hp_y", "hp_z"])


def grid(kind):
    if kind == "hc":
        depths = [2e-5, 1e-3, 6e-3]
        vns = [-1.5, -0.1, 0.4]   # -1.5: 1 + 1.5 c vn <= 0 for c >= 0.45
        slips = [0.0, 0.4, 1.0, 2.5]  # in units of vt; 1.0 = exactly at vt
    else:
        depths = [-5e-3, -1e-4, 1e-3, 8e-3]
        vns = [-0.6, 0.0, 0.4]
        slips = [0.0, 0.5, 1.0, 4.0]
    rows = []
    i = 0
    for d in depths:
        for vn in vns:
            for s in slips:
                spin = SPIN if i % 2 == 1 else (0.0, 0.0, 0.0)
                rows.append((d, vn, s, 0.7 + 0.9 * i, spin))
                i += 1
    if kind == "hc":  # separated: no contact at all
        rows.append((-1e-3, 0.3, 0.5, 0.2, SPIN))
        rows.append((-1e-9, -0.2, 2.0, 1.2, (0.0, 0.0, 0.0)))
    return rows


def write_csv(name, header, rows):
    with open(os.path.join(HERE, name), "w") as f:
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join(str(x) if isinstance(x, int) else fmt(x) for x in r) + "\n")


def main():
    cfg_rows, hc_rows, ss_rows = [], [], []
    for cfg in CONFIGS:
        hsm = cfg["hs"]
        spm = cfg["sp"] if cfg["sp"] is not None else cfg["hs"]
        cf, bd, bv = cfg.get("smooth", (0.0, 0.0, 0.0))
        cfg_rows.append([cfg["id"], cfg["radius"]] + list(hsm) + list(spm)
                        + [cfg["vt"], cf, bd, bv] + list(SPHERE_LOC))
        model, state = build_single(cfg)
        fs = model.getForceSet()
        for (d, vn, s, th, spin) in grid(cfg["kind"]):
            place(model, state, cfg, d, vn, s * cfg["vt"], th, spin)
            row = [cfg["id"]] + inputs_row(model, state, cfg)
            if cfg["kind"] == "hc":
                rec = record(osim.HuntCrossleyForce.safeDownCast(fs.get("hc")), state, 12)
                rec0 = record(osim.HuntCrossleyForce.safeDownCast(fs.get("hc0")), state, 12)
                # record order: floor's body (6), then s1's body (6)
                hc_rows.append(row + rec[6:12] + rec[0:6] + rec0[6:12])
            else:
                rec = record(osim.SmoothSphereHalfSpaceForce.safeDownCast(fs.get("ss")), state, 12)
                rec0 = record(osim.SmoothSphereHalfSpaceForce.safeDownCast(fs.get("ss0")), state, 12)
                # record order: sphere's body (6), then half-space's body (6)
                ss_rows.append(row + rec[0:12] + rec0[0:6])
    out_cols = ["fb_x", "fb_y", "fb_z", "tb_x", "tb_y", "tb_z",
                "fh_x", "fh_y", "fh_z", "th_x", "th_y", "th_z",
                "f0b_x", "f0b_y", "f0b_z", "t0b_x", "t0b_y", "t0b_z"]
    write_csv("contact_configs.csv",
              ["id", "radius", "hs_k", "hs_c", "hs_us", "hs_ud", "hs_uv",
               "sp_k", "sp_c", "sp_us", "sp_ud", "sp_uv", "vt", "cf", "bd", "bv",
               "loc_x", "loc_y", "loc_z"], cfg_rows)
    write_csv("hc_reference.csv", ["cfg"] + INPUT_COLS + out_cols, hc_rows)
    write_csv("smooth_reference.csv", ["cfg"] + INPUT_COLS + out_cols, ss_rows)
    write_set_reference()
    write_sphere_sphere_reference()


# --------------------------------------------------------------------------
# two spheres in one HuntCrossleyForce: ordering and early return
SET_MAT = (1e6, 1.0, 0.8, 0.6, 0.1)   # f <= 0 iff vn <= -2/3
SET_VT = 0.1
SET_RADII = (0.05, 0.04)


def write_set_reference():
    model = osim.Model()
    model.setGravity(osim.Vec3(0))
    free_body(model, "ballA")
    free_body(model, "ballB")
    floor = osim.ContactHalfSpace(osim.Vec3(0), osim.Vec3(0, 0, -PI / 2),
                                  model.getGround(), "floor")
    model.addContactGeometry(floor)
    for name, r in (("A", SET_RADII[0]), ("B", SET_RADII[1])):
        model.addContactGeometry(osim.ContactSphere(
            r, osim.Vec3(0), model.getBodySet().get("ball" + name), "s" + name))
    f = osim.HuntCrossleyForce()
    f.setName("hc")
    f.setStiffness(1.0)
    f.addGeometry("floor")
    model.addForce(f)
    model = load_patched(model, [("hc", [(["floor", "sA", "sB"], SET_MAT)], SET_VT)])
    state = model.initSystem()
    hc = osim.HuntCrossleyForce.safeDownCast(model.getForceSet().get("hc"))
    # (xA, zA, vnA), (xB, zB, vnB); depth 2 mm each, floor normal +y.
    cases = [
        ((-0.3, 0.0, -1.0), (0.3, 0.0, 0.1)),    # x axis: A first, A fails -> B dropped
        ((0.3, 0.0, -1.0), (-0.3, 0.0, 0.1)),    # x axis: B first -> both evaluated
        ((-0.1, 0.4, -1.0), (0.1, -0.4, 0.1)),   # z axis wins: B first -> kept
        ((-0.4, 0.1, -1.0), (0.4, -0.1, 0.1)),   # x axis wins: A first -> B dropped
        ((0.0, 0.0, -1.0), (0.005, 0.0, 0.1)),   # start = x - r: A -0.05 < B -0.035
        ((0.0, 0.0, 0.1), (0.005, 0.0, -1.0)),   # same order, B fails last: A kept
        ((-0.3, 0.0, 0.3), (0.3, 0.0, 0.1)),     # both in contact, both kept
        ((-0.3, 0.0, -1.0), (0.3, 0.0, -0.9)),   # both fail
    ]
    rows = []
    for case in cases:
        inputs = []
        for name, r, (x, z, vn) in (("A", SET_RADII[0], case[0]), ("B", SET_RADII[1], case[1])):
            y = r - 2e-3
            set_free(model, "ball" + name, state, [0.2, -0.1, 0.3, x, y, z],
                     [1.0, -2.0, 0.5, 0.05, -vn, -0.03])
        model.realizeDynamics(state)
        for name in ("A", "B"):
            bo, bw, bv = body_kin(model, state, "ball" + name)
            inputs += bo + bw + bv
        R, p = hs_frame_in_ground(model, state)
        rows.append(inputs + record(hc, state, 18) + [x for row in R for x in row] + p)
    cols = []
    for name in ("A", "B"):
        cols += [name + s for s in ("o_x", "o_y", "o_z", "w_x", "w_y", "w_z",
                                    "v_x", "v_y", "v_z")]
    for g in ("floor", "A", "B"):
        cols += [g + s for s in ("_fx", "_fy", "_fz", "_tx", "_ty", "_tz")]
    cols += ["hR%d%d" % (i, k) for i in range(3) for k in range(3)]
    cols += ["hp_x", "hp_y", "hp_z"]
    write_csv("hc_set_reference.csv", cols, rows)
    # parameters of this set are constants in the Rust test (SET_MAT,
    # SET_VT, SET_RADII, floor orientation (0, 0, -pi/2), sphere at origin).


# --------------------------------------------------------------------------
# sphere-sphere contacts in one HuntCrossleyForce
SS_MATS = {
    "P1": (1e6, 1.0, 0.8, 0.6, 0.1),     # floor, sB (, sC2)
    "P2": (2e6, 0.5, 0.9, 0.5, 0.2),     # sA
    "P3": (5e5, 2.0, 0.7, 0.7, 0.0),     # sD
    "P0": (0.0, 1.0, 0.8, 0.6, 0.1),     # sC1: OpenSim's default stiffness 0
}
SS_VT = 0.1
SS_BODIES = ("ballA", "ballB", "ballX")   # body index 1, 2, 3 (0 = ground)
SS_ROT = {"ballA": (0.2, -0.1, 0.3), "ballB": (-0.3, 0.25, 0.1), "ballX": (0.15, 0.4, -0.2)}
# name, body, radius, location in the body
SS_A = ("sA", "ballA", 0.05, (0.01, 0.0, -0.01))
SS_B = ("sB", "ballB", 0.04, (0.0, 0.005, 0.0))
SS_MODELS = [
    # model 0: three spheres on three bodies
    dict(spheres=[SS_A, SS_B, ("sD", "ballX", 0.03, (-0.01, 0.0, 0.01))],
         params=[(["floor", "sB"], "P1"), (["sA"], "P2"), (["sD"], "P3")]),
    # model 1: two overlapping spheres on one body (ballX), one of them with
    # stiffness 0: their contact has f = 0 and ends Simbody's loop
    dict(spheres=[SS_A, SS_B, ("sC1", "ballX", 0.03, (0.0, 0.0, 0.0)),
                  ("sC2", "ballX", 0.03, (0.04, 0.0, 0.0))],
         params=[(["floor", "sB", "sC2"], "P1"), (["sA"], "P2"), (["sC1"], "P0")]),
]
SS_MAX_SURF = 5


def _along(c, u, dist):
    n = math.sqrt(u[0] ** 2 + u[1] ** 2 + u[2] ** 2)
    return add(c, scale(dist / n, u))


def ss_cases():
    """(model, {body: (centre of its first sphere, centre velocity, spin)})."""
    rA, rB, rD = 0.05, 0.04, 0.03
    Z = (0.0, 0.0, 0.0)
    u = (0.8, 0.6, 0.0)
    cases = []
    # -- model 0
    A = [0.0, rA - 2e-3, 0.0]
    B = _along(A, u, rA + rB - 1.5e-3)
    D = [0.4, 0.25, 0.1]
    spinA, spinB, spinD = (1.0, -2.0, 0.5), (0.5, 0.3, -1.0), (-0.7, 0.2, 0.9)
    # all in compression: floor-A, A-B
    cases.append((0, {"ballA": (A, (0.1, -0.05, 0.02), spinA),
                      "ballB": (B, (-0.2, 0.1, 0.05), spinB), "ballX": (D, Z, Z)}))
    # A-B separates fast; it is the last contact: nothing dropped
    cases.append((0, {"ballA": (A, (0.1, -0.05, 0.02), spinA),
                      "ballB": (B, (2.4, 1.8, 0.0), spinB), "ballX": (D, Z, Z)}))
    # A lifts off the floor fast: floor-A ends the loop, A-B (compressed) dropped
    cases.append((0, {"ballA": (A, (0.1, 2.0, 0.02), spinA),
                      "ballB": (B, (0.1, 0.0, 0.0), spinB), "ballX": (D, Z, Z)}))
    # chain along x, A < B < D, off the floor
    A = [0.3, rA + 1e-3, 0.0]
    B = _along(A, (1, 0, 0), rA + rB - 2e-3)
    D = _along(B, (1, 0, 0.1), rB + rD - 2e-3)
    # A-B separates fast: B-D (compressed) dropped
    cases.append((0, {"ballA": (A, (-3.0, 0.0, 0.0), spinA),
                      "ballB": (B, Z, spinB), "ballX": (D, (-0.1, 0.0, 0.0), spinD)}))
    # B-D separates fast, A-B compressed: nothing dropped
    cases.append((0, {"ballA": (A, (0.1, 0.0, 0.0), spinA),
                      "ballB": (B, Z, spinB), "ballX": (D, (3.0, 0.0, 0.0), spinD)}))
    # reversed chain D < B < A: B is surface 1 of B-A
    D = [0.3, rA + 0.01, 0.0]
    B = _along(D, (1, 0.05, 0), rB + rD - 2e-3)
    A = _along(B, (1, 0, -0.1), rA + rB - 2e-3)
    # D-B separates fast: B-A dropped
    cases.append((0, {"ballA": (A, Z, spinA), "ballB": (B, Z, spinB),
                      "ballX": (D, (-3.0, 0.0, 0.0), spinD)}))
    # all compressed, with slip and spin: friction in both sphere pairs
    cases.append((0, {"ballA": (A, (-0.1, 0.3, 0.1), spinA),
                      "ballB": (B, (0.0, -0.2, 0.4), spinB),
                      "ballX": (D, (0.2, 0.1, -0.3), spinD)}))
    # extents overlap along x but bounding spheres do not: no sphere contact
    A = [0.3, rA - 2e-3, 0.0]
    B = [0.35, 0.2, 0.08]
    D = [0.6, rD - 1e-3, 0.0]
    cases.append((0, {"ballA": (A, (0.1, -0.1, 0.0), spinA), "ballB": (B, Z, spinB),
                      "ballX": (D, (0.0, -0.1, 0.2), spinD)}))
    # A and B both on the floor, touching side by side along z; D far on x
    A = [0.0, rA - 1e-3, 0.0]
    B = [0.0, rB - 1e-3, 0.089]
    D = [0.5, 0.2, 0.0]
    cases.append((0, {"ballA": (A, (0.3, -0.02, 0.1), spinA),
                      "ballB": (B, (-0.2, -0.01, -0.1), spinB), "ballX": (D, Z, Z)}))
    # same, B lifts off fast: floor-A kept, floor-B ends the loop, A-B dropped
    cases.append((0, {"ballA": (A, (0.3, -0.02, 0.1), spinA),
                      "ballB": (B, (0.0, 3.0, 0.0), spinB), "ballX": (D, Z, Z)}))
    # B sorts first (x - r): floor-B ends the loop, floor-A and B-A dropped
    B2 = [-0.011, rB - 1e-3, 0.085]
    cases.append((0, {"ballA": (A, (0.3, -0.02, 0.1), spinA),
                      "ballB": (B2, (0.0, 3.0, 0.0), spinB), "ballX": (D, Z, Z)}))
    # same geometry, all compressed: B is surface 1 of B-A
    cases.append((0, {"ballA": (A, (0.3, -0.02, 0.1), spinA),
                      "ballB": (B2, (-0.2, -0.01, -0.1), spinB), "ballX": (D, Z, Z)}))
    # -- model 1: ballX carries sC1 (stiffness 0) and sC2, always overlapping
    A = [0.0, rA - 2e-3, 0.0]
    B = _along(A, u, rA + rB - 1.5e-3)
    for cx in (-0.3, 0.4):
        # cx -0.3: sC1/sC2 sort before A, B: C1-C2 (f = 0) ends the loop
        #          after floor-A, A-B dropped; cx 0.4: C1-C2 comes last
        cases.append((1, {"ballA": (A, (0.1, -0.05, 0.02), spinA),
                          "ballB": (B, (-0.2, 0.1, 0.05), spinB),
                          "ballX": ([cx, 0.3, 0.0], (0.1, 0.2, 0.0), spinD)}))
    return cases


def build_ss_model(spec):
    model = osim.Model()
    model.setGravity(osim.Vec3(0))
    for b in SS_BODIES:
        free_body(model, b)
    model.addContactGeometry(osim.ContactHalfSpace(
        osim.Vec3(0), osim.Vec3(0, 0, -PI / 2), model.getGround(), "floor"))
    for name, body, r, loc in spec["spheres"]:
        model.addContactGeometry(osim.ContactSphere(
            r, osim.Vec3(*loc), model.getBodySet().get(body), name))
    f = osim.HuntCrossleyForce()
    f.setName("hc")
    f.setStiffness(1.0)
    f.addGeometry("floor")
    model.addForce(f)
    mats = [(names, SS_MATS[m]) for names, m in spec["params"]]
    model = load_patched(model, [("hc", mats, SS_VT)])
    return model, model.initSystem()


def write_sphere_sphere_reference():
    surf_rows, rows = [], []
    models = [build_ss_model(spec) for spec in SS_MODELS]
    for mi, spec in enumerate(SS_MODELS):
        sph = {name: (body, r, loc) for name, body, r, loc in spec["spheres"]}
        idx = 0
        for names, m in spec["params"]:
            for name in names:
                if name == "floor":
                    shape, r, body = 0, 0.0, 0
                else:
                    shape, r, body = 1, sph[name][1], 1 + SS_BODIES.index(sph[name][0])
                surf_rows.append([mi, idx, shape, r, body] + list(SS_MATS[m]))
                idx += 1
    for ci, (mi, targets) in enumerate(ss_cases()):
        model, state = models[mi]
        spec = SS_MODELS[mi]
        first = {}
        for name, body, r, loc in spec["spheres"]:
            first.setdefault(body, loc)
        # rotations first, then translations so the first sphere's centre hits
        # the target; speeds so that its centre moves at the target velocity
        for b in SS_BODIES:
            set_free(model, b, state, list(SS_ROT[b]) + [0.0, 0.0, 0.0], [0.0] * 6)
        model.realizePosition(state)
        offs = {b: v3(model.getBodySet().get(b).getTransformInGround(state)
                      .xformFrameVecToBase(osim.Vec3(*first[b]))) for b in SS_BODIES}
        for b in SS_BODIES:
            c, vc, w = targets[b]
            off = offs[b]
            o = sub(list(c), off)
            v_o = sub(list(vc), cross(list(w), off))
            set_free(model, b, state, list(SS_ROT[b]) + o, list(w) + v_o)
        model.realizeDynamics(state)
        row = [mi, ci]
        for b in SS_BODIES:
            bo, bw, bv = body_kin(model, state, b)
            row += bo + bw + bv
        centres = []
        for names, m in spec["params"]:
            for name in names:
                if name == "floor":
                    centres.append(hs_frame_in_ground(model, state)[1])
                else:
                    g = model.getContactGeometrySet().get(name)
                    centres.append(v3(g.getFrame().findStationLocationInGround(
                        state, g.get_location())))
        centres += [[0.0] * 3] * (SS_MAX_SURF - len(centres))
        for c in centres:
            row += c
        R, p = hs_frame_in_ground(model, state)
        row += [x for r_ in R for x in r_] + p
        hc = osim.HuntCrossleyForce.safeDownCast(model.getForceSet().get("hc"))
        n = sum(len(names) for names, _ in spec["params"])
        rec = record(hc, state, 6 * n)
        rec += [0.0] * (6 * (SS_MAX_SURF - n))
        rows.append(row + rec)
    cols = ["model", "case"]
    for k in range(1, 4):
        cols += ["b%d%s" % (k, s) for s in ("o_x", "o_y", "o_z", "w_x", "w_y", "w_z",
                                            "v_x", "v_y", "v_z")]
    for i in range(SS_MAX_SURF):
        cols += ["g%dc_%s" % (i, a) for a in "xyz"]
    cols += ["hR%d%d" % (i, k) for i in range(3) for k in range(3)]
    cols += ["hp_x", "hp_y", "hp_z"]
    for i in range(SS_MAX_SURF):
        cols += ["g%d_%s" % (i, s) for s in ("fx", "fy", "fz", "tx", "ty", "tz")]
    write_csv("hc_ss_surfaces.csv",
              ["model", "index", "shape", "radius", "body", "k", "c", "us", "ud", "uv"],
              surf_rows)
    write_csv("hc_ss_reference.csv", cols, rows)
    # transition velocity SS_VT = 0.1 is a constant in the Rust test


if __name__ == "__main__":
    main()
