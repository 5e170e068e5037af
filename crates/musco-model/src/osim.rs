//! Import of OpenSim `.osim` files (OpenSimDocument version 40000 and later,
//! as OpenSim 4.x writes them).
//!
//! Every element is either understood, skipped knowingly because it has no
//! effect on dynamics (geometry, markers, appearance, credits), or rejected
//! with an error naming its type, name, line and the set it is in.

use crate::error::ModelError;
use crate::function::{Function, SimmSpline};
use crate::math::{Mat33, Transform, Vec3};
use crate::model::*;
use crate::params;
use roxmltree::{Document, Node};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Elements that never affect dynamics, skipped wherever they appear.
const COSMETIC: &[&str] = &[
    "FrameGeometry",
    "attached_geometry",
    "Appearance",
    "display_preference",
    "default_color",
    "groups",
    "credits",
    "publications",
    "visible",
    "Geometry",
];

pub(crate) struct Ctx<'a> {
    pub file: PathBuf,
    /// byte offset of the start of each line (line numbers in O(log n))
    pub line_starts: Vec<usize>,
    /// the model's `<defaults>` objects by component type: OpenSim registers
    /// them before it reads the model (`Object::updateDefaultObjectsFromXMLNode`),
    /// so a component of that type starts from them and its own properties
    /// override; a property neither sets takes OpenSim's built-in default
    pub defaults: HashMap<String, roxmltree::NodeId>,
    _doc: std::marker::PhantomData<&'a ()>,
}

impl<'a> Ctx<'a> {
    pub fn new(file: PathBuf, _doc: &'a Document<'a>, text: &str) -> Ctx<'a> {
        let mut line_starts = vec![0];
        line_starts.extend(text.bytes().enumerate().filter(|(_, b)| *b == b'\n').map(|(i, _)| i + 1));
        let mut defaults = HashMap::new();
        if let Some(d) = elements(_doc.root_element()).next().and_then(|model| child(model, "defaults")) {
            for o in elements(d) {
                defaults.entry(o.tag_name().name().to_string()).or_insert(o.id());
            }
        }
        Ctx { file, line_starts, defaults, _doc: std::marker::PhantomData }
    }
    pub fn line(&self, n: Node) -> u32 {
        let pos = n.range().start;
        (self.line_starts.partition_point(|&s| s <= pos)) as u32
    }
    pub fn invalid(&self, n: Node, ctype: &str, name: &str, field: &str, msg: impl Into<String>) -> ModelError {
        ModelError::Invalid {
            file: self.file.clone(),
            line: self.line(n),
            component_type: ctype.to_string(),
            name: name.to_string(),
            field: field.to_string(),
            message: msg.into(),
        }
    }
    pub fn unsupported(&self, n: Node, location: &str) -> ModelError {
        ModelError::Unsupported {
            file: self.file.clone(),
            line: self.line(n),
            component_type: n.tag_name().name().to_string(),
            name: n.attribute("name").unwrap_or("").to_string(),
            location: location.to_string(),
        }
    }
}

pub(crate) fn elements<'a, 'i>(n: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    n.children().filter(|c| c.is_element())
}

fn child<'a, 'i>(n: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
    elements(n).find(|c| c.tag_name().name() == tag)
}

fn text<'a>(n: Node<'a, '_>) -> &'a str {
    n.text().unwrap_or("").trim()
}

fn name_of(n: Node) -> String {
    n.attribute("name").unwrap_or("").to_string()
}

/// Typed reading of one component's properties, with errors naming it.
pub(crate) struct Props<'c, 'a, 'i> {
    pub ctx: &'c Ctx<'a>,
    pub node: Node<'a, 'i>,
    pub ctype: String,
    pub name: String,
}

impl<'c, 'a, 'i> Props<'c, 'a, 'i> {
    pub fn new(ctx: &'c Ctx<'a>, node: Node<'a, 'i>) -> Self {
        Props { ctx, node, ctype: node.tag_name().name().to_string(), name: name_of(node) }
    }
    pub fn err(&self, n: Node, field: &str, msg: impl Into<String>) -> ModelError {
        self.ctx.invalid(n, &self.ctype, &self.name, field, msg)
    }
    /// The component's property element, else that of the model's default
    /// object of its type (see [`Ctx::defaults`]).
    pub fn get(&self, field: &str) -> Option<Node<'a, 'i>> {
        child(self.node, field).or_else(|| child(self.default_object()?, field))
    }
    /// The model's default object of this component's type (see [`Ctx::defaults`]).
    pub fn default_object(&self) -> Option<Node<'a, 'i>> {
        self.node.document().get_node(*self.ctx.defaults.get(&self.ctype)?)
    }
    pub fn f64_or(&self, field: &str, default: f64) -> Result<f64, ModelError> {
        match self.get(field) {
            None => Ok(default),
            Some(n) if text(n).is_empty() => Ok(default),
            Some(n) => parse_f64(text(n)).ok_or_else(|| self.err(n, field, format!("expected a number, found '{}'", text(n)))),
        }
    }
    pub fn f64_req(&self, field: &str) -> Result<f64, ModelError> {
        match self.get(field) {
            None => Err(self.err(self.node, field, "missing required property")),
            Some(_) => self.f64_or(field, f64::NAN),
        }
    }
    pub fn bool_or(&self, field: &str, default: bool) -> Result<bool, ModelError> {
        match self.get(field) {
            None => Ok(default),
            Some(n) => match text(n) {
                "" => Ok(default),
                "true" | "1" => Ok(true),
                "false" | "0" => Ok(false),
                t => Err(self.err(n, field, format!("expected true or false, found '{t}'"))),
            },
        }
    }
    pub fn vec_or(&self, field: &str, len: usize, default: &[f64]) -> Result<Vec<f64>, ModelError> {
        match self.get(field) {
            None => Ok(default.to_vec()),
            Some(n) => {
                let v = parse_list(text(n)).ok_or_else(|| self.err(n, field, format!("expected numbers, found '{}'", text(n))))?;
                if len != 0 && v.len() != len {
                    return Err(self.err(n, field, format!("expected {len} numbers, found {}", v.len())));
                }
                Ok(v)
            }
        }
    }
    pub fn vec3_or(&self, field: &str, default: Vec3) -> Result<Vec3, ModelError> {
        let v = self.vec_or(field, 3, &default.0)?;
        Ok(Vec3::new(v[0], v[1], v[2]))
    }
    pub fn str_or(&self, field: &str, default: &str) -> String {
        self.get(field).map(|n| text(n).to_string()).unwrap_or_else(|| default.to_string())
    }
    /// Fails on any child element not in `known` (and not cosmetic), of the
    /// component or of the model's default object of its type.
    pub fn only(&self, known: &[&str]) -> Result<(), ModelError> {
        let default = self.default_object();
        for (c, from_default) in elements(self.node).map(|c| (c, false)).chain(default.into_iter().flat_map(elements).map(|c| (c, true))) {
            let t = c.tag_name().name();
            if !known.contains(&t) && !COSMETIC.contains(&t) {
                let whose = if from_default { format!("the model's default {}", self.ctype) } else { self.ctype.clone() };
                return Err(self.err(c, t, format!("unknown property '{t}' for {whose}")));
            }
        }
        Ok(())
    }
}

fn parse_f64(s: &str) -> Option<f64> {
    match s.trim() {
        "inf" | "Inf" | "infinity" | "Infinity" => Some(f64::INFINITY),
        "-inf" | "-Inf" | "-infinity" | "-Infinity" => Some(f64::NEG_INFINITY),
        "nan" | "NaN" => Some(f64::NAN),
        t => t.parse().ok(),
    }
}

fn parse_list(s: &str) -> Option<Vec<f64>> {
    s.split_whitespace().map(parse_f64).collect()
}

