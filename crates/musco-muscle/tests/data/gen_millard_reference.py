#!/usr/bin/env python3
"""Reference values for musco's Millard2012EquilibriumMuscle, from OpenSim.

Run with OpenSim 4.6's Python bindings:

    python3 gen_millard_reference.py [MODELS_DIR]

MODELS_DIR (default: $MUSCO_MODELS_DIR or /work/shared/models) holds the stock
models Tug_of_War/Tug_of_War_Millard.osim, Gait10dof18musc/gait10dof18musc.osim
and RajagopalModel/Rajagopal2016.osim. Writes, next to this script:

* millard_params.csv      - the properties of every case, as set (blank = empty
                            optional property), before OpenSim's finalize.
* millard_curves.csv      - the five curves OpenSim uses, after finalize:
                            value, 1st and 2nd derivative over their domain and
                            beyond (linear extrapolation); each distinct curve
                            once, millard_curve_sets.csv lists the cases using
                            it.
* millard_dynamics.csv    - state derivatives and forces over a grid of
                            excitation, activation, fibre length, path length
                            and speed.
* millard_equilibrium.csv - model.equilibrateMuscles() fibre lengths.

Each muscle is copied (clone, with its path replaced) into a one-slider model:
a body on a SliderJoint along ground x, the muscle from the ground origin to
the body origin, so the path length is the coordinate value and the
lengthening speed its speed. The model is written to XML and reloaded, so the
muscle is built as from a model file. Deterministic: fixed seeds, no clocks.
"""

import math
import os
import random
import sys
import tempfile

import opensim as osim

HERE = os.path.dirname(os.path.abspath(__file__))
MODELS = (sys.argv[1] if len(sys.argv) > 1
          else os.environ.get("MUSCO_MODELS_DIR", "/work/shared/models"))
osim.Logger.setLevelString("error")

SOURCES = {
    "tug": "Tug_of_War/Tug_of_War_Millard.osim",
    "gait10": "Gait10dof18musc/gait10dof18musc.osim",
    "rajagopal": "RajagopalModel/Rajagopal2016.osim",
}


def v_damping0(m):
    m.set_fiber_damping(0.0)


def v_damping_small(m):
    # Below MIN_NONZERO_DAMPING_COEFFICIENT (0.001): classic Hill model.
    m.set_fiber_damping(0.0005)


def v_ignore_act(m):
    m.set_ignore_activation_dynamics(True)
    m.set_minimum_activation(0.0)
    m.set_min_control(0.0)


def v_rigid_ignore_act(m):
    m.set_ignore_activation_dynamics(True)


def v_rigid_undamped(m):
    m.set_fiber_damping(0.0)


def v_custom_curves(m):
    fal = m.upd_ActiveForceLengthCurve()
    fal.setActiveFiberLengths(0.5, 0.8, 1.7, 0.5)
    fal.setMinValue(0.2)  # reset to 0 by the damped model
    fv = m.upd_ForceVelocityCurve()
    fv.setCurveShape(0.05, 0.3, 4.0, 0.04, 0.2, 1.6)  # slopes at vmax reset to 0
    fv.setConcentricCurviness(0.3)
    fv.setEccentricCurviness(0.7)
    m.upd_FiberForceLengthCurve().setCurveStrains(0.05, 0.65)
    m.upd_FiberForceLengthCurve().setOptionalProperties(0.3, 4.0, 0.6)
    m.upd_TendonForceLengthCurve().setStrainAtOneNormForce(0.04)
    m.upd_TendonForceLengthCurve().setOptionalProperties(40.0, 0.5, 0.7)
    m.set_pennation_angle_at_optimal(0.3)
    m.set_max_contraction_velocity(8.0)
    m.set_activation_time_constant(0.015)
    m.set_deactivation_time_constant(0.05)
    m.set_minimum_activation(0.0)
    m.set_min_control(0.0)


def v_custom_undamped(m):
    v_custom_curves(m)
    m.set_fiber_damping(0.0)
    m.set_minimum_activation(0.02)  # classic model needs >= 0.01
    m.set_min_control(0.02)


def v_max_penn(m):
    # Pennation bound dominates the minimum fibre length.
    m.set_pennation_angle_at_optimal(0.7)
    m.set_maximum_pennation_angle(1.2)


