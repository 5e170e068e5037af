#!/usr/bin/env python3
"""Generate OpenSim 4.6 reference values for musco's Thelen2003Muscle.

For every Thelen2003Muscle of the stock models arm26 and leg6dof9musc (plus
Tug_of_War's two and one synthetic muscle with non-default shape factors),
a one-muscle test model is built: a block on a slider joint along ground x,
the muscle path running from the ground origin to the block origin, so the
path length equals the slider coordinate q (> 0) and the lengthening speed
equals its speed u. All muscle properties are copied from the stock muscle.

States are set directly (slider q/u, activation, fiber_length, excitation via
Model.setControls) and OpenSim is realized to Acceleration; state derivatives
are read with getStateVariableDerivativeValue. Equilibrium fiber lengths come
from Model.equilibrateMuscles.

Writes, next to this script:
  thelen_params.csv       muscle properties as read back from OpenSim
  thelen_dynamics.csv     calc_dynamics reference values
  thelen_equilibrium.csv  equilibrium_fiber_length reference values

Deterministic (fixed grids, no randomness). Usage:
  python3 gen_thelen_reference.py [--models-dir /work/shared/models]
"""
import argparse
import math
import os
import sys

import opensim as osim

HERE = os.path.dirname(os.path.abspath(__file__))

STOCK = [
    ("Arm26/arm26.osim", "arm26"),
    ("Leg6Dof9Musc/leg6dof9musc.osim", "leg6dof9musc"),
    ("Tug_of_War/Tug_of_War.osim", "tug_of_war"),
]

PARAM_COLS = [
    "max_isometric_force", "optimal_fiber_length", "tendon_slack_length",
    "pennation_angle_at_optimal", "max_contraction_velocity",
    "activation_time_constant", "deactivation_time_constant",
    "fmax_tendon_strain", "fmax_muscle_strain", "kshape_active",
    "kshape_passive", "af", "flen", "fv_linear_extrap_threshold",
    "maximum_pennation_angle", "minimum_activation", "min_control",
    "max_control", "default_activation", "default_fiber_length",
]

# OpenSim getter -> column name in thelen_dynamics.csv (and Rust field).
DYN_OUT = [
    ("fiber_velocity", lambda m, s: m.getFiberVelocity(s)),
    ("fiber_length_dot",
     lambda m, s: m.getStateVariableDerivativeValue(s, "fiber_length")),
    ("activation_dot",
     lambda m, s: m.getStateVariableDerivativeValue(s, "activation")),
    ("tendon_force", lambda m, s: m.getTendonForce(s)),
    ("pennation_angle", lambda m, s: m.getPennationAngle(s)),
    ("tendon_length", lambda m, s: m.getTendonLength(s)),
    ("pennation_angular_velocity",
     lambda m, s: m.getPennationAngularVelocity(s)),
    ("tendon_velocity", lambda m, s: m.getTendonVelocity(s)),
    ("active_force_length", lambda m, s: m.getActiveForceLengthMultiplier(s)),
    ("passive_force_length", lambda m, s: m.getPassiveForceMultiplier(s)),
    ("force_velocity", lambda m, s: m.getForceVelocityMultiplier(s)),
    ("fiber_force", lambda m, s: m.getFiberForce(s)),
    ("fiber_stiffness_along_tendon",
     lambda m, s: m.getFiberStiffnessAlongTendon(s)),
    ("tendon_stiffness", lambda m, s: m.getTendonStiffness(s)),
    ("muscle_stiffness", lambda m, s: m.getMuscleStiffness(s)),
]


def fmt(x):
    """Shortest round-trip text for a float ('nan' / 'inf' / '-inf')."""
    x = float(x)
    if math.isnan(x):
        return "nan"
    return repr(x)