/// Objects in a Set (`<XSet><objects>…</objects></XSet>`).
fn set_objects<'a, 'i>(ctx: &Ctx, set: Node<'a, 'i>) -> Result<Vec<Node<'a, 'i>>, ModelError> {
    let mut out = Vec::new();
    for c in elements(set) {
        match c.tag_name().name() {
            "objects" => out.extend(elements(c)),
            "groups" => {}
            t => {
                return Err(ctx.invalid(c, set.tag_name().name(), &name_of(set), t, "unexpected element in set"));
            }
        }
    }
    Ok(out)
}

/// Joins an OpenSim component path, resolving `..` segments.
fn resolve_path(base: &str, rel: &str) -> String {
    let mut parts: Vec<&str> = if rel.starts_with('/') { Vec::new() } else { base.split('/').filter(|s| !s.is_empty()).collect() };
    for seg in rel.split('/') {
        match seg {
            "" | "." => {}
            ".." => {
                parts.pop();
            }
            s => parts.push(s),
        }
    }
    format!("/{}", parts.join("/"))
}

/// A frame: the body it is fixed to and its transform in that body.
#[derive(Clone, Copy)]
struct FrameRef {
    body: usize,
    x_bf: Transform,
}

struct OffsetFrame {
    parent_path: String,
    x: Transform,
}

struct Builder<'c, 'a> {
    ctx: &'c Ctx<'a>,
    bodies: Vec<Body>,
    frames: HashMap<String, FrameRef>,
    offsets: HashMap<String, OffsetFrame>,
    wrap_objects: Vec<WrapObject>,
    coord_paths: HashMap<String, usize>,
}

impl<'c, 'a> Builder<'c, 'a> {
    fn frame(&self, path: &str, depth: usize) -> Option<FrameRef> {
        if let Some(f) = self.frames.get(path) {
            return Some(*f);
        }
        if depth > 32 {
            return None;
        }
        let off = self.offsets.get(path)?;
        let parent = self.frame(&off.parent_path, depth + 1)?;
        Some(FrameRef { body: parent.body, x_bf: parent.x_bf.compose(&off.x) })
    }

    fn coordinate(&self, socket: &str) -> Option<usize> {
        if let Some(i) = self.coord_paths.get(socket) {
            return Some(*i);
        }
        // Old files name coordinates without a path.
        let short = socket.rsplit('/').next().unwrap_or(socket);
        let matches: Vec<usize> = self.coord_paths.iter().filter(|(p, _)| p.rsplit('/').next() == Some(short)).map(|(_, &i)| i).collect();
        if matches.len() == 1 {
            Some(matches[0])
        } else {
            None
        }
    }
}

/// Reads a model from an `.osim` file.
pub fn from_osim_file(path: &Path) -> Result<Model, ModelError> {
    let text = std::fs::read_to_string(path).map_err(|e| ModelError::Io { file: path.to_path_buf(), source: e })?;
    from_osim_str(&text, path)
}

/// OpenSim writes nested class names as tags (`<HuntCrossleyForce::ContactParameters>`),
/// which XML parsers read as a broken namespace prefix. Replaces `::` inside
/// tag names by `__` (same length, so line numbers are unchanged).
fn sanitize_tag_names(text: &str) -> std::borrow::Cow<'_, str> {
    if !text.contains("::") {
        return std::borrow::Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len());
    let bytes = text.as_bytes();
    let mut i = 0;
    let mut in_name = false;
    while i < bytes.len() {
        let b = bytes[i];
        if b == b'<' {
            in_name = true;
        } else if in_name && (b == b' ' || b == b'>' || b == b'/' && i > 0 && bytes[i - 1] != b'<' || b == b'\t' || b == b'\n' || b == b'\r') {
            in_name = false;
        }
        if in_name && b == b':' && bytes.get(i + 1) == Some(&b':') {
            out.push_str("__");
            i += 2;
            continue;
        }
        let ch_len = text[i..].chars().next().map(|c| c.len_utf8()).unwrap_or(1);
        out.push_str(&text[i..i + ch_len]);
        i += ch_len;
    }
    std::borrow::Cow::Owned(out)
}

/// Reads a model from the text of an `.osim` file; `path` names it in errors.
pub fn from_osim_str(text: &str, path: &Path) -> Result<Model, ModelError> {
    let file = path.to_path_buf();
    let text = &sanitize_tag_names(text);
    let doc = Document::parse(text).map_err(|e| ModelError::Xml { file: file.clone(), line: e.pos().row, message: e.to_string() })?;
    let ctx = Ctx::new(file, &doc, text);
    let root = doc.root_element();
    if root.tag_name().name() != "OpenSimDocument" {
        return Err(ctx.invalid(root, "document", "", "root", format!("expected <OpenSimDocument>, found <{}>", root.tag_name().name())));
    }
    let version: i64 = root.attribute("Version").and_then(|v| v.trim().parse().ok()).unwrap_or(0);
    if version < 40000 {
        return Err(ctx.invalid(
            root,
            "OpenSimDocument",
            "",
            "Version",
            format!("version {version} is older than 40000; open and save it with OpenSim 4 first"),
        ));
    }
    let model_node = child(root, "Model").ok_or_else(|| ctx.invalid(root, "OpenSimDocument", "", "Model", "no <Model> element"))?;
    build_model(&ctx, model_node)
}