# (case, source, muscle, variant)
CASES = [
    ("tug_right", "tug", "RightMuscle", None),
    ("tug_left", "tug", "LeftMuscle", None),
    ("gait10_bifemsh_r", "gait10", "bifemsh_r", None),
    ("gait10_soleus_r", "gait10", "soleus_r", None),
    ("gait10_vasti_r", "gait10", "vasti_r", None),
    ("gait10_tib_ant_l", "gait10", "tib_ant_l", None),
    ("raj_vasmed_l", "rajagopal", "vasmed_l", None),
    ("raj_soleus_r", "rajagopal", "soleus_r", None),
    ("raj_semiten_r", "rajagopal", "semiten_r", None),
    ("raj_addbrev_r_rigid", "rajagopal", "addbrev_r", None),
    ("raj_glmax1_r_rigid", "rajagopal", "glmax1_r", None),
    ("raj_glmin2_r_rigid", "rajagopal", "glmin2_r", None),
    ("var_gait10_soleus_r_undamped", "gait10", "soleus_r", v_damping0),
    ("var_raj_vasmed_l_damping_small", "rajagopal", "vasmed_l", v_damping_small),
    ("var_raj_vasmed_l_ignore_act", "rajagopal", "vasmed_l", v_ignore_act),
    ("var_raj_glmax1_r_rigid_ignore_act", "rajagopal", "glmax1_r", v_rigid_ignore_act),
    ("var_raj_addbrev_r_rigid_undamped", "rajagopal", "addbrev_r", v_rigid_undamped),
    ("var_tug_custom_curves", "tug", "RightMuscle", v_custom_curves),
    ("var_tug_custom_undamped", "tug", "RightMuscle", v_custom_undamped),
    ("var_gait10_bifemsh_r_max_penn", "gait10", "bifemsh_r", v_max_penn),
]

SCALAR_PROPS = [
    "max_isometric_force", "optimal_fiber_length", "tendon_slack_length",
    "pennation_angle_at_optimal", "max_contraction_velocity",
    "ignore_tendon_compliance", "ignore_activation_dynamics", "fiber_damping",
    "default_activation", "default_fiber_length", "activation_time_constant",
    "deactivation_time_constant", "minimum_activation",
    "maximum_pennation_angle", "min_control", "max_control",
]
FAL_PROPS = ["min_norm_active_fiber_length", "transition_norm_fiber_length",
             "max_norm_active_fiber_length", "shallow_ascending_slope",
             "minimum_value"]
FV_PROPS = ["concentric_slope_at_vmax", "concentric_slope_near_vmax",
            "isometric_slope", "eccentric_slope_at_vmax",
            "eccentric_slope_near_vmax",
            "max_eccentric_velocity_force_multiplier", "concentric_curviness",
            "eccentric_curviness"]
FPE_PROPS = ["strain_at_zero_force", "strain_at_one_norm_force",
             "stiffness_at_low_force", "stiffness_at_one_norm_force",
             "curviness"]
FSE_PROPS = ["strain_at_one_norm_force", "stiffness_at_one_norm_force",
             "norm_force_at_toe_end", "curviness"]


def fmt(x):
    if isinstance(x, bool):
        return "1" if x else "0"
    if x is None:
        return ""
    return repr(float(x))


def prop_value(obj, name):
    """A double/bool property's value, or None if it is an empty optional."""
    if obj.getPropertyByName(name).size() == 0:
        return None
    return getattr(obj, "get_" + name)()


def load_sources():
    return {k: osim.Model(os.path.join(MODELS, v)) for k, v in SOURCES.items()}