def read_params(t):
    return {
        "max_isometric_force": t.getMaxIsometricForce(),
        "optimal_fiber_length": t.getOptimalFiberLength(),
        "tendon_slack_length": t.getTendonSlackLength(),
        "pennation_angle_at_optimal": t.getPennationAngleAtOptimalFiberLength(),
        "max_contraction_velocity": t.getMaxContractionVelocity(),
        "activation_time_constant": t.get_activation_time_constant(),
        "deactivation_time_constant": t.get_deactivation_time_constant(),
        "fmax_tendon_strain": t.get_FmaxTendonStrain(),
        "fmax_muscle_strain": t.get_FmaxMuscleStrain(),
        "kshape_active": t.get_KshapeActive(),
        "kshape_passive": t.get_KshapePassive(),
        "af": t.get_Af(),
        "flen": t.get_Flen(),
        "fv_linear_extrap_threshold": t.get_fv_linear_extrap_threshold(),
        "maximum_pennation_angle": t.get_maximum_pennation_angle(),
        "minimum_activation": t.get_minimum_activation(),
        "min_control": t.getMinControl(),
        "max_control": t.getMaxControl(),
        "default_activation": t.get_default_activation(),
        "default_fiber_length": t.get_default_fiber_length(),
    }


def write_params(t, p):
    t.setMaxIsometricForce(p["max_isometric_force"])
    t.setOptimalFiberLength(p["optimal_fiber_length"])
    t.setTendonSlackLength(p["tendon_slack_length"])
    t.setPennationAngleAtOptimalFiberLength(p["pennation_angle_at_optimal"])
    t.setMaxContractionVelocity(p["max_contraction_velocity"])
    t.set_activation_time_constant(p["activation_time_constant"])
    t.set_deactivation_time_constant(p["deactivation_time_constant"])
    t.set_FmaxTendonStrain(p["fmax_tendon_strain"])
    t.set_FmaxMuscleStrain(p["fmax_muscle_strain"])
    t.set_KshapeActive(p["kshape_active"])
    t.set_KshapePassive(p["kshape_passive"])
    t.set_Af(p["af"])
    t.set_Flen(p["flen"])
    t.set_fv_linear_extrap_threshold(p["fv_linear_extrap_threshold"])
    t.set_maximum_pennation_angle(p["maximum_pennation_angle"])
    t.set_minimum_activation(p["minimum_activation"])
    t.setMinControl(p["min_control"])
    t.setMaxControl(p["max_control"])
    t.set_default_activation(p["default_activation"])
    t.set_default_fiber_length(p["default_fiber_length"])


def collect_muscles(models_dir):
    out = []
    for rel, tag in STOCK:
        model = osim.Model(os.path.join(models_dir, rel))
        muscles = model.getMuscles()
        for i in range(muscles.getSize()):
            t = osim.Thelen2003Muscle.safeDownCast(muscles.get(i))
            if t is None:
                continue
            out.append((tag + "/" + t.getName(), read_params(t)))
    # A synthetic muscle exercising non-default shape factors and limits.
    p = read_params(osim.Thelen2003Muscle("synthetic", 1500.0, 0.08, 0.15, 0.5))
    p.update({
        "max_contraction_velocity": 8.0,
        "activation_time_constant": 0.02, "deactivation_time_constant": 0.06,
        "fmax_tendon_strain": 0.05, "fmax_muscle_strain": 0.5,
        "kshape_active": 0.4, "kshape_passive": 4.5, "af": 0.3,
        "flen": 1.6, "fv_linear_extrap_threshold": 0.9,
        "maximum_pennation_angle": 1.2, "minimum_activation": 0.05,
        "min_control": 0.05,
    })
    out.append(("synthetic/edge", p))
    return out


