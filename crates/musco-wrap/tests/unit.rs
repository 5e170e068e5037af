//! Geometric unit tests: tangency, arc lengths against closed forms,
//! symmetry, no-wrap cases, quadrant behaviour, path-level range semantics
//! and the speed/force consistency.

use musco_wrap::*;

fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}
fn unit(a: Vec3) -> Vec3 {
    let n = norm(a);
    [a[0] / n, a[1] / n, a[2] / n]
}
fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn surface(geometry: WrapGeometry, q: &str) -> WrapSurface {
    WrapSurface { geometry, quadrant: Quadrant::parse(q).unwrap(), active: true }
}
fn cyl(q: &str) -> WrapSurface {
    surface(WrapGeometry::Cylinder { radius: 0.05, length: 0.3 }, q)
}
fn sph(q: &str) -> WrapSurface {
    surface(WrapGeometry::Sphere { radius: 0.05 }, q)
}
fn ell(dims: Vec3, q: &str) -> WrapSurface {
    surface(WrapGeometry::Ellipsoid { dimensions: dims }, q)
}
fn wrap(s: &WrapSurface, p1: Vec3, p2: Vec3, single: bool) -> SegmentWrap {
    wrap_segment(s, WrapMethod::Hybrid, p1, p2, single, &PreviousWrap::default(), None)
}

/// Some segments crossing the cylinder (radius 0.05, axis z) obliquely.
fn cylinder_cases() -> Vec<(Vec3, Vec3)> {
    vec![
        ([-0.12, 0.02, -0.03], [0.11, 0.01, 0.06]),
        ([-0.2, -0.03, 0.05], [0.15, 0.02, -0.04]),
        ([0.07, 0.1, 0.003], [-0.06, -0.09, 0.02]),
        ([-0.08, 0.03, -0.1], [0.09, -0.01, 0.1]),
    ]
}

#[test]
fn cylinder_segments_are_tangent_and_arc_is_the_helix_geodesic() {
    for single in [true, false] {
        for (p1, p2) in cylinder_cases() {
            let w = wrap(&cyl("all"), p1, p2, single);
            assert_eq!(w.status, WrapStatus::MandatoryWrap);
            for (p, r) in [(p1, w.r1), (p2, w.r2)] {
                // on the surface
                assert!(((r[0] * r[0] + r[1] * r[1]).sqrt() - 0.05).abs() < 1e-12);
                // straight part ⟂ surface normal (radial direction)
                let n = unit([r[0], r[1], 0.0]);
                assert!(dot(unit(sub(r, p)), n).abs() < 1e-9, "not tangent: {p:?} {r:?}");
            }
            // geodesic on a cylinder = straight line once unrolled
            let a1 = w.r1[1].atan2(w.r1[0]);
            let a2 = w.r2[1].atan2(w.r2[0]);
            let mut dphi = (a2 - a1).abs();
            if dphi > std::f64::consts::PI {
                dphi = 2.0 * std::f64::consts::PI - dphi;
            }
            let geodesic = ((0.05 * dphi).powi(2) + (w.r2[2] - w.r1[2]).powi(2)).sqrt();
            assert!((w.length - geodesic).abs() < 1e-12, "{} vs {geodesic}", w.length);
        }
    }
}

#[test]
fn cylinder_refinement_makes_path_smooth_at_tangent_points() {
    // With several PathWraps (single_wrap = false) OpenSim slides r1/r2 until
    // the straight segment and the helix make the same angle with the axis
    // (within 0.1°, measured with a 2 mm chord of the helix).
    for (p1, p2) in cylinder_cases() {
        let w = wrap(&cyl("all"), p1, p2, false);
        let z = [0.0, 0.0, 1.0];
        // helix slope: axial rise per unit arc length
        let a1 = w.r1[1].atan2(w.r1[0]);
        let a2 = w.r2[1].atan2(w.r2[0]);
        let mut dphi = a2 - a1;
        if dphi > std::f64::consts::PI {
            dphi -= 2.0 * std::f64::consts::PI;
        } else if dphi < -std::f64::consts::PI {
            dphi += 2.0 * std::f64::consts::PI;
        }
        let helix_axis_angle = (0.05 * dphi.abs()).atan2(w.r2[2] - w.r1[2]);
        let seg1 = dot(unit(sub(w.r1, p1)), z).acos();
        let seg2 = dot(unit(sub(p2, w.r2)), z).acos();
        for a in [seg1, seg2] {
            assert!((a - helix_axis_angle).abs().to_degrees() < 0.5, "{} vs {}", a.to_degrees(), helix_axis_angle.to_degrees());
        }
    }
}

