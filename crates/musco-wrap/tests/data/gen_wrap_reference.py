#!/usr/bin/env python3
"""Generate OpenSim 4.6 reference data for musco-wrap's tests.

Deterministic (fixed grids and a fixed RNG seed). Writes, next to this file:

  <name>_model.csv   static description of every wrapped path
      muscle,<name>,<n path points>,<n path wraps>
      point,<muscle>,<i>,<parent frame>,x,y,z          (location in the frame)
      wrap,<muscle>,<k>,<object>,<frame>,<type>,d0,d1,d2,<quadrant>,<method>,
           <range0>,<range1>,<active>,R00..R22,px,py,pz
           (type cylinder: d0=radius d1=length; sphere: d0=radius;
            ellipsoid: dimensions; R,p = WrapObject::getTransform(), the
            object's pose in its frame)
  <name>_states.csv  one block per evaluated state, in evaluation order
      state,<k>,<coordinate values...>
      frame,<k>,<frame>,R00..R22,px,py,pz      (getTransformInGround; written
                                               only when it changed)
      path,<k>,<muscle>,<OpenSim length>,<path code>,<x y z of tangent pts>
           (tangent points with 12 significant digits)
           path code: '|'-joined entries of getCurrentPath: a PathPointSet
           index, or w<k>a / w<k>b for the first/second PathWrapPoint of
           PathWrap k.

  <name>_dyn.csv     velocity-level reference (arm26, rajagopal)
      state,<k>,<q values...>,<u values...>
      frame,<k>,<frame>,R00..R22,px,py,pz
      vel,<k>,<frame>,wx,wy,wz,vx,vy,vz          (getVelocityInGround)
      dyn,<k>,<muscle>,<length>,<lengthening speed>,<path code>,
          <moment arm for each Jacobian coordinate>,<tangent pts>
      jac,<k>,<coordinate>,<frame>,wx,..,vz      (velocities for u = e_coord)

Models: arm26 (25x25 grid of r_shoulder_elev x r_elbow_flex), Rajagopal2016
(right-leg muscles with wrap cylinders, random poses) and a synthetic model
(free-floating path points around a sphere, an ellipsoid and a cylinder with
every quadrant and method, plus multi-wrap paths).

Usage: python3 gen_wrap_reference.py   (needs `import opensim`, 4.6)
"""
import math
import os
import random

import opensim as osim

osim.Logger.setLevelString('error')
HERE = os.path.dirname(os.path.abspath(__file__))
MODELS = '/work/shared/models'


def f(x):
    return repr(float(x))


def mat_vec(R, p):
    return [f(R.get(i, j)) for i in range(3) for j in range(3)] + [f(p.get(i)) for i in range(3)]


def geometry_path(force):
    return osim.GeometryPath.safeDownCast(osim.PathActuator.safeDownCast(force).getPath()) \
        if osim.PathActuator.safeDownCast(force) is not None else None


def wrap_row(name, k, pw):
    wo = pw.getWrapObject()
    t = wo.getConcreteClassName()
    if t == 'WrapCylinder':
        c = osim.WrapCylinder.safeDownCast(wo)
        typ, d = 'cylinder', [c.get_radius(), c.get_length(), 0.0]
    elif t == 'WrapSphere':
        c = osim.WrapSphere.safeDownCast(wo)
        typ, d = 'sphere', [c.get_radius(), 0.0, 0.0]
    elif t == 'WrapEllipsoid':
        c = osim.WrapEllipsoid.safeDownCast(wo)
        dims = c.get_dimensions()
        typ, d = 'ellipsoid', [dims.get(0), dims.get(1), dims.get(2)]
    else:
        raise RuntimeError('unsupported wrap type ' + t)
    X = wo.getTransform()
    return ['wrap', name, str(k), wo.getName(), wo.getFrame().getName(), typ] + [f(x) for x in d] + [
        wo.get_quadrant(), pw.get_method(), str(pw.get_range(0)), str(pw.get_range(1)),
        '1' if wo.get_active() else '0'] + mat_vec(X.R(), X.p())