fn build_model(ctx: &Ctx, mn: Node) -> Result<Model, ModelError> {
    let mp = Props::new(ctx, mn);
    mp.only(&[
        "Ground",
        "gravity",
        "length_units",
        "force_units",
        "BodySet",
        "JointSet",
        "ControllerSet",
        "ConstraintSet",
        "ForceSet",
        "MarkerSet",
        "ContactGeometrySet",
        "ProbeSet",
        "ComponentSet",
        "components",
        "defaults",
        "assembly_accuracy",
        "validationLog",
    ])?;
    let lu = mp.str_or("length_units", "meters");
    if lu != "meters" && lu != "m" {
        return Err(mp.err(mp.get("length_units").unwrap_or(mn), "length_units", format!("only meters are supported, found '{lu}'")));
    }
    let fu = mp.str_or("force_units", "N");
    if fu != "N" && fu != "Newtons" {
        return Err(mp.err(mp.get("force_units").unwrap_or(mn), "force_units", format!("only N is supported, found '{fu}'")));
    }
    let gravity = mp.vec3_or("gravity", Vec3::new(0.0, -9.80665, 0.0))?;

    let mut b = Builder {
        ctx,
        bodies: vec![Body { name: "ground".into(), mass: 0.0, com: Vec3::ZERO, inertia: Mat33::ZERO }],
        frames: HashMap::new(),
        offsets: HashMap::new(),
        wrap_objects: Vec::new(),
        coord_paths: HashMap::new(),
    };
    b.frames.insert("/ground".into(), FrameRef { body: 0, x_bf: Transform::IDENTITY });

    // Sets that must be empty because musco does not simulate their contents yet.
    for set in ["ControllerSet", "ProbeSet", "ComponentSet"] {
        if let Some(s) = mp.get(set) {
            if let Some(o) = set_objects(ctx, s)?.first() {
                return Err(ctx.unsupported(*o, set));
            }
        }
    }
    if let Some(c) = mp.get("components") {
        if let Some(o) = elements(c).next() {
            return Err(ctx.unsupported(o, "components"));
        }
    }
    if let Some(g) = mp.get("Ground") {
        let gp = Props::new(ctx, g);
        gp.only(&["WrapObjectSet", "components"])?;
        if let Some(c) = gp.get("components") {
            for f in elements(c) {
                parse_offset_frame(&mut b, f, "/ground")?;
            }
        }
        if let Some(w) = gp.get("WrapObjectSet") {
            parse_wrap_objects(&mut b, w, 0)?;
        }
    }
    if let Some(bs) = mp.get("BodySet") {
        for bn in set_objects(ctx, bs)? {
            parse_body(&mut b, bn)?;
        }
    }
    let (joints, mut coordinates) = match mp.get("JointSet") {
        Some(js) => parse_joints(&mut b, js)?,
        None => (Vec::new(), Vec::new()),
    };
    let (joints, body_joint, new_index) = order_tree(ctx, mn, &b.bodies, joints)?;
    for c in coordinates.iter_mut() {
        c.joint = new_index[c.joint];
    }

    let mut couplers = Vec::new();
    let mut point_on_line = Vec::new();
    if let Some(cs) = mp.get("ConstraintSet") {
        for cn in set_objects(ctx, cs)? {
            if cn.tag_name().name() == "PointOnLineConstraint" {
                if let Some(c) = parse_point_on_line(&b, cn)? {
                    point_on_line.push(c);
                }
            } else if let Some(c) = parse_constraint(&b, &coordinates, cn)? {
                couplers.push(c);
            }
        }
    }

    let mut contact_geometry = Vec::new();
    if let Some(cg) = mp.get("ContactGeometrySet") {
        for g in set_objects(ctx, cg)? {
            contact_geometry.push(parse_contact_geometry(&b, g)?);
        }
    }
    let mut contact_forces = Vec::new();
    let mut muscles = Vec::new();
    let mut coordinate_actuators = Vec::new();
    let mut actuators = Vec::new();
    if let Some(fs) = mp.get("ForceSet") {
        for f in set_objects(ctx, fs)? {
            match f.tag_name().name() {
                "HuntCrossleyForce" | "SmoothSphereHalfSpaceForce" => {
                    let c = if f.tag_name().name() == "HuntCrossleyForce" {
                        parse_hunt_crossley(ctx, &contact_geometry, f)?
                    } else {
                        parse_smooth_contact(ctx, &contact_geometry, f)?
                    };
                    // A disabled force element is read (and validated) but not applied.
                    let fp = Props::new(ctx, f);
                    if fp.bool_or("appliesForce", true)? && !fp.bool_or("isDisabled", false)? {
                        contact_forces.push(c);
                    }
                }
                "Thelen2003Muscle" | "Millard2012EquilibriumMuscle" => {
                    let m = parse_muscle(&b, &coordinates, f)?;
                    actuators.push(Actuator::Muscle(muscles.len()));
                    muscles.push(m);
                }
                "CoordinateActuator" => {
                    let a = parse_coordinate_actuator(&b, f)?;
                    actuators.push(Actuator::Coordinate(coordinate_actuators.len()));
                    coordinate_actuators.push(a);
                }
                _ => return Err(ctx.unsupported(f, "ForceSet")),
            }
        }
    }

    let model = Model {
        name: mn.attribute("name").unwrap_or("model").to_string(),
        file: ctx.file.clone(),
        gravity,
        bodies: b.bodies,
        joints,
        body_joint,
        coordinates,
        couplers,
        point_on_line,
        wrap_objects: b.wrap_objects,
        muscles,
        coordinate_actuators,
        actuators,
        contact_geometry,
        contact_forces,
    };
    Ok(model)
}

fn parse_body(b: &mut Builder, bn: Node) -> Result<(), ModelError> {
    let ctx = b.ctx;
    if bn.tag_name().name() != "Body" {
        return Err(ctx.unsupported(bn, "BodySet"));
    }
    let p = Props::new(ctx, bn);
    p.only(&["mass", "mass_center", "inertia", "WrapObjectSet", "components"])?;
    let mass = p.f64_req("mass")?;
    if !(mass >= 0.0) || !mass.is_finite() {
        return Err(p.err(p.get("mass").unwrap_or(bn), "mass", format!("must be finite and non-negative, found {mass}")));
    }
    let com = p.vec3_or("mass_center", Vec3::ZERO)?;
    let i6 = p.vec_or("inertia", 6, &[0.0; 6])?;
    let inertia = Mat33::from_inertia6([i6[0], i6[1], i6[2], i6[3], i6[4], i6[5]]);
    if !com.is_finite() || !inertia.is_finite() {
        return Err(p.err(bn, "inertia", "mass_center and inertia must be finite"));
    }
    let idx = b.bodies.len();
    if b.bodies.iter().any(|x| x.name == p.name) {
        return Err(p.err(bn, "name", "duplicate body name"));
    }
    b.bodies.push(Body { name: p.name.clone(), mass, com, inertia });
    let path = format!("/bodyset/{}", p.name);
    b.frames.insert(path.clone(), FrameRef { body: idx, x_bf: Transform::IDENTITY });
    if let Some(c) = p.get("components") {
        for f in elements(c) {
            parse_offset_frame(b, f, &path)?;
        }
    }
    if let Some(w) = p.get("WrapObjectSet") {
        parse_wrap_objects(b, w, idx)?;
    }
    Ok(())
}

fn parse_offset_frame(b: &mut Builder, f: Node, owner: &str) -> Result<(), ModelError> {
    let ctx = b.ctx;
    if f.tag_name().name() != "PhysicalOffsetFrame" {
        return Err(ctx.unsupported(f, owner));
    }
    let p = Props::new(ctx, f);
    p.only(&["socket_parent", "translation", "orientation"])?;
    let path = format!("{}/{}", owner, p.name);
    let parent = p.get("socket_parent").map(|n| text(n).to_string()).ok_or_else(|| p.err(f, "socket_parent", "missing"))?;
    let parent_path = resolve_path(&path, &parent);
    let t = p.vec3_or("translation", Vec3::ZERO)?;
    let o = p.vec3_or("orientation", Vec3::ZERO)?;
    b.offsets.insert(path, OffsetFrame { parent_path, x: Transform::new(Mat33::from_body_fixed_xyz(o), t) });
    Ok(())
}

fn parse_wrap_objects(b: &mut Builder, set: Node, body: usize) -> Result<(), ModelError> {
    let ctx = b.ctx;
    for w in set_objects(ctx, set)? {
        let p = Props::new(ctx, w);
        let common = ["active", "xyz_body_rotation", "translation", "quadrant", "socket_frame"];
        let geometry = match w.tag_name().name() {
            "WrapCylinder" => {
                p.only(&[&common[..], &["radius", "length"]].concat())?;
                WrapGeometry::Cylinder { radius: p.f64_req("radius")?, length: p.f64_or("length", 1.0)? }
            }
            "WrapEllipsoid" => {
                p.only(&[&common[..], &["dimensions"]].concat())?;
                WrapGeometry::Ellipsoid { dimensions: p.vec3_or("dimensions", Vec3::new(-1.0, -1.0, -1.0))? }
            }
            "WrapSphere" => {
                p.only(&[&common[..], &["radius"]].concat())?;
                WrapGeometry::Sphere { radius: p.f64_req("radius")? }
            }
            _ => return Err(ctx.unsupported(w, &format!("WrapObjectSet of body '{}'", b.bodies[body].name))),
        };
        let bad = match &geometry {
            WrapGeometry::Cylinder { radius, length } => !(*radius > 0.0) || !(*length > 0.0),
            WrapGeometry::Ellipsoid { dimensions } => dimensions.0.iter().any(|d| !(*d > 0.0)),
            WrapGeometry::Sphere { radius } => !(*radius > 0.0),
        };
        if bad {
            return Err(p.err(w, "dimensions", "wrap object sizes must be positive"));
        }
        let rot = p.vec3_or("xyz_body_rotation", Vec3::ZERO)?;
        let tr = p.vec3_or("translation", Vec3::ZERO)?;
        let quadrant = p.str_or("quadrant", "all");
        let q = quadrant.trim();
        let valid = ["all", "x", "+x", "-x", "y", "+y", "-y", "z", "+z", "-z"];
        if !valid.contains(&q) {
            return Err(p.err(p.get("quadrant").unwrap_or(w), "quadrant", format!("'{q}' is not one of {valid:?}")));
        }
        b.wrap_objects.push(WrapObject {
            name: p.name.clone(),
            body,
            x_bw: Transform::new(Mat33::from_body_fixed_xyz(rot), tr),
            geometry,
            quadrant: q.to_string(),
            active: p.bool_or("active", true)?,
        });
    }
    Ok(())
}