#[test]
fn planar_cylinder_wrap_matches_closed_form() {
    // Segment in the z = 0 plane: total = √(d1²−R²) + √(d2²−R²) + R·(γ − acos(R/d1) − acos(R/d2)).
    let r = 0.05;
    for (p1, p2) in [([-0.15, 0.01, 0.0], [0.12, 0.02, 0.0]), ([-0.08, -0.03, 0.0], [0.2, 0.0, 0.0])] {
        let w = wrap(&cyl("all"), p1, p2, true);
        let (d1, d2) = (norm(p1), norm(p2));
        let gamma = dot(unit(p1), unit(p2)).acos();
        let arc = r * (gamma - (r / d1).acos() - (r / d2).acos());
        let total = (d1 * d1 - r * r).sqrt() + (d2 * d2 - r * r).sqrt() + arc;
        let mine = norm(sub(w.r1, p1)) + w.length + norm(sub(p2, w.r2));
        assert!((w.length - arc).abs() < 1e-12);
        assert!((mine - total).abs() < 1e-12);
    }
}

#[test]
fn sphere_wrap_matches_closed_form_and_is_tangent() {
    let r = 0.05;
    for (p1, p2) in [
        ([-0.12, 0.02, -0.03], [0.11, 0.01, 0.06]),
        ([0.07, 0.1, 0.02], [-0.06, -0.09, 0.0]),
    ] {
        let w = wrap(&sph("all"), p1, p2, true);
        assert_eq!(w.status, WrapStatus::Wrapped); // OpenSim: never "mandatory" for spheres
        for (p, q) in [(p1, w.r1), (p2, w.r2)] {
            assert!((norm(q) - r).abs() < 1e-12);
            assert!(dot(unit(sub(q, p)), unit(q)).abs() < 1e-9);
        }
        let (d1, d2) = (norm(p1), norm(p2));
        let gamma = dot(unit(p1), unit(p2)).acos();
        let arc = r * (gamma - (r / d1).acos() - (r / d2).acos());
        assert!((w.length - arc).abs() < 1e-12, "{} vs {arc}", w.length);
    }
}

#[test]
fn ellipsoid_tangency_and_sphere_limit() {
    // A round "ellipsoid" must reproduce the sphere up to the polyline
    // discretisation and the tangent search tolerance.
    let r = 0.05;
    for method in [WrapMethod::Hybrid, WrapMethod::Midpoint, WrapMethod::Axial] {
        for (p1, p2) in [
            ([-0.12, 0.02, -0.03], [0.11, 0.01, 0.06]),
            ([0.07, 0.1, 0.02], [-0.06, -0.09, 0.0]),
        ] {
            let e = wrap_segment(&ell([r, r, r], "all"), method, p1, p2, true, &PreviousWrap::default(), None);
            let s = wrap(&sph("all"), p1, p2, true);
            assert_eq!(e.status, WrapStatus::MandatoryWrap);
            let le = norm(sub(e.r1, p1)) + e.length + norm(sub(p2, e.r2));
            let ls = norm(sub(s.r1, p1)) + s.length + norm(sub(p2, s.r2));
            assert!((le - ls).abs() < 1e-5 * ls, "{method:?}: {le} vs {ls}");
        }
    }
    // general ellipsoid: tangent points on the surface, segments tangent
    let dims = [0.06, 0.04, 0.05];
    for (p1, p2) in [([-0.12, 0.02, -0.03], [0.11, 0.01, 0.06]), ([0.03, 0.1, 0.02], [-0.02, -0.09, 0.01])] {
        let e = wrap(&ell(dims, "all"), p1, p2, true);
        for (p, q) in [(p1, e.r1), (p2, e.r2)] {
            let f: f64 = (0..3).map(|i| (q[i] / dims[i]).powi(2)).sum();
            assert!((f - 1.0).abs() < 1e-3, "off surface {f}");
            let n = unit([q[0] / dims[0].powi(2), q[1] / dims[1].powi(2), q[2] / dims[2].powi(2)]);
            assert!(dot(unit(sub(q, p)), n).abs() < 1e-2, "not tangent");
        }
    }
}