def build(src_muscle, variant, tmpdir, case):
    """One-slider model holding a copy of src_muscle; returns raw params too."""
    model = osim.Model()
    model.setName("slider_" + case)
    model.setGravity(osim.Vec3(0))
    body = osim.Body("slider", 1.0, osim.Vec3(0), osim.Inertia(1, 1, 1))
    model.addBody(body)
    joint = osim.SliderJoint("slide", model.getGround(), osim.Vec3(0),
                             osim.Vec3(0), body, osim.Vec3(0), osim.Vec3(0))
    model.addJoint(joint)
    m = osim.Millard2012EquilibriumMuscle.safeDownCast(src_muscle).clone()
    m.set_path(osim.GeometryPath())
    m.addNewPathPoint("origin", model.getGround(), osim.Vec3(0))
    m.addNewPathPoint("insertion", body, osim.Vec3(0))
    if variant is not None:
        variant(m)
    raw = {p: prop_value(m, p) for p in SCALAR_PROPS}
    for prefix, cname, names in (("fal", "ActiveForceLengthCurve", FAL_PROPS),
                                 ("fv", "ForceVelocityCurve", FV_PROPS),
                                 ("fpe", "FiberForceLengthCurve", FPE_PROPS),
                                 ("fse", "TendonForceLengthCurve", FSE_PROPS)):
        curve = getattr(m, "get_" + cname)()
        for n in names:
            raw[prefix + "." + n] = prop_value(curve, n)
    model.addForce(m)
    model.finalizeConnections()
    fn = os.path.join(tmpdir, case + ".osim")
    model.printToXML(fn)
    model = osim.Model(fn)
    state = model.initSystem()
    muscle = osim.Millard2012EquilibriumMuscle.safeDownCast(
        model.getMuscles().get(0))
    coord = model.getCoordinateSet().get(0)
    return raw, model, state, muscle, coord


# ---------------------------------------------------------------------------
# curves

def linspace(a, b, n):
    return [a + (b - a) * i / (n - 1) for i in range(n)]


def curve_samples(muscle):
    fal = muscle.getActiveForceLengthCurve()
    fv = muscle.getForceVelocityCurve()
    fpe = muscle.getFiberForceLengthCurve()
    fse = muscle.getTendonForceLengthCurve()
    # Millard2012EquilibriumMuscle::extendFinalizeFromProperties builds its
    # private inverse curve from these properties.
    fv_inv = osim.ForceVelocityInverseCurve(
        0.5 * fv.getConcentricSlopeNearVmax(), fv.getConcentricSlopeNearVmax(),
        fv.getIsometricSlope(), 0.5 * fv.getEccentricSlopeNearVmax(),
        fv.getEccentricSlopeNearVmax(),
        fv.getMaxEccentricVelocityForceMultiplier(),
        fv.getConcentricCurviness(), fv.getEccentricCurviness())
    out = []
    for name, c in (("fal", fal), ("fv", fv), ("fv_inv", fv_inv),
                    ("fpe", fpe), ("fse", fse)):
        d = c.getCurveDomain()
        x0, x1 = d.get(0), d.get(1)
        w = x1 - x0
        xs = linspace(x0 - 0.25 * w, x1 + 0.25 * w, 61)
        xs += linspace(x0, x1, 23)
        xs += [x0, x1, x0 - 1e-9, x1 + 1e-9, x0 + 1e-9, x1 - 1e-9]
        for x in sorted(set(xs)):
            out.append((name, x, c.calcValue(x), c.calcDerivative(x, 1),
                        c.calcDerivative(x, 2)))
    return out


# ---------------------------------------------------------------------------
# dynamics

OUTPUTS = [
    ("activation", lambda m, s: m.getActivation(s)),
    ("activation_dot", None),
    ("fiber_length", lambda m, s: m.getFiberLength(s)),
    ("fiber_length_dot", None),
    ("fiber_velocity", lambda m, s: m.getFiberVelocity(s)),
    ("normalized_fiber_velocity", lambda m, s: m.getNormalizedFiberVelocity(s)),
    ("fiber_velocity_along_tendon", lambda m, s: m.getFiberVelocityAlongTendon(s)),
    ("pennation_angle", lambda m, s: m.getPennationAngle(s)),
    ("pennation_angular_velocity", lambda m, s: m.getPennationAngularVelocity(s)),
    ("tendon_length", lambda m, s: m.getTendonLength(s)),
    ("tendon_velocity", lambda m, s: m.getTendonVelocity(s)),
    ("active_force_length_multiplier", lambda m, s: m.getActiveForceLengthMultiplier(s)),
    ("passive_force_multiplier", lambda m, s: m.getPassiveForceMultiplier(s)),
    ("force_velocity_multiplier", lambda m, s: m.getForceVelocityMultiplier(s)),
    ("tendon_force", lambda m, s: m.getTendonForce(s)),
    ("fiber_force", lambda m, s: m.getFiberForce(s)),
    ("fiber_force_along_tendon", lambda m, s: m.getFiberForceAlongTendon(s)),
    ("active_fiber_force", lambda m, s: m.getActiveFiberForce(s)),
    ("passive_fiber_elastic_force", lambda m, s: m.getPassiveFiberElasticForce(s)),
    ("passive_fiber_damping_force", lambda m, s: m.getPassiveFiberDampingForce(s)),
    ("fiber_stiffness", lambda m, s: m.getFiberStiffness(s)),
    ("fiber_stiffness_along_tendon", lambda m, s: m.getFiberStiffnessAlongTendon(s)),
    ("tendon_stiffness", lambda m, s: m.getTendonStiffness(s)),
]