struct RawCoord {
    name: String,
    node_line: u32,
    default_value: f64,
    default_speed: f64,
    range: [f64; 2],
    clamped: bool,
    locked: bool,
    prescribed: Option<Function>,
}

fn parse_coordinate(ctx: &Ctx, c: Node) -> Result<RawCoord, ModelError> {
    if c.tag_name().name() != "Coordinate" {
        return Err(ctx.unsupported(c, "coordinates"));
    }
    let p = Props::new(ctx, c);
    p.only(&[
        "default_value",
        "default_speed_value",
        "range",
        "clamped",
        "locked",
        "prescribed_function",
        "prescribed",
        "is_free_to_satisfy_constraints",
        "motion_type",
    ])?;
    let range = p.vec_or("range", 2, &[-std::f64::consts::PI, std::f64::consts::PI])?;
    if !(range[0] <= range[1]) {
        return Err(p.err(p.get("range").unwrap_or(c), "range", format!("min {} exceeds max {}", range[0], range[1])));
    }
    let prescribed_fn = match p.get("prescribed_function") {
        Some(pf) => match elements(pf).next() {
            Some(f) => Some(parse_function(ctx, f, &p.ctype, &p.name)?),
            None => None,
        },
        None => None,
    };
    let prescribed_flag = p.bool_or("prescribed", false)?;
    let prescribed = if prescribed_flag {
        Some(prescribed_fn.ok_or_else(|| p.err(c, "prescribed_function", "coordinate is prescribed but has no prescribed_function"))?)
    } else {
        None
    };
    Ok(RawCoord {
        name: p.name.clone(),
        node_line: ctx.line(c),
        default_value: p.f64_or("default_value", 0.0)?,
        default_speed: p.f64_or("default_speed_value", 0.0)?,
        range: [range[0], range[1]],
        clamped: p.bool_or("clamped", false)?,
        locked: p.bool_or("locked", false)?,
        prescribed,
    })
}

/// Parses a Function element (Constant, LinearFunction, SimmSpline, ...).
pub(crate) fn parse_function(ctx: &Ctx, f: Node, owner_type: &str, owner: &str) -> Result<Function, ModelError> {
    let p = Props::new(ctx, f);
    let bad = |field: &str, msg: String| ctx.invalid(f, owner_type, owner, &format!("{}.{}", p.ctype, field), msg);
    match f.tag_name().name() {
        "Constant" => {
            p.only(&["value"])?;
            Ok(Function::Constant(p.f64_or("value", 0.0)?))
        }
        "LinearFunction" => {
            p.only(&["coefficients"])?;
            let c = p.vec_or("coefficients", 2, &[1.0, 0.0])?;
            Ok(Function::Linear { slope: c[0], intercept: c[1] })
        }
        "PolynomialFunction" => {
            p.only(&["coefficients"])?;
            let c = p.vec_or("coefficients", 0, &[1.0, 0.0])?;
            if c.is_empty() {
                return Err(bad("coefficients", "needs at least one coefficient".into()));
            }
            Ok(Function::Polynomial(c))
        }
        "SimmSpline" => {
            p.only(&["x", "y"])?;
            let x = p.vec_or("x", 0, &[])?;
            let y = p.vec_or("y", 0, &[])?;
            SimmSpline::new(x, y).map(Function::SimmSpline).map_err(|m| bad("x", m))
        }
        "MultiplierFunction" => {
            p.only(&["function", "scale"])?;
            let scale = p.f64_or("scale", 1.0)?;
            let inner = p.get("function").ok_or_else(|| bad("function", "missing".into()))?;
            let g = match elements(inner).next() {
                Some(g) => g,
                None => return Err(bad("function", "empty".into())),
            };
            let function = Box::new(parse_function(ctx, g, owner_type, owner)?);
            Ok(Function::Multiplier { scale, function })
        }
        _ => Err(ctx.unsupported(f, &format!("{owner_type} '{owner}'"))),
    }
}

/// The Function element inside a property that holds one (either wrapped in
/// `<field>` or named `field`).
fn function_property(ctx: &Ctx, n: Node, field: &str, owner_type: &str, owner: &str) -> Result<Option<Function>, ModelError> {
    for c in elements(n) {
        let t = c.tag_name().name();
        if t == field {
            return match elements(c).next() {
                Some(f) => parse_function(ctx, f, owner_type, owner).map(Some),
                None => Ok(None),
            };
        }
        if c.attribute("name") == Some(field) && t.chars().next().is_some_and(|ch| ch.is_uppercase()) {
            return parse_function(ctx, c, owner_type, owner).map(Some);
        }
    }
    Ok(None)
}

type JointsOut = (Vec<Joint>, Vec<Coordinate>);

fn zero_axes(coord_axis: Option<(usize, Vec3)>) -> [TransformAxis; 6] {
    let ex = Vec3::new(1.0, 0.0, 0.0);
    let ey = Vec3::new(0.0, 1.0, 0.0);
    let ez = Vec3::new(0.0, 0.0, 1.0);
    let z = |a: Vec3| TransformAxis { axis: a, function: Function::Constant(0.0), coord: None };
    let mut axes = [z(ez), z(ex), z(ey), z(ex), z(ey), z(ez)];
    if let Some((slot, axis)) = coord_axis {
        axes[slot] = TransformAxis { axis, function: Function::Linear { slope: 1.0, intercept: 0.0 }, coord: Some(0) };
    }
    axes
}