class TinyModel:
    """A slider block pulled by one Thelen2003Muscle from the ground origin."""

    def __init__(self, params):
        m = osim.Model()
        m.setName("thelen_tiny")
        ground = m.getGround()
        block = osim.Body("block", 1.0, osim.Vec3(0), osim.Inertia(1, 1, 1))
        m.addBody(block)
        joint = osim.SliderJoint("slider", ground, osim.Vec3(0), osim.Vec3(0),
                                 block, osim.Vec3(0), osim.Vec3(0))
        m.addJoint(joint)
        mus = osim.Thelen2003Muscle("muscle", 1.0, 1.0, 1.0, 0.0)
        write_params(mus, params)
        mus.addNewPathPoint("origin", ground, osim.Vec3(0, 0, 0))
        mus.addNewPathPoint("insertion", block, osim.Vec3(0, 0, 0))
        m.addForce(mus)
        self.state = m.initSystem()
        self.model = m
        self.coord = joint.getCoordinate()
        self.muscle = osim.Thelen2003Muscle.safeDownCast(
            m.getMuscles().get(0))
        back = read_params(self.muscle)
        for k in PARAM_COLS:
            assert back[k] == params[k], (k, back[k], params[k])

    def set_path(self, length, speed):
        self.coord.setValue(self.state, length)
        self.coord.setSpeedValue(self.state, speed)

    def dynamics(self, a, e, lce, lmt, vmt):
        s, mus, model = self.state, self.muscle, self.model
        self.set_path(lmt, vmt)
        mus.setActivation(s, a)
        mus.setFiberLength(s, lce)
        model.realizeVelocity(s)
        model.setControls(s, osim.Vector(1, e))
        model.realizeAcceleration(s)
        assert mus.getExcitation(s) == e
        assert mus.getStateVariableValue(s, "activation") == a
        assert mus.getStateVariableValue(s, "fiber_length") == lce
        row = [mus.getLength(s), mus.getLengtheningSpeed(s)]
        row += [f(mus, s) for _, f in DYN_OUT]
        return row

    def equilibrium(self, a, lmt, vmt, lce_start):
        s, mus, model = self.state, self.muscle, self.model
        self.set_path(lmt, vmt)
        mus.setActivation(s, a)
        mus.setFiberLength(s, lce_start)
        model.realizeVelocity(s)
        lm, vm = mus.getLength(s), mus.getLengtheningSpeed(s)
        try:
            model.equilibrateMuscles(s)
        except Exception:  # OpenSim: MuscleCannotEquilibrate
            return [lm, vm, 0, math.nan, math.nan]
        lce = mus.getStateVariableValue(s, "fiber_length")
        model.realizeDynamics(s)
        return [lm, vm, 1, lce, mus.getTendonForce(s)]


def check_excitation_is_not_clamped():
    """Self-check of a documented behaviour: a controller's excitation outside
    [min_control, max_control] reaches the activation ODE unclamped."""
    m = osim.Model()
    ground = m.getGround()
    block = osim.Body("block", 1.0, osim.Vec3(0), osim.Inertia(1, 1, 1))
    m.addBody(block)
    joint = osim.SliderJoint("slider", ground, osim.Vec3(0), osim.Vec3(0),
                             block, osim.Vec3(0), osim.Vec3(0))
    m.addJoint(joint)
    mus = osim.Thelen2003Muscle("muscle", 800.0, 0.1, 0.2, 0.0)
    mus.addNewPathPoint("origin", ground, osim.Vec3(0))
    mus.addNewPathPoint("insertion", block, osim.Vec3(0))
    m.addForce(mus)
    pc = osim.PrescribedController()
    pc.addActuator(mus)
    pc.prescribeControlForActuator("muscle", osim.Constant(1.7))
    m.addController(pc)
    s = m.initSystem()
    joint.getCoordinate().setValue(s, 0.3)
    mus.setActivation(s, 0.5)
    mus.setFiberLength(s, 0.1)
    m.realizeAcceleration(s)
    assert mus.getExcitation(s) == 1.7
    adot = mus.getStateVariableDerivativeValue(s, "activation")
    assert adot == (1.7 - 0.5) / (mus.get_activation_time_constant() * (0.5 + 1.5 * 0.5))