def describe(model, muscles):
    rows, frames = [], set()
    for name in muscles:
        gp = geometry_path(model.getForceSet().get(name))
        pps, ws = gp.getPathPointSet(), gp.getWrapSet()
        rows.append(['muscle', name, str(pps.getSize()), str(ws.getSize())])
        for i in range(pps.getSize()):
            pp = osim.PathPoint.safeDownCast(pps.get(i))
            assert pp is not None, 'only fixed PathPoints supported here'
            fr = pp.getParentFrame()
            frames.add(fr.getName())
            loc = pp.get_location()
            rows.append(['point', name, str(i), fr.getName()] + [f(loc.get(j)) for j in range(3)])
        for k in range(ws.getSize()):
            r = wrap_row(name, k, ws.get(k))
            frames.add(r[4])
            rows.append(r)
    return rows, sorted(frames)


def path_row(k, name, gp, s):
    length = gp.getLength(s)
    pps, ws = gp.getPathPointSet(), gp.getWrapSet()
    pnames = [pps.get(i).getName() for i in range(pps.getSize())]
    wnames = [ws.get(j).getWrapObject().getName() for j in range(ws.getSize())]
    cur = gp.getCurrentPath(s)
    code, xyz, seen = [], [], set()
    for i in range(cur.getSize()):
        p = cur.get(i)
        wo = p.getWrapObject()
        if wo is None:
            code.append(str(pnames.index(p.getName())))
        else:
            w = wnames.index(wo.getName())
            tag = 'w%d%s' % (w, 'b' if w in seen else 'a')
            seen.add(w)
            code.append(tag)
            g = p.getLocationInGround(s)
            xyz += ['%.12g' % g.get(j) for j in range(3)]
    return ['path', str(k), name, f(length), '|'.join(code)] + xyz


def frame_rows(k, model, frames, s, last=None):
    """Frame poses; with `last` (a dict), only those that changed."""
    rows = []
    for fr in frames:
        frame = model.getGround() if fr == 'ground' else model.getBodySet().get(fr)
        X = frame.getTransformInGround(s)
        vals = mat_vec(X.R(), X.p())
        if last is not None:
            if last.get(fr) == vals:
                continue
            last[fr] = vals
        rows.append(['frame', str(k), fr] + vals)
    return rows


def write(name, rows):
    with open(os.path.join(HERE, name), 'w') as fh:
        for r in rows:
            fh.write(','.join(r) + '\n')


def run(tag, model, muscles, coord_sets):
    """coord_sets: list of lists of (coordinate name, value)."""
    s = model.initSystem()
    mrows, frames = describe(model, muscles)
    write(tag + '_model.csv', mrows)
    srows = []
    last = {}
    cs = model.getCoordinateSet()
    for k, values in enumerate(coord_sets):
        for cname, v in values:
            cs.get(cname).setValue(s, v, False)
        model.realizePosition(s)
        srows.append(['state', str(k)] + [f(v) for _, v in values])
        srows += frame_rows(k, model, frames, s, last)
        for name in muscles:
            srows.append(path_row(k, name, geometry_path(model.getForceSet().get(name)), s))
    write(tag + '_states.csv', srows)


def arm26():
    model = osim.Model(os.path.join(MODELS, 'Arm26/arm26.osim'))
    muscles = [model.getMuscles().get(i).getName() for i in range(model.getMuscles().getSize())]
    sh = model.getCoordinateSet().get('r_shoulder_elev')
    el = model.getCoordinateSet().get('r_elbow_flex')
    n = 25
    lin = lambda c: [c.getRangeMin() + (c.getRangeMax() - c.getRangeMin()) * i / (n - 1) for i in range(n)]
    sets = [[('r_shoulder_elev', a), ('r_elbow_flex', b)] for a in lin(sh) for b in lin(el)]
    run('arm26', model, muscles, sets)


def rajagopal():
    model = osim.Model(os.path.join(MODELS, 'RajagopalModel/Rajagopal2016.osim'))
    muscles = []
    fs = model.getForceSet()
    for i in range(fs.getSize()):
        gp = geometry_path(fs.get(i))
        if gp is not None and gp.getWrapSet().getSize() > 0 and fs.get(i).getName().endswith('_r'):
            muscles.append(fs.get(i).getName())
    rng = random.Random(20240611)
    cs = model.getCoordinateSet()
    names = [cs.get(i).getName() for i in range(cs.getSize())]
    sets = []
    for _ in range(150):
        vals = []
        for cn in names:
            c = cs.get(cn)
            lo, hi = c.getRangeMin(), c.getRangeMax()
            if c.getMotionType() == 2:  # translational: stay near the default
                lo, hi = max(lo, -0.2), min(hi, 0.2)
            lo, hi = max(lo, -math.pi), min(hi, math.pi)
            vals.append((cn, rng.uniform(lo, hi)))
        sets.append(vals)
    run('rajagopal', model, muscles, sets)