fn parse_joints(b: &mut Builder, js: Node) -> Result<JointsOut, ModelError> {
    let ctx = b.ctx;
    let mut joints = Vec::new();
    let mut coords: Vec<Coordinate> = Vec::new();
    struct Pending {
        idx: usize,
        parent_socket: String,
        child_socket: String,
        node_line: u32,
    }
    let mut pending = Vec::new();
    let nodes = set_objects(ctx, js)?;
    // First pass: frames of every joint, so sockets can refer across joints.
    for jn in &nodes {
        let jpath = format!("/jointset/{}", name_of(*jn));
        if let Some(fr) = child(*jn, "frames") {
            for f in elements(fr) {
                parse_offset_frame(b, f, &jpath)?;
            }
        }
    }
    for jn in nodes {
        let kind = match jn.tag_name().name() {
            "WeldJoint" => JointKind::Weld,
            "PinJoint" => JointKind::Pin,
            "SliderJoint" => JointKind::Slider,
            "UniversalJoint" => JointKind::Universal,
            "CustomJoint" => JointKind::Custom,
            _ => return Err(ctx.unsupported(jn, "JointSet")),
        };
        let p = Props::new(ctx, jn);
        let mut known = vec!["socket_parent_frame", "socket_child_frame", "coordinates", "frames", "reverse"];
        if kind == JointKind::Custom {
            known.push("SpatialTransform");
        }
        p.only(&known)?;
        if p.bool_or("reverse", false)? {
            return Err(p.err(p.get("reverse").unwrap_or(jn), "reverse", "reversed joints are not supported"));
        }
        let jpath = format!("/jointset/{}", p.name);
        let mut raw = Vec::new();
        if let Some(cs) = p.get("coordinates") {
            for c in elements(cs) {
                raw.push(parse_coordinate(ctx, c)?);
            }
        }
        let (axes, order): ([TransformAxis; 6], Vec<usize>) = match kind {
            JointKind::Weld => {
                if !raw.is_empty() {
                    return Err(p.err(jn, "coordinates", "a WeldJoint has no coordinates"));
                }
                (zero_axes(None), vec![])
            }
            JointKind::Pin | JointKind::Slider => {
                if raw.len() != 1 {
                    return Err(p.err(jn, "coordinates", format!("expected 1 coordinate, found {}", raw.len())));
                }
                let a = if kind == JointKind::Pin { (0, Vec3::new(0.0, 0.0, 1.0)) } else { (3, Vec3::new(1.0, 0.0, 0.0)) };
                (zero_axes(Some(a)), vec![0])
            }
            JointKind::Universal => {
                if raw.len() != 2 {
                    return Err(p.err(jn, "coordinates", format!("expected 2 coordinates, found {}", raw.len())));
                }
                let mut axes = zero_axes(Some((0, Vec3::new(1.0, 0.0, 0.0))));
                axes[1] = TransformAxis { axis: Vec3::new(0.0, 1.0, 0.0), function: Function::Linear { slope: 1.0, intercept: 0.0 }, coord: Some(1) };
                axes[2].axis = Vec3::new(0.0, 0.0, 1.0);
                (axes, vec![0, 1])
            }
            JointKind::Custom => {
                let st = p.get("SpatialTransform").ok_or_else(|| p.err(jn, "SpatialTransform", "missing"))?;
                parse_spatial_transform(ctx, &p, st, &raw)?
            }
        };
        let joint_idx = joints.len();
        let mut jcoords = Vec::new();
        for &ri in &order {
            let rc = &raw[ri];
            let ci = coords.len();
            let mut mt = MotionType::Coupled;
            let mut defined = false;
            for (k, ax) in axes.iter().enumerate() {
                if ax.coord.map(|c| order[c]) == Some(ri) {
                    let pure = matches!(ax.function, Function::Linear { slope, .. } if slope == 1.0 || slope == -1.0);
                    if pure {
                        mt = if k < 3 { MotionType::Rotational } else { MotionType::Translational };
                        defined = true;
                    } else if !defined {
                        mt = MotionType::Coupled;
                    }
                }
            }
            if !(rc.default_value.is_finite() && rc.default_speed.is_finite()) {
                return Err(ctx.invalid(jn, "Coordinate", &rc.name, "default_value", "must be finite"));
            }
            let _ = rc.node_line;
            coords.push(Coordinate {
                name: rc.name.clone(),
                joint: joint_idx,
                motion_type: mt,
                default_value: rc.default_value,
                default_speed: rc.default_speed,
                range: rc.range,
                clamped: rc.clamped,
                locked: rc.locked,
                prescribed: rc.prescribed.clone(),
            });
            if b.coord_paths.insert(format!("{}/{}", jpath, rc.name), ci).is_some() {
                return Err(ctx.invalid(jn, "Coordinate", &rc.name, "name", "duplicate coordinate"));
            }
            jcoords.push(ci);
        }
        // Coordinate names must be unique across the model.
        for &ci in &jcoords {
            if coords.iter().filter(|c| c.name == coords[ci].name).count() > 1 {
                return Err(ctx.invalid(jn, "Coordinate", &coords[ci].name, "name", "duplicate coordinate name in model"));
            }
        }
        let ps = p.get("socket_parent_frame").map(|n| text(n).to_string()).ok_or_else(|| p.err(jn, "socket_parent_frame", "missing"))?;
        let cs = p.get("socket_child_frame").map(|n| text(n).to_string()).ok_or_else(|| p.err(jn, "socket_child_frame", "missing"))?;
        pending.push(Pending { idx: joint_idx, parent_socket: resolve_path(&jpath, &ps), child_socket: resolve_path(&jpath, &cs), node_line: ctx.line(jn) });
        joints.push(Joint {
            name: p.name.clone(),
            kind,
            parent: 0,
            child: 0,
            x_pf: Transform::IDENTITY,
            x_cm: Transform::IDENTITY,
            coords: jcoords,
            axes,
        });
    }
    for pj in pending {
        let jn_name = joints[pj.idx].name.clone();
        let err = |field: &str, path: &str| ModelError::Invalid {
            file: ctx.file.clone(),
            line: pj.node_line,
            component_type: "Joint".into(),
            name: jn_name.clone(),
            field: field.into(),
            message: format!("cannot find frame '{path}'"),
        };
        let pf = b.frame(&pj.parent_socket, 0).ok_or_else(|| err("socket_parent_frame", &pj.parent_socket))?;
        let cf = b.frame(&pj.child_socket, 0).ok_or_else(|| err("socket_child_frame", &pj.child_socket))?;
        let j = &mut joints[pj.idx];
        j.parent = pf.body;
        j.x_pf = pf.x_bf;
        j.child = cf.body;
        j.x_cm = cf.x_bf;
    }
    Ok((joints, coords))
}

/// Reads a CustomJoint's SpatialTransform; returns the six axes and the
/// joint's coordinates in order of first appearance in the transform
/// (OpenSim reorders the joint's coordinate list the same way).
fn parse_spatial_transform(ctx: &Ctx, jp: &Props, st: Node, raw: &[RawCoord]) -> Result<([TransformAxis; 6], Vec<usize>), ModelError> {
    let names = ["rotation1", "rotation2", "rotation3", "translation1", "translation2", "translation3"];
    let mut axes: Vec<TransformAxis> = Vec::with_capacity(6);
    let mut order: Vec<usize> = Vec::new();
    for (k, nm) in names.iter().enumerate() {
        let tn = elements(st)
            .find(|c| c.tag_name().name() == "TransformAxis" && c.attribute("name") == Some(*nm))
            .ok_or_else(|| jp.err(st, &format!("SpatialTransform.{nm}"), "missing TransformAxis"))?;
        let tp = Props::new(ctx, tn);
        for c in elements(tn) {
            let t = c.tag_name().name();
            let ok = matches!(t, "coordinates" | "axis" | "function") || c.attribute("name") == Some("function");
            if !ok {
                return Err(jp.err(c, &format!("{nm}.{t}"), "unknown property of TransformAxis"));
            }
        }
        let cnames: Vec<&str> = tp.get("coordinates").map(|n| text(n).split_whitespace().collect()).unwrap_or_default();
        if cnames.len() > 1 {
            return Err(jp.err(tn, &format!("{nm}.coordinates"), "functions of several coordinates are not supported"));
        }
        let axis = tp.vec3_or("axis", Vec3::ZERO)?;
        if !(axis.norm() > 0.0) || !axis.is_finite() {
            return Err(jp.err(tn, &format!("{nm}.axis"), "axis must be a finite nonzero vector"));
        }
        let coord = match cnames.first() {
            None => None,
            Some(cn) => {
                let ri = raw.iter().position(|r| r.name == *cn).ok_or_else(|| {
                    jp.err(tn, &format!("{nm}.coordinates"), format!("coordinate '{cn}' is not in the joint's coordinate list"))
                })?;
                let pos = match order.iter().position(|&o| o == ri) {
                    Some(p) => p,
                    None => {
                        order.push(ri);
                        order.len() - 1
                    }
                };
                Some(pos)
            }
        };
        let function = match function_property(ctx, tn, "function", &jp.ctype, &jp.name)? {
            Some(f) => f,
            None if coord.is_some() => Function::Linear { slope: 1.0, intercept: 0.0 },
            None => Function::Constant(0.0),
        };
        let _ = k;
        axes.push(TransformAxis { axis: axis.normalize(), function, coord });
    }
    if order.len() != raw.len() {
        let unused: Vec<&str> = raw.iter().enumerate().filter(|(i, _)| !order.contains(i)).map(|(_, r)| r.name.as_str()).collect();
        return Err(jp.err(st, "coordinates", format!("coordinates {unused:?} drive no TransformAxis")));
    }
    for s in [0, 3] {
        let (a, b2, c) = (axes[s].axis, axes[s + 1].axis, axes[s + 2].axis);
        if a.cross(b2).norm() < 1e-5 || a.cross(c).norm() < 1e-5 || b2.cross(c).norm() < 1e-5 {
            return Err(jp.err(st, if s == 0 { "rotation axes" } else { "translation axes" }, "collinear axes are not well defined"));
        }
    }
    let axes: [TransformAxis; 6] = axes.try_into().map_err(|_| jp.err(st, "SpatialTransform", "needs six axes"))?;
    Ok((axes, order))
}