def set_inputs(model, state, muscle, coord, u, a, lce, lmt, vmt):
    coord.setValue(state, lmt, False)
    coord.setSpeedValue(state, vmt)
    if not muscle.get_ignore_activation_dynamics():
        muscle.setActivation(state, a)
    if not muscle.get_ignore_tendon_compliance():
        muscle.setFiberLength(state, lce)
    model.realizeVelocity(state)
    controls = model.updControls(state)
    controls.set(0, u)
    model.setControls(state, controls)


def dynamics_row(model, state, muscle, coord, u, a, lce, lmt, vmt):
    set_inputs(model, state, muscle, coord, u, a, lce, lmt, vmt)
    inputs = [u, a, lce, muscle.getLength(state),
              muscle.getLengtheningSpeed(state)]
    try:
        model.realizeAcceleration(state)
        assert muscle.getExcitation(state) == u
        vals = []
        for name, f in OUTPUTS:
            if name == "activation_dot":
                vals.append(None if muscle.get_ignore_activation_dynamics()
                            else muscle.getStateVariableDerivativeValue(
                                state, "activation"))
            elif name == "fiber_length_dot":
                vals.append(None if muscle.get_ignore_tendon_compliance()
                            else muscle.getStateVariableDerivativeValue(
                                state, "fiber_length"))
            else:
                vals.append(f(muscle, state))
        return inputs + [True] + vals
    except RuntimeError:
        return inputs + [False] + [None] * len(OUTPUTS)


def dynamics_grid(muscle, rng):
    ofl = muscle.getOptimalFiberLength()
    tsl = muscle.getTendonSlackLength()
    penn = muscle.getPennationAngleAtOptimalFiberLength()
    vmax = muscle.getMaxContractionVelocity()
    h = ofl * math.sin(penn)
    lmin = muscle.getMinimumFiberLength()
    rigid = muscle.get_ignore_tendon_compliance()

    def along(lce):
        s = h / lce
        return lce * math.sqrt(max(0.0, 1.0 - s * s)) if s < 1 else 0.0

    pts = []
    n = 45 if rigid else 60
    for i in range(n):
        u = rng.uniform(-0.2, 1.3)
        a = rng.choice([rng.uniform(0.0, 1.0), rng.uniform(0.0, 1.0),
                        0.0, 1.0, 1.2, -0.1, 0.005])
        lce = ofl * rng.uniform(0.3, 1.8)
        strain = rng.uniform(-0.03, 0.07)
        lmt = along(max(lce, lmin)) + tsl * (1.0 + strain)
        vmt = rng.uniform(-1.2, 1.2) * vmax * ofl * rng.choice([0.0, 0.1, 1.0])
        if rigid:
            lmt = along(max(ofl * rng.uniform(0.2, 1.9), lmin)) + tsl * rng.choice(
                [1.0, 1.0, 1.0, 0.9])
        pts.append((u, a, lce, lmt, vmt))
    # Edge cases: fibre at/below its minimum with a slack tendon (clamped
    # state), exact optimum, zero excitation and speed.
    for u, lce_f, strain, vf in ((0.0, 0.1, -0.05, -0.5), (1.0, 0.1, -0.05, 0.5),
                                 (0.5, 1.0, 0.0, 0.0), (0.5, 1.0, 0.03, -1.0),
                                 (1.0, 0.5, 0.06, 0.0)):
        lce = max(ofl * lce_f, 0.0)
        lmt = along(max(lce, lmin)) + tsl * (1.0 + strain)
        pts.append((u, 0.5, lce, lmt, vf * vmax * ofl))
    if rigid:
        for lf, vf in ((0.1, -0.5), (0.1, 0.5), (0.1, 0.0)):
            pts.append((0.7, 0.5, ofl, along(lmin) * lf + tsl, vf * vmax * ofl))
    return pts