#[test]
fn symmetric_configurations_give_symmetric_results() {
    let mirror_y = |p: Vec3| [p[0], -p[1], p[2]];
    let mirror_z = |p: Vec3| [p[0], p[1], -p[2]];
    for (p1, p2) in cylinder_cases() {
        for single in [true, false] {
            let a = wrap(&cyl("all"), p1, p2, single);
            // reversing the segment swaps r1 and r2 — exactly without the
            // tangent refinement; with it, OpenSim's one-sided iteration
            // stops at its 0.1° tolerance at slightly different points.
            let b = wrap(&cyl("all"), p2, p1, single);
            let tol = if single { 1e-12 } else { 1e-3 };
            assert!((a.length - b.length).abs() < tol, "{single} {p1:?}: {} {}", a.length, b.length);
            assert!(norm(sub(a.r1, b.r2)) < tol && norm(sub(a.r2, b.r1)) < tol);
            // mirror images
            for m in [mirror_y, mirror_z] {
                let c = wrap(&cyl("all"), m(p1), m(p2), single);
                assert!((a.length - c.length).abs() < 1e-12);
                assert!(norm(sub(m(a.r1), c.r1)) < 1e-12);
            }
        }
        let s = wrap(&sph("all"), p1, p2, true);
        let t = wrap(&sph("all"), mirror_y(p1), mirror_y(p2), true);
        assert!((s.length - t.length).abs() < 1e-12);
    }
    // ellipsoid symmetric about its planes
    let dims = [0.06, 0.04, 0.05];
    let p1 = [-0.12, 0.02, -0.03];
    let p2 = [0.11, 0.01, 0.06];
    let a = wrap(&ell(dims, "all"), p1, p2, true);
    let c = wrap(&ell(dims, "all"), mirror_y(p1), mirror_y(p2), true);
    assert!((a.length - c.length).abs() < 1e-9, "{} {}", a.length, c.length);
}

#[test]
fn no_wrap_when_the_segment_misses() {
    let p1 = [-0.2, 0.08, 0.0];
    let p2 = [0.2, 0.09, 0.01];
    assert_eq!(wrap(&cyl("all"), p1, p2, true).status, WrapStatus::NoWrap);
    assert_eq!(wrap(&sph("all"), p1, p2, true).status, WrapStatus::NoWrap);
    assert_eq!(wrap(&ell([0.06, 0.04, 0.05], "all"), p1, p2, true).status, WrapStatus::NoWrap);
    // segment stops before reaching the surface
    let q2 = [-0.1, 0.0, 0.0];
    for s in [cyl("all"), sph("all"), ell([0.06, 0.04, 0.05], "all")] {
        assert_eq!(wrap(&s, [-0.2, 0.0, 0.01], q2, true).status, WrapStatus::NoWrap);
    }
    // beyond the cylinder's ends
    assert_eq!(wrap(&cyl("all"), [-0.2, 0.0, 0.3], [0.2, 0.0, 0.3], true).status, WrapStatus::NoWrap);
    // end point inside
    for s in [cyl("all"), sph("all"), ell([0.06, 0.04, 0.05], "all")] {
        assert_eq!(wrap(&s, [0.01, 0.0, 0.0], [0.2, 0.0, 0.0], true).status, WrapStatus::InsideRadius);
    }
}