/// Orders joints parent-before-child from ground; each body needs exactly one joint.
type Tree = (Vec<Joint>, Vec<Option<usize>>, Vec<usize>);

fn order_tree(ctx: &Ctx, mn: Node, bodies: &[Body], joints: Vec<Joint>) -> Result<Tree, ModelError> {
    let nb = bodies.len();
    let mut by_child: Vec<Option<usize>> = vec![None; nb];
    for (i, j) in joints.iter().enumerate() {
        if j.child == 0 {
            return Err(ctx.invalid(mn, "Joint", &j.name, "socket_child_frame", "child is ground: reversed joints are not supported"));
        }
        if let Some(prev) = by_child[j.child] {
            return Err(ctx.invalid(
                mn,
                "Joint",
                &j.name,
                "socket_child_frame",
                format!("body '{}' is already the child of joint '{}' (closed loops are not supported)", bodies[j.child].name, joints[prev].name),
            ));
        }
        by_child[j.child] = Some(i);
    }
    for (bi, b) in bodies.iter().enumerate().skip(1) {
        if by_child[bi].is_none() {
            return Err(ctx.invalid(mn, "Body", &b.name, "joint", "body has no joint connecting it to the model"));
        }
    }
    let mut placed = vec![false; nb];
    placed[0] = true;
    let mut order = Vec::new();
    while order.len() < joints.len() {
        let before = order.len();
        for (i, j) in joints.iter().enumerate() {
            if !placed[j.child] && placed[j.parent] {
                placed[j.child] = true;
                order.push(i);
            }
        }
        if order.len() == before {
            let j = joints.iter().find(|j| !placed[j.child]).expect("unplaced joint");
            return Err(ctx.invalid(mn, "Joint", &j.name, "socket_parent_frame", "joint is not connected to ground"));
        }
    }
    let mut new_index = vec![0; joints.len()];
    for (new, &old) in order.iter().enumerate() {
        new_index[old] = new;
    }
    let mut slots: Vec<Option<Joint>> = joints.into_iter().map(Some).collect();
    let ordered: Vec<Joint> = order.iter().map(|&i| slots[i].take().expect("joint placed once")).collect();
    let mut body_joint = vec![None; nb];
    for (i, j) in ordered.iter().enumerate() {
        body_joint[j.child] = Some(i);
    }
    Ok((ordered, body_joint, new_index))
}

fn parse_constraint(b: &Builder, coords: &[Coordinate], cn: Node) -> Result<Option<CoordinateCoupler>, ModelError> {
    let ctx = b.ctx;
    if cn.tag_name().name() != "CoordinateCouplerConstraint" {
        return Err(ctx.unsupported(cn, "ConstraintSet"));
    }
    let p = Props::new(ctx, cn);
    p.only(&["isEnforced", "isDisabled", "coupled_coordinates_function", "independent_coordinate_names", "dependent_coordinate_name", "scale_factor"])?;
    if !p.bool_or("isEnforced", true)? || p.bool_or("isDisabled", false)? {
        return Ok(None);
    }
    let find = |field: &str, name: &str| {
        coords.iter().position(|c| c.name == name).ok_or_else(|| p.err(p.get(field).unwrap_or(cn), field, format!("no coordinate named '{name}'")))
    };
    let ind = p.str_or("independent_coordinate_names", "");
    let ind: Vec<&str> = ind.split_whitespace().collect();
    if ind.len() != 1 {
        return Err(p.err(cn, "independent_coordinate_names", format!("exactly one independent coordinate is supported, found {}", ind.len())));
    }
    let independent = find("independent_coordinate_names", ind[0])?;
    let dependent = find("dependent_coordinate_name", p.str_or("dependent_coordinate_name", "").trim())?;
    let function = function_property(ctx, cn, "coupled_coordinates_function", &p.ctype, &p.name)?
        .ok_or_else(|| p.err(cn, "coupled_coordinates_function", "missing"))?;
    Ok(Some(CoordinateCoupler { name: p.name.clone(), independent, dependent, function, scale: p.f64_or("scale_factor", 1.0)? }))
}

fn parse_point_on_line(b: &Builder, cn: Node) -> Result<Option<PointOnLine>, ModelError> {
    let p = Props::new(b.ctx, cn);
    p.only(&["isEnforced", "isDisabled", "socket_line_body", "socket_follower_body", "line_direction_vec", "point_on_line", "point_on_follower"])?;
    if !p.bool_or("isEnforced", true)? || p.bool_or("isDisabled", false)? {
        return Ok(None);
    }
    let frame = |field: &str| {
        let n = p.get(field).ok_or_else(|| p.err(cn, field, "missing"))?;
        let s = text(n);
        if s.is_empty() {
            return Err(p.err(n, field, "empty frame path"));
        }
        b.frame(&resolve_path("/", s), 0).ok_or_else(|| p.err(n, field, format!("cannot find frame '{s}'")))
    };
    let lf = frame("socket_line_body")?;
    let ff = frame("socket_follower_body")?;
    if lf.body == ff.body {
        return Err(p.err(cn, "socket_follower_body", "the follower and the line are on the same body"));
    }
    let dir = p.vec3_or("line_direction_vec", Vec3::new(1.0, 0.0, 0.0))?;
    let n = dir.norm();
    if !(n > 1e-12) || !dir.is_finite() {
        return Err(p.err(p.get("line_direction_vec").unwrap_or(cn), "line_direction_vec", format!("must be a nonzero finite vector, found {} {} {}", dir.0[0], dir.0[1], dir.0[2])));
    }
    let pl = p.vec3_or("point_on_line", Vec3::ZERO)?;
    let pf = p.vec3_or("point_on_follower", Vec3::ZERO)?;
    for (field, v) in [("point_on_line", pl), ("point_on_follower", pf)] {
        if !v.is_finite() {
            return Err(p.err(p.get(field).unwrap_or(cn), field, "must be finite"));
        }
    }
    Ok(Some(PointOnLine {
        name: p.name.clone(),
        line_body: lf.body,
        line_direction: lf.x_bf.r.mul_vec(dir * (1.0 / n)),
        point_on_line: lf.x_bf.apply(pl),
        follower_body: ff.body,
        point_on_follower: ff.x_bf.apply(pf),
    }))
}

fn parse_contact_geometry(b: &Builder, g: Node) -> Result<ContactGeometry, ModelError> {
    let ctx = b.ctx;
    let p = Props::new(ctx, g);
    let shape = match g.tag_name().name() {
        "ContactSphere" => {
            p.only(&["socket_frame", "location", "orientation", "radius"])?;
            let radius = p.f64_req("radius")?;
            if !(radius > 0.0 && radius.is_finite()) {
                return Err(p.err(p.get("radius").unwrap_or(g), "radius", format!("must be positive, found {radius}")));
            }
            ContactShape::Sphere { radius }
        }
        "ContactHalfSpace" => {
            p.only(&["socket_frame", "location", "orientation"])?;
            ContactShape::HalfSpace
        }
        _ => return Err(ctx.unsupported(g, "ContactGeometrySet")),
    };
    let s = p.str_or("socket_frame", "");
    let path = resolve_path("/", s.trim());
    let fr = b.frame(&path, 0).ok_or_else(|| p.err(g, "socket_frame", format!("cannot find frame '{s}'")))?;
    let loc = p.vec3_or("location", Vec3::ZERO)?;
    let ori = p.vec3_or("orientation", Vec3::ZERO)?;
    let x_fg = Transform::new(Mat33::from_body_fixed_xyz(ori), loc);
    Ok(ContactGeometry { name: p.name.clone(), body: fr.body, x_bg: fr.x_bf.compose(&x_fg), shape })
}