def pennation(p, lce):
    h = p["optimal_fiber_length"] * math.sin(p["pennation_angle_at_optimal"])
    return math.asin(min(h / lce, math.sin(p["maximum_pennation_angle"])))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models-dir", default="/work/shared/models")
    ap.add_argument("--out-dir", default=HERE)
    args = ap.parse_args()
    osim.Logger.setLevelString("error")
    check_excitation_is_not_clamped()
    muscles = collect_muscles(args.models_dir)
    header = ("# generated by gen_thelen_reference.py with OpenSim "
              + osim.GetVersion() + "\n")

    with open(os.path.join(args.out_dir, "thelen_params.csv"), "w") as f:
        f.write(header)
        f.write(",".join(["muscle"] + PARAM_COLS + ["min_fiber_length"]) + "\n")
        for name, p in muscles:
            tiny = TinyModel(p)  # keep the model alive while using its muscle
            lmin = tiny.muscle.getMinimumFiberLength()
            f.write(",".join([name] + [fmt(p[k]) for k in PARAM_COLS]
                             + [fmt(lmin)]) + "\n")

    activations = [0.0, 0.01, 0.3, 1.0]
    norm_lengths = [0.5, 0.85, 1.1, 1.6]
    tendon_strains = [-0.01, 0.01, 0.03, 0.045]
    excitations = [-0.1, 0.0, 0.25, 1.0, 1.5]
    speed_factors = [-2.0, -0.5, 0.0, 0.5, 2.0]  # x optimal_fiber_length / s

    n_dyn = n_eq = 0
    fdyn = open(os.path.join(args.out_dir, "thelen_dynamics.csv"), "w")
    feq = open(os.path.join(args.out_dir, "thelen_equilibrium.csv"), "w")
    fdyn.write(header)
    fdyn.write(",".join(["muscle", "activation", "excitation",
                         "fiber_length_state", "mtu_length", "mtu_speed"]
                        + [c for c, _ in DYN_OUT]) + "\n")
    feq.write(header)
    feq.write("muscle,activation,mtu_length,mtu_speed,ok,fiber_length,"
              "tendon_force\n")
    for name, p in muscles:
        tiny = TinyModel(p)
        ofl = p["optimal_fiber_length"]
        tsl = p["tendon_slack_length"]
        lmin = tiny.muscle.getMinimumFiberLength()

        def dyn(a, e, lce, strain, kv):
            nonlocal n_dyn
            lce_geom = max(lce, lmin, 1e-3 * ofl)
            lmt = lce_geom * math.cos(pennation(p, lce_geom)) + tsl * (1 + strain)
            row = tiny.dynamics(a, e, lce, lmt, kv * ofl)
            fdyn.write(",".join([name, fmt(a), fmt(e), fmt(lce)]
                                + [fmt(x) for x in row]) + "\n")
            n_dyn += 1

        k = 0
        for a in activations:
            for ln in norm_lengths:
                for strain in tendon_strains:
                    dyn(a, excitations[k % 5], ln * ofl, strain,
                        speed_factors[(3 * k + k // 5) % 5])
                    k += 1
        # Activation outside [minimum_activation, 1] and odd excitations.
        dyn(1.2, 1.5, ofl, 0.01, 0.5)
        dyn(-0.05, 0.0, ofl, 0.01, -0.5)
        dyn(0.5, 0.5, ofl, 0.01, 0.0)  # e == a
        # Fibre at / below its minimum length: slack tendon (shortening ->
        # clamped) and stretched tendon (lengthening -> not clamped).
        if lmin > 0:
            low = [0.9 * lmin, lmin, 1.001 * lmin]
        else:
            low = [-0.01 * ofl, 0.0, 1e-3 * ofl]
        for lce in low:
            dyn(0.2, 0.3, lce, -0.01, -1.0)
            dyn(0.2, 0.3, lce, 0.03, 1.0)

        eq_acts = [0.0, 0.01, 0.2, 0.6, 1.0]
        eq_len = [0.3, 0.7, 1.0, 1.3, 1.6]
        cos0 = math.cos(p["pennation_angle_at_optimal"])
        for a in eq_acts:
            for fl in eq_len:
                for kv in speed_factors:
                    lmt = tsl + fl * ofl * cos0
                    row = tiny.equilibrium(a, lmt, kv * ofl, ofl)
                    feq.write(",".join([name, fmt(a)] + [fmt(x) for x in row])
                              + "\n")
                    n_eq += 1
        # Edge cases: slack or short MTU (fibre driven to its lower bound),
        # MTU speeds near/above max_contraction_velocity (solver failures).
        edge = [(fl, kv, a) for fl in (-0.2, 0.0, 0.2) for kv in (-20.0, 20.0)
                for a in (0.01, 1.0)]
        edge += [(1.0, kv, a) for kv in (-8.0, 8.0) for a in (0.01, 1.0)]
        for fl, kv, a in edge:
            row = tiny.equilibrium(a, tsl + fl * ofl, kv * ofl, ofl)
            feq.write(",".join([name, fmt(a)] + [fmt(x) for x in row]) + "\n")
            n_eq += 1
    fdyn.close()
    feq.close()
    print(f"{len(muscles)} muscles, {n_dyn} dynamics rows, {n_eq} equilibrium rows",
          file=sys.stderr)


if __name__ == "__main__":
    main()