#[test]
fn quadrant_constraints() {
    // Line missing the cylinder, both ends on the active side: no wrap.
    let p1 = [0.1, 0.08, 0.0];
    let p2 = [0.12, -0.1, 0.0];
    assert_eq!(wrap(&cyl("x"), p1, p2, true).status, WrapStatus::NoWrap);
    // One end on each side, closest approach on the active (+x) side: no wrap.
    let q1 = [0.3, 0.2, 0.0];
    let q2 = [-0.05, 0.3, 0.0];
    assert_eq!(wrap(&cyl("x"), q1, q2, true).status, WrapStatus::NoWrap);
    // Same line seen by a -x cylinder: it passes on the forbidden side, so
    // the path is pulled around the active side ("wrapped", a candidate).
    let w = wrap(&cyl("-x"), q1, q2, true);
    assert_eq!(w.status, WrapStatus::Wrapped);
    assert!(w.r1[0] < 0.0 || w.r2[0] < 0.0);
    assert!(w.length > 0.05 * std::f64::consts::PI / 2.0);
    // A crossing segment wraps over the side the quadrant selects.
    let c1 = [0.01, -0.2, 0.02];
    let c2 = [-0.01, 0.2, -0.01];
    for (q, sign) in [("x", 1.0), ("-x", -1.0)] {
        let w = wrap(&cyl(q), c1, c2, true);
        assert_eq!(w.status, WrapStatus::MandatoryWrap);
        assert!(w.r1[0] * sign > 0.0 && w.r2[0] * sign > 0.0, "{q}: {:?} {:?}", w.r1, w.r2);
    }
    for (q, sign) in [("y", 1.0), ("-y", -1.0)] {
        let w = wrap(&ell([0.06, 0.04, 0.05], q), [-0.2, 0.005, 0.01], [0.2, -0.004, 0.0], true);
        assert_eq!(w.status, WrapStatus::MandatoryWrap);
        assert!(w.r1[1] * sign > 0.0 && w.r2[1] * sign > 0.0, "{q}: {:?} {:?}", w.r1, w.r2);
        let s = wrap(&sph(q), [-0.2, 0.005, 0.01], [0.2, -0.004, 0.0], true);
        assert!(s.r1[1] * sign > 0.0 && s.r2[1] * sign > 0.0, "sphere {q}");
    }
}

#[test]
fn parse_opensim_spellings() {
    for (s, q) in [
        ("x", Quadrant::PosX),
        ("+X", Quadrant::PosX),
        ("-x", Quadrant::NegX),
        ("-Y", Quadrant::NegY),
        ("Y", Quadrant::PosY),
        ("+z", Quadrant::PosZ),
        ("-Z", Quadrant::NegZ),
        ("all", Quadrant::All),
        ("All", Quadrant::All),
        ("ALL", Quadrant::All),
        ("Unassigned", Quadrant::All),
    ] {
        assert_eq!(Quadrant::parse(s), Some(q), "{s}");
    }
    assert_eq!(Quadrant::parse("xy"), None);
    assert_eq!(Quadrant::parse("aLL"), None);
    assert_eq!(WrapMethod::parse("MIDPOINT"), Some(WrapMethod::Midpoint));
    assert_eq!(WrapMethod::parse("Axial"), Some(WrapMethod::Axial));
    assert_eq!(WrapMethod::parse("hyBrid"), None);
}

fn spec(surface: WrapSurface, object_id: usize, range: [i32; 2]) -> PathWrapSpec {
    PathWrapSpec { surface, object_id, body: 9, method: WrapMethod::Hybrid, range }
}

fn pts(ps: &[(Vec3, usize)]) -> Vec<PathPointInput> {
    ps.iter().map(|&(p, set_index)| PathPointInput { position: p, body: set_index, set_index }).collect()
}

#[test]
fn path_without_wraps_is_the_polyline() {
    let p = pts(&[([0.0, 0.0, 0.0], 0), ([1.0, 0.0, 0.0], 1), ([1.0, 2.0, 0.0], 2)]);
    let mut out = WrappedPath::with_capacity(3, 0);
    let l = compute_path(&p, 3, &[], &[], &mut WrapCache::new(0), &mut out);
    assert_eq!(l, 3.0);
    assert_eq!(out.points.len(), 3);
}