fn find_geometry(geoms: &[ContactGeometry], name: &str) -> Option<usize> {
    let short = name.trim().trim_start_matches("./contactgeometryset/").trim_start_matches("/contactgeometryset/");
    geoms.iter().position(|g| g.name == short)
}

fn parse_hunt_crossley(ctx: &Ctx, geoms: &[ContactGeometry], f: Node) -> Result<ContactForceElement, ModelError> {
    use musco_contact::{HuntCrossleyMaterial, HuntCrossleySet, SetSurface, SurfaceShape};
    let p = Props::new(ctx, f);
    p.only(&["appliesForce", "isDisabled", "contact_parameters", "HuntCrossleyForce__ContactParametersSet", "transition_velocity"])?;
    let mut geometry = Vec::new();
    let mut surfaces = Vec::new();
    let sets: Vec<Node> = elements(f)
        .filter(|c| c.tag_name().name() == "HuntCrossleyForce__ContactParametersSet" || c.tag_name().name() == "contact_parameters")
        .flat_map(|c| {
            // `<contact_parameters>` may wrap the set.
            if c.tag_name().name() == "contact_parameters" {
                elements(c).collect::<Vec<_>>()
            } else {
                vec![c]
            }
        })
        .collect();
    for set in sets {
        for cp in set_objects(ctx, set)? {
            if cp.tag_name().name() != "HuntCrossleyForce__ContactParameters" {
                return Err(ctx.unsupported(cp, &format!("HuntCrossleyForce '{}'", p.name)));
            }
            let q = Props::new(ctx, cp);
            let field = |n: &str| format!("contact_parameters.{n}");
            for c in elements(cp) {
                let t = c.tag_name().name();
                if !["geometry", "stiffness", "dissipation", "static_friction", "dynamic_friction", "viscous_friction"].contains(&t) && !COSMETIC.contains(&t) {
                    return Err(p.err(c, &field(t), "unknown property of ContactParameters"));
                }
            }
            let material = HuntCrossleyMaterial {
                stiffness: q.f64_or("stiffness", 0.0)?,
                dissipation: q.f64_or("dissipation", 0.0)?,
                static_friction: q.f64_or("static_friction", 0.0)?,
                dynamic_friction: q.f64_or("dynamic_friction", 0.0)?,
                viscous_friction: q.f64_or("viscous_friction", 0.0)?,
            };
            for gname in q.str_or("geometry", "").split_whitespace() {
                let gi = find_geometry(geoms, gname).ok_or_else(|| p.err(cp, &field("geometry"), format!("no contact geometry named '{gname}'")))?;
                let shape = match geoms[gi].shape {
                    ContactShape::Sphere { radius } => SurfaceShape::Sphere { radius },
                    ContactShape::HalfSpace => SurfaceShape::HalfSpace,
                };
                geometry.push(gi);
                surfaces.push(SetSurface { shape, material });
            }
        }
    }
    let vt = p.f64_or("transition_velocity", 0.01)?;
    let set = HuntCrossleySet::new(&surfaces, vt).map_err(|m| {
        // "surfaces[i].field: ..." → name the geometry.
        let msg = match m.strip_prefix("surfaces[").and_then(|r| r.split_once(']')) {
            Some((i, rest)) => match i.parse::<usize>().ok().and_then(|i| geometry.get(i)) {
                Some(&g) => format!("geometry '{}'{rest}", geoms[g].name),
                None => m.clone(),
            },
            None => m.clone(),
        };
        p.err(f, "contact_parameters", msg)
    })?;
    Ok(ContactForceElement::HuntCrossley { name: p.name.clone(), geometry, set })
}

fn parse_smooth_contact(ctx: &Ctx, geoms: &[ContactGeometry], f: Node) -> Result<ContactForceElement, ModelError> {
    use musco_contact::SmoothContactParams;
    let p = Props::new(ctx, f);
    p.only(&[
        "appliesForce",
        "isDisabled",
        "socket_sphere",
        "socket_half_space",
        "stiffness",
        "dissipation",
        "static_friction",
        "dynamic_friction",
        "viscous_friction",
        "transition_velocity",
        "constant_contact_force",
        "hertz_smoothing",
        "hunt_crossley_smoothing",
    ])?;
    let geom = |field: &str, want_sphere: bool| -> Result<usize, ModelError> {
        let s = p.str_or(field, "");
        let gi = find_geometry(geoms, s.trim()).ok_or_else(|| p.err(p.get(field).unwrap_or(f), field, format!("no contact geometry '{s}'")))?;
        let is_sphere = matches!(geoms[gi].shape, ContactShape::Sphere { .. });
        if is_sphere != want_sphere {
            return Err(p.err(p.get(field).unwrap_or(f), field, format!("'{s}' is not a {}", if want_sphere { "ContactSphere" } else { "ContactHalfSpace" })));
        }
        Ok(gi)
    };
    let sphere = geom("socket_sphere", true)?;
    let half_space = geom("socket_half_space", false)?;
    let ContactShape::Sphere { radius } = geoms[sphere].shape else { unreachable!("checked above") };
    let d = SmoothContactParams::opensim_defaults(radius);
    let params = SmoothContactParams {
        radius,
        stiffness: p.f64_or("stiffness", d.stiffness)?,
        dissipation: p.f64_or("dissipation", d.dissipation)?,
        static_friction: p.f64_or("static_friction", d.static_friction)?,
        dynamic_friction: p.f64_or("dynamic_friction", d.dynamic_friction)?,
        viscous_friction: p.f64_or("viscous_friction", d.viscous_friction)?,
        transition_velocity: p.f64_or("transition_velocity", d.transition_velocity)?,
        constant_contact_force: p.f64_or("constant_contact_force", d.constant_contact_force)?,
        hertz_smoothing: p.f64_or("hertz_smoothing", d.hertz_smoothing)?,
        hunt_crossley_smoothing: p.f64_or("hunt_crossley_smoothing", d.hunt_crossley_smoothing)?,
    };
    let contact = params.prepare().map_err(|m| p.err(f, field_of_msg(&m), m.clone()))?;
    Ok(ContactForceElement::SmoothSphereHalfSpace { name: p.name.clone(), sphere, half_space, contact })
}

/// The field named at the start of a validation message ("field: ...").
pub(crate) fn field_of_msg(msg: &str) -> &str {
    msg.split(|c: char| c == ':' || c.is_whitespace()).next().unwrap_or("")
}

fn parse_coordinate_actuator(b: &Builder, f: Node) -> Result<CoordinateActuator, ModelError> {
    let ctx = b.ctx;
    let p = Props::new(ctx, f);
    p.only(&["appliesForce", "isDisabled", "min_control", "max_control", "optimal_force", "coordinate"])?;
    let cname = p.str_or("coordinate", "");
    let coord = b.coordinate(cname.trim()).ok_or_else(|| p.err(p.get("coordinate").unwrap_or(f), "coordinate", format!("no coordinate '{cname}'")))?;
    Ok(CoordinateActuator {
        name: p.name.clone(),
        coord,
        optimal_force: p.f64_or("optimal_force", 1.0)?,
        min_control: p.f64_or("min_control", f64::NEG_INFINITY)?,
        max_control: p.f64_or("max_control", f64::INFINITY)?,
        applies_force: p.bool_or("appliesForce", true)? && !p.bool_or("isDisabled", false)?,
    })
}