def synthetic():
    """Free-floating path points (bodies on FreeJoints) around ground-fixed
    wrap objects: every quadrant for each surface type, every method for the
    ellipsoid, and a few multi-wrap paths."""
    model = osim.Model()
    model.setName('wrap_synthetic')
    ground = model.getGround()
    bodies = []
    for bn in ['b1', 'b2', 'b3']:
        b = osim.Body(bn, 1.0, osim.Vec3(0), osim.Inertia(0.1, 0.1, 0.1))
        model.addBody(b)
        j = osim.FreeJoint('j_' + bn, ground, b)
        model.addJoint(j)
        bodies.append(b)

    quadrants = ['all', 'x', '-x', 'y', '-y', 'z', '-z']
    rot = osim.Vec3(0.3, -0.2, 0.5)
    tr = osim.Vec3(0.01, -0.02, 0.005)

    def add_wrap(obj, name):
        obj.setName(name)
        obj.set_xyz_body_rotation(rot)
        obj.set_translation(tr)
        ground.addWrapObject(obj)

    for q in quadrants:
        c = osim.WrapCylinder()
        c.set_radius(0.05)
        c.set_length(0.2)
        c.set_quadrant(q)
        add_wrap(c, 'cyl_' + q)
        sp = osim.WrapSphere()
        sp.set_radius(0.05)
        sp.set_quadrant(q)
        add_wrap(sp, 'sph_' + q)
        e = osim.WrapEllipsoid()
        e.set_dimensions(osim.Vec3(0.06, 0.04, 0.05))
        e.set_quadrant(q)
        add_wrap(e, 'ell_' + q)

    muscles = []

    def add_path(name, pts, wraps):
        a = osim.PathActuator()
        a.setName(name)
        for i, b in enumerate(pts):
            a.addNewPathPoint('%s-P%d' % (name, i + 1), bodies[b], osim.Vec3(0))
        model.addForce(a)
        gp = osim.GeometryPath.safeDownCast(a.updPath())
        for obj, method, rng_ in wraps:
            wo = ground.getWrapObject(obj)
            gp.addPathWrap(wo)
            pw = gp.updWrapSet().get(gp.getWrapSet().getSize() - 1)
            pw.set_method(method)
            pw.set_range(0, rng_[0])
            pw.set_range(1, rng_[1])
        muscles.append(name)

    whole = (-1, -1)
    for q in quadrants:
        add_path('cyl_' + q, [0, 1], [('cyl_' + q, 'hybrid', whole)])
        add_path('sph_' + q, [0, 1], [('sph_' + q, 'hybrid', whole)])
        for meth in ['hybrid', 'midpoint', 'axial']:
            add_path('ell_%s_%s' % (q, meth), [0, 1], [('ell_' + q, meth, whole)])
    add_path('multi_cyl_ell', [0, 2, 1], [('cyl_all', 'hybrid', whole), ('ell_all', 'hybrid', whole)])
    add_path('multi_sph_cylx', [0, 2, 1], [('sph_all', 'hybrid', whole), ('cyl_x', 'hybrid', whole)])
    add_path('multi_seg_cyl_sph', [0, 1], [('cyl_y', 'hybrid', whole), ('sph_-z', 'hybrid', whole)])
    add_path('multi_range', [0, 2, 1], [('ell_-y', 'midpoint', (2, 3)), ('cyl_all', 'hybrid', (1, 2))])
    model.finalizeConnections()

    rng = random.Random(12345)
    center = [0.01, -0.02, 0.005]

    def rand_dir(bias=None, spread=1.0):
        while True:
            u = [rng.gauss(0, spread) for _ in range(3)]
            if bias is not None:
                u = [u[i] + bias[i] for i in range(3)]
            n = math.sqrt(sum(x * x for x in u))
            if n > 1e-6:
                return [x / n for x in u]

    def at(u):
        rho = rng.uniform(0.055, 0.2)
        return [center[i] + rho * u[i] for i in range(3)]

    # b1 anywhere; b2 roughly opposite b1 (so that most segments cross the
    # objects); b3 anywhere.
    sets = []
    for _ in range(120):
        u1 = rand_dir()
        u2 = rand_dir([-x for x in u1], 0.6)
        u3 = rand_dir()
        vals = []
        for p in (at(u1), at(u2), at(u3)):
            vals += [(None, x) for x in p]
        sets.append(vals)
    s = model.initSystem()
    cs = model.getCoordinateSet()
    cs_names = [cs.get(i).getName() for i in range(cs.getSize())]
    fixed = []
    for vals in sets:
        fv = []
        for bi, bn in enumerate(['b1', 'b2', 'b3']):
            jn = [c for c in cs_names if c.startswith('j_' + bn)]
            for i in range(3):
                fv.append((jn[3 + i], vals[3 * bi + i][1]))
        fixed.append(fv)
    run('synthetic', model, muscles, fixed)