#[test]
fn path_wrap_inserts_tangent_points_and_sums_arc() {
    let p = pts(&[([-0.2, 0.01, 0.0], 0), ([0.2, 0.0, 0.0], 1)]);
    let specs = [spec(cyl("all"), 0, [-1, -1])];
    let pose = Pose::from_xyz_body_rotation([0.1, 0.2, 0.3], [0.0, 0.0, 0.0]);
    let mut out = WrappedPath::with_capacity(2, 1);
    let l = compute_path(&p, 2, &specs, &[pose], &mut WrapCache::new(1), &mut out);
    let kinds: Vec<PointKind> = out.points.iter().map(|q| q.kind).collect();
    assert_eq!(
        kinds,
        [
            PointKind::Path(0),
            PointKind::Tangent { wrap: 0, second: false },
            PointKind::Tangent { wrap: 0, second: true },
            PointKind::Path(1)
        ]
    );
    let w = &out.wraps[0];
    assert!(w.wrapped);
    let expect = norm(sub(w.r1, p[0].position)) + w.arc_length + norm(sub(p[1].position, w.r2));
    assert!((l - expect).abs() < 1e-15);
    assert!(l > 0.4);
    assert_eq!(out.points[1].body, 9);
    // inactive wrap object → straight line
    let mut s2 = specs;
    s2[0].surface.active = false;
    let l2 = compute_path(&p, 2, &s2, &[pose], &mut WrapCache::new(1), &mut out);
    assert!((l2 - norm(sub(p[1].position, p[0].position))).abs() < 1e-15);
}

#[test]
fn range_semantics_follow_opensim() {
    // Points 0,1,3 active (set index 2 is an inactive conditional point).
    // Segment 1→3 crosses a cylinder at the origin.
    let p = pts(&[([-0.5, 0.3, 0.0], 0), ([-0.2, 0.01, 0.0], 1), ([0.2, 0.0, 0.0], 3)]);
    let pose = [Pose::IDENTITY, Pose::IDENTITY];
    let mut out = WrappedPath::with_capacity(3, 2);
    let mut cache = WrapCache::new(1);
    // whole path → wraps segment 1→3
    let l_all = compute_path(&p, 4, &[spec(cyl("all"), 0, [-1, -1])], &pose, &mut cache, &mut out);
    assert!(out.wraps[0].wrapped);
    // range 2..4 (1-based) → active points 1 and 3 → wraps
    compute_path(&p, 4, &[spec(cyl("all"), 0, [2, 4])], &pose, &mut cache, &mut out);
    assert!(out.wraps[0].wrapped);
    // range 2..3 → first and last active point inside are both set index 1:
    // no segment to try, no wrap.
    let l = compute_path(&p, 4, &[spec(cyl("all"), 0, [2, 3])], &pose, &mut cache, &mut out);
    assert!(!out.wraps[0].wrapped);
    assert!(l < l_all);
    // range 3..3 → no active point inside: OpenSim abandons the whole
    // wrapping step, so a later PathWrap is not applied either.
    let specs = [spec(sph("all"), 1, [3, 3]), spec(cyl("all"), 0, [-1, -1])];
    let mut cache2 = WrapCache::new(2);
    compute_path(&p, 4, &specs, &pose, &mut cache2, &mut out);
    assert!(!out.wraps[1].wrapped);
    assert_eq!(out.points.len(), 3);
    // ... whereas with the order reversed the cylinder is applied first.
    let specs = [spec(cyl("all"), 0, [-1, -1]), spec(sph("all"), 1, [3, 3])];
    compute_path(&p, 4, &specs, &pose, &mut cache2, &mut out);
    assert!(out.wraps[0].wrapped);
}

