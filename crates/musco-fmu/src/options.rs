//! Build options of an FMU (which output groups it exposes) and the small
//! configuration file that carries them, with the model file's name, in
//! the FMU's `resources/` folder.
//!
//! `resources/musco_fmu.txt` holds `key = value` lines; `#` starts a
//! comment:
//!
//! ```text
//! model = arm26.osim
//! outputs = q,u,activation,fiber_length,fiber_velocity,tendon_force,mtu_length,com,contact
//! ```

use std::path::{Path, PathBuf};

/// Name of the configuration file in `resources/`.
pub const CONFIG_FILE: &str = "musco_fmu.txt";

/// A group of output variables.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum OutputGroup {
    /// `q.<coordinate>`
    Q,
    /// `u.<coordinate>`
    U,
    /// `activation.<muscle>`
    Activation,
    /// `fiber_length.<muscle>`
    FiberLength,
    /// `fiber_velocity.<muscle>`
    FiberVelocity,
    /// `tendon_force.<muscle>`
    TendonForce,
    /// `mtu_length.<muscle>`
    MtuLength,
    /// `com.pos.x|y|z`, `com.vel.x|y|z`
    Com,
    /// `grf.r|l.x|y|z`, `cop.r|l.x|y|z` (models with contact forces only)
    Contact,
}

impl OutputGroup {
    /// Every group, in table order.
    pub const ALL: [OutputGroup; 9] = [
        OutputGroup::Q,
        OutputGroup::U,
        OutputGroup::Activation,
        OutputGroup::FiberLength,
        OutputGroup::FiberVelocity,
        OutputGroup::TendonForce,
        OutputGroup::MtuLength,
        OutputGroup::Com,
        OutputGroup::Contact,
    ];

    /// The group's name (the prefix of its variables).
    pub fn name(self) -> &'static str {
        match self {
            OutputGroup::Q => "q",
            OutputGroup::U => "u",
            OutputGroup::Activation => "activation",
            OutputGroup::FiberLength => "fiber_length",
            OutputGroup::FiberVelocity => "fiber_velocity",
            OutputGroup::TendonForce => "tendon_force",
            OutputGroup::MtuLength => "mtu_length",
            OutputGroup::Com => "com",
            OutputGroup::Contact => "contact",
        }
    }

    pub fn from_name(s: &str) -> Option<OutputGroup> {
        OutputGroup::ALL.into_iter().find(|g| g.name() == s)
    }
}

/// Which output groups an FMU exposes (a set; kept in table order).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OutputOptions {
    groups: Vec<OutputGroup>,
}

impl Default for OutputOptions {
    /// All groups.
    fn default() -> Self {
        OutputOptions { groups: OutputGroup::ALL.to_vec() }
    }
}

impl OutputOptions {
    /// Parses a comma-separated list of group names, or `all`.
    pub fn parse(text: &str) -> Result<OutputOptions, String> {
        let mut groups = Vec::new();
        for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            if part == "all" {
                groups.extend(OutputGroup::ALL);
                continue;
            }
            match OutputGroup::from_name(part) {
                Some(g) => groups.push(g),
                None => {
                    let names: Vec<&str> = OutputGroup::ALL.iter().map(|g| g.name()).collect();
                    return Err(format!("unknown output group '{part}' (known: {}, or all)", names.join(", ")));
                }
            }
        }
        if groups.is_empty() {
            return Err("no output group given".into());
        }
        groups.sort();
        groups.dedup();
        Ok(OutputOptions { groups })
    }

    /// The groups, in table order.
    pub fn groups(&self) -> &[OutputGroup] {
        &self.groups
    }

    /// The canonical text form (`q,u,com`), as written to the configuration file.
    pub fn to_text(&self) -> String {
        self.groups.iter().map(|g| g.name()).collect::<Vec<_>>().join(",")
    }
}

/// The contents of `resources/musco_fmu.txt`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FmuConfig {
    /// model file name, relative to `resources/`
    pub model: String,
    pub outputs: OutputOptions,
}

impl FmuConfig {
    /// The file's text.
    pub fn to_text(&self) -> String {
        format!("# musco FMU configuration (written by musco fmu build)\nmodel = {}\noutputs = {}\n", self.model, self.outputs.to_text())
    }

    /// Parses the file's text.
    pub fn parse(text: &str) -> Result<FmuConfig, String> {
        let mut model = None;
        let mut outputs = None;
        for (i, line) in text.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let (k, v) = line.split_once('=').ok_or_else(|| format!("{CONFIG_FILE}, line {}: expected 'key = value'", i + 1))?;
            match k.trim() {
                "model" => model = Some(v.trim().to_string()),
                "outputs" => outputs = Some(OutputOptions::parse(v).map_err(|e| format!("{CONFIG_FILE}, line {}: {e}", i + 1))?),
                other => return Err(format!("{CONFIG_FILE}, line {}: unknown key '{other}'", i + 1)),
            }
        }
        let model = model.ok_or_else(|| format!("{CONFIG_FILE}: no 'model' line"))?;
        if model.is_empty() || model.contains('/') || model.contains('\\') || model.starts_with('.') {
            return Err(format!("{CONFIG_FILE}: model must be a plain file name in resources/, got '{model}'"));
        }
        Ok(FmuConfig { model, outputs: outputs.unwrap_or_default() })
    }

    /// Reads `dir/musco_fmu.txt`.
    pub fn read(dir: &Path) -> Result<FmuConfig, String> {
        let p = dir.join(CONFIG_FILE);
        let text = std::fs::read_to_string(&p).map_err(|e| format!("{}: {e}", p.display()))?;
        FmuConfig::parse(&text).map_err(|e| format!("{}: {e}", dir.display()))
    }

    /// The model file's path in `dir`.
    pub fn model_path(&self, dir: &Path) -> PathBuf {
        dir.join(&self.model)
    }
}

/// 128-bit FNV-1a hash (an identity check, not a cryptographic one).
pub fn fnv1a_128(parts: &[&[u8]]) -> u128 {
    const OFFSET: u128 = 0x6c62272e07bb014262b821756295c58d;
    const PRIME: u128 = 0x0000000001000000000000000000013B;
    let mut h = OFFSET;
    for part in parts {
        // length prefix, so that ("ab","c") and ("a","bc") differ
        for b in (part.len() as u64).to_le_bytes().iter().chain(part.iter()) {
            h ^= *b as u128;
            h = h.wrapping_mul(PRIME);
        }
    }
    h
}

/// The FMU's GUID: a hash of the model file's bytes, the output groups, the
/// table layout version and musco's version, written `{8-4-4-4-12}`.
pub fn guid(model_bytes: &[u8], outputs: &OutputOptions) -> String {
    let h = fnv1a_128(&[b"musco-fmu", crate::TABLE_VERSION.to_le_bytes().as_slice(), env!("CARGO_PKG_VERSION").as_bytes(), outputs.to_text().as_bytes(), model_bytes]);
    let x = format!("{h:032x}");
    format!("{{{}-{}-{}-{}-{}}}", &x[0..8], &x[8..12], &x[12..16], &x[16..20], &x[20..32])
}