def spatial(frame, s):
    V = frame.getVelocityInGround(s)
    return [f(V.get(0).get(i)) for i in range(3)] + [f(V.get(1).get(i)) for i in range(3)]


def run_dyn(tag, model, muscles, states, jac_coords):
    """Velocity-level reference: for each state (q, u) the frames' poses and
    spatial velocities, OpenSim's length and lengthening speed, and (for
    `jac_coords`) the moment arms together with the frames' velocities for
    u = unit speed of that coordinate (Jacobian columns)."""
    s = model.initSystem()
    _, frames = describe(model, muscles)
    cs = model.getCoordinateSet()
    get = lambda fr: model.getGround() if fr == 'ground' else model.getBodySet().get(fr)
    rows = []
    for k, (qs, us) in enumerate(states):
        for (cn, q), (_, u) in zip(qs, us):
            cs.get(cn).setValue(s, q, False)
            cs.get(cn).setSpeedValue(s, u)
        model.realizeVelocity(s)
        rows.append(['state', str(k)] + [f(q) for _, q in qs] + [f(u) for _, u in us])
        rows += frame_rows(k, model, frames, s)
        for fr in frames:
            rows.append(['vel', str(k), fr] + spatial(get(fr), s))
        for name in muscles:
            gp = geometry_path(model.getForceSet().get(name))
            pr = path_row(k, name, gp, s)
            mas = [f(gp.computeMomentArm(s, cs.get(c))) for c in jac_coords]
            rows.append(['dyn', str(k), name, pr[3], f(gp.getLengtheningSpeed(s)), pr[4]] + mas + pr[5:])
        for c in jac_coords:
            for cn, _ in us:
                cs.get(cn).setSpeedValue(s, 1.0 if cn == c else 0.0)
            model.realizeVelocity(s)
            for fr in frames:
                rows.append(['jac', str(k), c, fr] + spatial(get(fr), s))
    write(tag + '_dyn.csv', rows)


def arm26_dyn():
    model = osim.Model(os.path.join(MODELS, 'Arm26/arm26.osim'))
    muscles = [model.getMuscles().get(i).getName() for i in range(model.getMuscles().getSize())]
    rng = random.Random(777)
    cs = model.getCoordinateSet()
    names = [cs.get(i).getName() for i in range(cs.getSize())]
    states = []
    for _ in range(40):
        qs = [(c, rng.uniform(cs.get(c).getRangeMin(), cs.get(c).getRangeMax())) for c in names]
        us = [(c, rng.uniform(-3.0, 3.0)) for c in names]
        states.append((qs, us))
    run_dyn('arm26', model, muscles, states, names)


def rajagopal_dyn():
    model = osim.Model(os.path.join(MODELS, 'RajagopalModel/Rajagopal2016.osim'))
    fs = model.getForceSet()
    muscles = [fs.get(i).getName() for i in range(fs.getSize())
               if geometry_path(fs.get(i)) is not None
               and geometry_path(fs.get(i)).getWrapSet().getSize() > 0 and fs.get(i).getName().endswith('_r')]
    rng = random.Random(4242)
    cs = model.getCoordinateSet()
    names = [cs.get(i).getName() for i in range(cs.getSize())]
    states = []
    for _ in range(30):
        qs, us = [], []
        for cn in names:
            c = cs.get(cn)
            lo, hi = c.getRangeMin(), c.getRangeMax()
            if c.getMotionType() == 2:
                lo, hi = max(lo, -0.2), min(hi, 0.2)
            lo, hi = max(lo, -math.pi), min(hi, math.pi)
            qs.append((cn, rng.uniform(lo, hi)))
            us.append((cn, rng.uniform(-2.0, 2.0)))
        states.append((qs, us))
    run_dyn('rajagopal', model, muscles, states, [])


if __name__ == '__main__':
    arm26()
    rajagopal()
    synthetic()
    arm26_dyn()
    rajagopal_dyn()