def equilibrium_rows(model, state, muscle, coord, rng):
    ofl = muscle.getOptimalFiberLength()
    tsl = muscle.getTendonSlackLength()
    penn = muscle.getPennationAngleAtOptimalFiberLength()
    base = ofl * math.cos(penn) + tsl
    rows = []
    for a in (0.0, 0.01, 0.2, 0.6, 1.0):
        for k in (-1.0, -0.6, -0.3, -0.1, 0.0, 0.05, 0.15, 0.3, 0.5, 0.8, 1.5):
            lmt = base + k * ofl + rng.uniform(-0.01, 0.01) * tsl
            vmt = rng.choice([0.0, 0.0, 0.3 * ofl * muscle.getMaxContractionVelocity()])
            u = a
            set_inputs(model, state, muscle, coord, u, a,
                       ofl, lmt, vmt)
            inputs = [a, muscle.getLength(state), muscle.getLengtheningSpeed(state)]
            try:
                model.equilibrateMuscles(state)
                rows.append(inputs + ["ok", muscle.getFiberLength(state)])
            except RuntimeError as e:
                msg = str(e)
                kind = ("velocity_error" if "Newton method did not converge" in msg
                        else "equilibrium_error")
                rows.append(inputs + [kind, None])
    return rows


def main():
    sources = load_sources()
    params_rows, dyn_rows, eq_rows = [], [], []
    curves = {}  # (curve, samples) -> cases sharing that curve
    with tempfile.TemporaryDirectory() as tmpdir:
        for idx, (case, src, mname, variant) in enumerate(CASES):
            src_muscle = sources[src].getMuscles().get(mname)
            raw, model, state, muscle, coord = build(src_muscle, variant,
                                                     tmpdir, case)
            params_rows.append([case, src, mname] + [raw[k] for k in raw])
            param_keys = list(raw)
            samples = curve_samples(muscle)
            for name in ("fal", "fv", "fv_inv", "fpe", "fse"):
                key = (name, tuple(r[1:] for r in samples if r[0] == name))
                curves.setdefault(key, []).append(case)
            rng = random.Random(1000 + idx)
            for u, a, lce, lmt, vmt in dynamics_grid(muscle, rng):
                dyn_rows.append([case] + dynamics_row(model, state, muscle,
                                                      coord, u, a, lce, lmt, vmt))
            rng = random.Random(2000 + idx)
            for r in equilibrium_rows(model, state, muscle, coord, rng):
                eq_rows.append([case] + r)
            print(f"{case}: done", file=sys.stderr)

    def write(name, header, rows):
        with open(os.path.join(HERE, name), "w") as f:
            f.write(",".join(header) + "\n")
            for r in rows:
                f.write(",".join(v if isinstance(v, str) else fmt(v)
                                 for v in r) + "\n")

    write("millard_params.csv", ["case", "source", "muscle"] + param_keys,
          params_rows)
    curve_rows, curve_sets = [], []
    for i, ((name, rows), cases) in enumerate(curves.items()):
        curve_sets.append([str(i), name, ";".join(cases)])
        curve_rows += [[str(i)] + list(r) for r in rows]
    write("millard_curve_sets.csv", ["curve_id", "curve", "cases"], curve_sets)
    write("millard_curves.csv", ["curve_id", "x", "value", "d1", "d2"],
          curve_rows)
    write("millard_dynamics.csv",
          ["case", "excitation", "activation_in", "fiber_length_in",
           "mtu_length", "mtu_speed", "ok"] + [n for n, _ in OUTPUTS],
          dyn_rows)
    write("millard_equilibrium.csv",
          ["case", "activation", "mtu_length", "mtu_speed", "status",
           "fiber_length"], eq_rows)


if __name__ == "__main__":
    main()