fn parse_muscle(b: &Builder, coords: &[Coordinate], f: Node) -> Result<Muscle, ModelError> {
    let ctx = b.ctx;
    let p = Props::new(ctx, f);
    let mut raw = Vec::new();
    let mut curves = Vec::new();
    let mut path = None;
    // The component's own properties, then those of the model's default
    // object of its type that it leaves out (see `Ctx::defaults`).
    let own: Vec<Node> = elements(f).collect();
    let inherited = p.default_object().into_iter().flat_map(elements);
    let inherited: Vec<Node> = inherited.filter(|d| d.tag_name().name() != "GeometryPath" && !own.iter().any(|c| c.tag_name() == d.tag_name())).collect();
    for c in own.into_iter().chain(inherited) {
        let t = c.tag_name().name();
        match t {
            "GeometryPath" => path = Some(parse_path(b, &p, c)?),
            "appliesForce" | "isDisabled" | "min_control" | "max_control" => {}
            _ if COSMETIC.contains(&t) => {}
            _ if t.ends_with("Curve") => {
                let props = elements(c).map(|e| RawProperty { name: e.tag_name().name().into(), value: text(e).into(), line: ctx.line(e) }).collect();
                curves.push(RawObject { type_name: t.into(), name: name_of(c), line: ctx.line(c), properties: props });
            }
            _ => {
                if elements(c).next().is_some() {
                    return Err(p.err(c, t, format!("unknown property '{t}' for {}", p.ctype)));
                }
                raw.push(RawProperty { name: t.into(), value: text(c).into(), line: ctx.line(c) });
            }
        }
    }
    let path = path.ok_or_else(|| p.err(f, "GeometryPath", "muscle has no GeometryPath"))?;
    if path.points.len() < 2 {
        return Err(p.err(f, "GeometryPath", format!("a path needs at least 2 points, found {}", path.points.len())));
    }
    let _ = coords;
    let model = params::muscle_model(ctx, &p, &raw, &curves)?;
    Ok(Muscle {
        name: p.name.clone(),
        applies_force: p.bool_or("appliesForce", true)? && !p.bool_or("isDisabled", false)?,
        min_control: p.f64_or("min_control", 0.0)?,
        max_control: p.f64_or("max_control", 1.0)?,
        path,
        model,
    })
}

fn parse_path(b: &Builder, mp: &Props, gp: Node) -> Result<GeometryPath, ModelError> {
    let ctx = b.ctx;
    let mut out = GeometryPath::default();
    for c in elements(gp) {
        match c.tag_name().name() {
            "PathPointSet" => {
                for pt in set_objects(ctx, c)? {
                    out.points.push(parse_path_point(b, mp, pt)?);
                }
            }
            "PathWrapSet" => {
                for w in set_objects(ctx, c)? {
                    if w.tag_name().name() != "PathWrap" {
                        return Err(ctx.unsupported(w, &format!("PathWrapSet of {} '{}'", mp.ctype, mp.name)));
                    }
                    let wp = Props::new(ctx, w);
                    wp.only(&["wrap_object", "method", "range"])?;
                    let wname = wp.str_or("wrap_object", "");
                    let wname = wname.trim();
                    let wrap_object = b
                        .wrap_objects
                        .iter()
                        .position(|o| o.name == wname)
                        .ok_or_else(|| mp.err(w, &format!("PathWrap '{}'.wrap_object", wp.name), format!("no wrap object named '{wname}'")))?;
                    let method = wp.str_or("method", "hybrid").trim().to_string();
                    if !["hybrid", "midpoint", "axial"].contains(&method.as_str()) {
                        return Err(mp.err(w, &format!("PathWrap '{}'.method", wp.name), format!("unknown method '{method}'")));
                    }
                    let r = wp.vec_or("range", 2, &[-1.0, -1.0])?;
                    out.wraps.push(PathWrap { name: wp.name.clone(), wrap_object, method, range: [r[0] as i32, r[1] as i32] });
                }
            }
            t if COSMETIC.contains(&t) => {}
            t => return Err(mp.err(c, &format!("GeometryPath.{t}"), "unknown property of GeometryPath")),
        }
    }
    Ok(out)
}

fn parse_path_point(b: &Builder, mp: &Props, pt: Node) -> Result<PathPoint, ModelError> {
    let ctx = b.ctx;
    let p = Props::new(ctx, pt);
    let frame_of = |p: &Props| -> Result<FrameRef, ModelError> {
        let s = p.str_or("socket_parent_frame", "");
        let path = resolve_path("/", s.trim());
        b.frame(&path, 0).ok_or_else(|| mp.err(pt, &format!("{} '{}'.socket_parent_frame", p.ctype, p.name), format!("cannot find frame '{s}'")))
    };
    let coord_of = |p: &Props, field: &str| -> Result<Option<usize>, ModelError> {
        match p.get(field) {
            None => Ok(None),
            Some(n) if text(n).is_empty() => Ok(None),
            Some(n) => b.coordinate(text(n)).map(Some).ok_or_else(|| mp.err(n, &format!("{} '{}'.{field}", p.ctype, p.name), format!("no coordinate '{}'", text(n)))),
        }
    };
    match pt.tag_name().name() {
        "PathPoint" => {
            p.only(&["socket_parent_frame", "location"])?;
            let fr = frame_of(&p)?;
            let location = p.vec3_or("location", Vec3::ZERO)?;
            Ok(PathPoint { name: p.name.clone(), body: fr.body, x_bf: fr.x_bf, location, location_in_body: fr.x_bf.apply(location), kind: PathPointKind::Fixed })
        }
        "ConditionalPathPoint" => {
            p.only(&["socket_parent_frame", "location", "socket_coordinate", "range"])?;
            let fr = frame_of(&p)?;
            let coord = coord_of(&p, "socket_coordinate")?
                .ok_or_else(|| mp.err(pt, &format!("ConditionalPathPoint '{}'.socket_coordinate", p.name), "missing coordinate"))?;
            let r = p.vec_or("range", 2, &[-0.1, 0.1])?;
            let location = p.vec3_or("location", Vec3::ZERO)?;
            Ok(PathPoint {
                name: p.name.clone(),
                body: fr.body,
                x_bf: fr.x_bf,
                location,
                location_in_body: fr.x_bf.apply(location),
                kind: PathPointKind::Conditional { coord, range: [r[0], r[1]] },
            })
        }
        "MovingPathPoint" => {
            p.only(&[
                "socket_parent_frame",
                "socket_x_coordinate",
                "socket_y_coordinate",
                "socket_z_coordinate",
                "x_location",
                "y_location",
                "z_location",
                "location",
            ])?;
            let fr = frame_of(&p)?;
            let comp = |axis: &str| -> Result<MovingComponent, ModelError> {
                let coord = coord_of(&p, &format!("socket_{axis}_coordinate"))?;
                let function = function_property(ctx, pt, &format!("{axis}_location"), "MovingPathPoint", &p.name)?.unwrap_or(Function::Constant(0.0));
                Ok(MovingComponent { function, coord })
            };
            let (x, y, z) = (comp("x")?, comp("y")?, comp("z")?);
            let cs: Vec<usize> = [x.coord, y.coord, z.coord].iter().flatten().copied().collect();
            if cs.windows(2).any(|w| w[0] != w[1]) {
                return Err(mp.err(pt, &format!("MovingPathPoint '{}'", p.name), "x, y and z must depend on the same coordinate (as OpenSim requires)"));
            }
            Ok(PathPoint {
                name: p.name.clone(),
                body: fr.body,
                x_bf: fr.x_bf,
                location: Vec3::ZERO,
                location_in_body: Vec3::ZERO,
                kind: PathPointKind::Moving { x, y, z },
            })
        }
        _ => Err(ctx.unsupported(pt, &format!("PathPointSet of {} '{}'", mp.ctype, mp.name))),
    }
}

#[cfg(test)]
mod tests {
    use super::resolve_path;
    #[test]
    fn paths_resolve() {
        assert_eq!(resolve_path("/jointset/j", "base_offset"), "/jointset/j/base_offset");
        assert_eq!(resolve_path("/jointset/j/f", "/bodyset/b"), "/bodyset/b");
        assert_eq!(resolve_path("/jointset/j/f", "../g"), "/jointset/j/g");
    }
}