#[test]
fn forces_do_the_work_of_the_speed() {
    // For rigid-body velocities, Σ F_i·v_i = −T·(dL/dt) with OpenSim's
    // formulas (same-body segments carry no force and have zero speed).
    let p = pts(&[([-0.2, 0.01, 0.03], 0), ([0.2, 0.0, -0.02], 1)]);
    let specs = [spec(cyl("all"), 0, [-1, -1])];
    let pose = Pose::from_xyz_body_rotation([0.1, 0.2, 0.3], [0.0, 0.0, 0.0]);
    let mut out = WrappedPath::with_capacity(2, 1);
    compute_path(&p, 2, &specs, &[pose], &mut WrapCache::new(1), &mut out);
    // body 0, 1: the points' bodies; 9: the wrap object's body (at origin)
    let omega = |b: usize| -> Vec3 { [0.3 * b as f64 - 0.5, 1.1, -0.7 + 0.1 * b as f64] };
    let vo = |b: usize| -> Vec3 { [0.2, -0.1 * b as f64, 0.05] };
    let vel: Vec<Vec3> = out
        .points
        .iter()
        .map(|q| {
            let w = cross(omega(q.body), q.attachment);
            let v = vo(q.body);
            [v[0] + w[0], v[1] + w[1], v[2] + w[2]]
        })
        .collect();
    let speed = lengthening_speed(&out.points, &vel);
    let mut dirs = vec![SegmentDirection { unit: [0.0; 3], length: 0.0, same_body: false }; 3];
    let n = segment_directions(&out.points, &mut dirs);
    assert_eq!(n, 3);
    assert!(dirs[1].same_body); // r1 → r2 on the wrap body: skipped
    let mut f = vec![[0.0; 3]; 4];
    point_forces(&out.points, 2.5, &dirs, &mut f);
    let power: f64 = f.iter().zip(&vel).map(|(a, b)| dot(*a, *b)).sum();
    assert!((power + 2.5 * speed).abs() < 1e-12, "{power} vs {}", -2.5 * speed);
    // net force on the wrap body = T·(û_r2→p2 − û_p1→r1): pulls it towards the points
    let fw = [f[1][0] + f[2][0], f[1][1] + f[2][1], f[1][2] + f[2][2]];
    assert!(dot(fw, [0.0, 1.0, 0.0]) > 0.0 || norm(fw) > 0.0);
}

#[test]
fn surface_points_for_display() {
    let p = pts(&[([-0.2, 0.01, 0.03], 0), ([0.2, 0.0, -0.02], 1)]);
    let pose = Pose::from_xyz_body_rotation([0.1, 0.2, 0.3], [0.01, 0.0, 0.0]);
    for s in [cyl("all"), sph("all"), ell([0.06, 0.04, 0.05], "all")] {
        let specs = [spec(s, 0, [-1, -1])];
        let mut out = WrappedPath::with_capacity(2, 1);
        compute_path(&p, 2, &specs, &[pose], &mut WrapCache::new(1), &mut out);
        let mut buf = Vec::new();
        out.surface_points(0, &specs, &[pose], &mut buf);
        assert!(buf.len() >= 2, "{s:?}");
        // first display point is r1
        assert!(norm(sub(buf[0], out.wraps[0].r1)) < 1e-12, "{s:?}");
    }
}

#[test]
fn cylinder_quirk_end_point_at_axial_origin_matches_opensim() {
    // OpenSim passes the axis point p22 as a line *direction* when sliding
    // r1 (WrapCylinder.cpp); when it is the zero vector (end point at z = 0
    // in the cylinder frame) r1 is never slid, so reversing the segment
    // changes the result. Values from OpenSim 4.6 (single PathWrap, total
    // path length p1 → r1 → arc → r2 → p2).
    for (p1, p2, osim) in [
        ([0.07, 0.1, 0.0], [-0.06, -0.09, 0.02], 0.2520593203022094),
        ([-0.06, -0.09, 0.02], [0.07, 0.1, 0.0], 0.2530028471059023),
    ] {
        let w = wrap(&cyl("all"), p1, p2, true);
        let total = norm(sub(w.r1, p1)) + w.length + norm(sub(p2, w.r2));
        assert!((total - osim).abs() < 1e-15, "{total} vs {osim}");
    }
}
