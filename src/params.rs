//! Model parameters, declared once per model as data.
//!
//! A model's parameter table ([`ParamSpec`] slice, in BBM's string order) drives parsing,
//! printing, `bbm list` and the registry-wide tests. Values are held as [`ParamValue`].

use crate::spectrum::Spectrum;
use std::borrow::Cow;
use std::fmt;

/// The shape of a parameter value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamKind {
    /// One number.
    Scalar,
    /// Two numbers (u, v), e.g. anisotropic roughness.
    Vec2,
    /// An RGB triple.
    Rgb,
    /// A complex number (re, im), e.g. a scalar conductor index of refraction.
    Complex,
    /// A complex index of refraction per RGB channel: `[[re r, g, b], [im r, g, b]]`.
    ComplexRgb,
    /// Two RGB triples that are not a complex number (Bagher's Fresnel (F0, F1)).
    RgbPair,
    /// Text (a file name).
    Text,
    /// A switch, `true` or `false` (not a number: never fitted or varied).
    Bool,
}

impl ParamKind {
    /// Every kind, in declaration order.
    pub const ALL: [ParamKind; 8] = [
        ParamKind::Scalar,
        ParamKind::Vec2,
        ParamKind::Rgb,
        ParamKind::Complex,
        ParamKind::ComplexRgb,
        ParamKind::RgbPair,
        ParamKind::Text,
        ParamKind::Bool,
    ];

    /// The kind's identifier in data (the Python package's `Param.kind`).
    pub fn id(self) -> &'static str {
        match self {
            ParamKind::Scalar => "scalar",
            ParamKind::Vec2 => "vec2",
            ParamKind::Rgb => "rgb",
            ParamKind::Complex => "complex",
            ParamKind::ComplexRgb => "complex_rgb",
            ParamKind::RgbPair => "rgb_pair",
            ParamKind::Text => "text",
            ParamKind::Bool => "bool",
        }
    }

    pub fn describe(self) -> &'static str {
        match self {
            ParamKind::Scalar => "scalar",
            ParamKind::Vec2 => "2-vector",
            ParamKind::Rgb => "RGB",
            ParamKind::Complex => "complex",
            ParamKind::ComplexRgb => "complex RGB",
            ParamKind::RgbPair => "RGB pair",
            ParamKind::Text => "string",
            ParamKind::Bool => "boolean",
        }
    }
}

/// A parameter value.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    Scalar(f64),
    Vec2([f64; 2]),
    Rgb([f64; 3]),
    Complex([f64; 2]),
    ComplexRgb([[f64; 3]; 2]),
    RgbPair([[f64; 3]; 2]),
    Text(Cow<'static, str>),
    Bool(bool),
    /// A dependent parameter the string does not give: the model computes it from the others
    /// (Bagher's K from α and p). Not printed, so a printed model parses back to the same
    /// "not given" state.
    Computed(ParamKind),
}

impl ParamValue {
    pub fn kind(&self) -> ParamKind {
        match self {
            ParamValue::Scalar(_) => ParamKind::Scalar,
            ParamValue::Vec2(_) => ParamKind::Vec2,
            ParamValue::Rgb(_) => ParamKind::Rgb,
            ParamValue::Complex(_) => ParamKind::Complex,
            ParamValue::ComplexRgb(_) => ParamKind::ComplexRgb,
            ParamValue::RgbPair(_) => ParamKind::RgbPair,
            ParamValue::Text(_) => ParamKind::Text,
            ParamValue::Bool(_) => ParamKind::Bool,
            ParamValue::Computed(k) => *k,
        }
    }

    /// True for a dependent parameter left to the model ([`ParamValue::Computed`]).
    pub fn is_computed(&self) -> bool {
        matches!(self, ParamValue::Computed(_))
    }

    /// All numbers of the value, flattened (empty for text, switches and computed values).
    pub fn numbers(&self) -> Vec<f64> {
        match self {
            ParamValue::Scalar(v) => vec![*v],
            ParamValue::Vec2(v) | ParamValue::Complex(v) => v.to_vec(),
            ParamValue::Rgb(v) => v.to_vec(),
            ParamValue::ComplexRgb(v) | ParamValue::RgbPair(v) => {
                v.iter().flatten().copied().collect()
            }
            ParamValue::Text(_) | ParamValue::Bool(_) | ParamValue::Computed(_) => vec![],
        }
    }

    /// How many numbers a value of `kind` holds (0 for text and switches).
    pub fn count(kind: ParamKind) -> usize {
        match kind {
            ParamKind::Scalar => 1,
            ParamKind::Vec2 | ParamKind::Complex => 2,
            ParamKind::Rgb => 3,
            ParamKind::ComplexRgb | ParamKind::RgbPair => 6,
            ParamKind::Text | ParamKind::Bool => 0,
        }
    }

    /// Rebuild a value of `kind` from flattened numbers (the inverse of [`ParamValue::numbers`]).
    pub fn from_numbers(kind: ParamKind, n: &[f64]) -> Option<ParamValue> {
        if matches!(kind, ParamKind::Text | ParamKind::Bool) || n.len() != Self::count(kind) {
            return None;
        }
        Some(match kind {
            ParamKind::Scalar => ParamValue::Scalar(n[0]),
            ParamKind::Vec2 => ParamValue::Vec2([n[0], n[1]]),
            ParamKind::Complex => ParamValue::Complex([n[0], n[1]]),
            ParamKind::Rgb => ParamValue::Rgb([n[0], n[1], n[2]]),
            ParamKind::ComplexRgb => {
                ParamValue::ComplexRgb([[n[0], n[1], n[2]], [n[3], n[4], n[5]]])
            }
            ParamKind::RgbPair => ParamValue::RgbPair([[n[0], n[1], n[2]], [n[3], n[4], n[5]]]),
            ParamKind::Text | ParamKind::Bool => unreachable!(),
        })
    }
}

/// Write a number so that parsing it gives back exactly the same f64 (shortest round trip),
/// in plain notation for ordinary magnitudes and exponent notation otherwise.
pub fn format_number(v: f64) -> String {
    if v.is_nan() {
        return "nan".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    let a = v.abs();
    if a != 0.0 && !(1e-5..1e16).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

fn write_list(f: &mut fmt::Formatter<'_>, v: &[f64]) -> fmt::Result {
    f.write_str("[")?;
    for (i, x) in v.iter().enumerate() {
        if i > 0 {
            f.write_str(", ")?;
        }
        f.write_str(&format_number(*x))?;
    }
    f.write_str("]")
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::Scalar(v) => f.write_str(&format_number(*v)),
            ParamValue::Vec2(v) | ParamValue::Complex(v) => write_list(f, v),
            ParamValue::Rgb(v) => write_list(f, v),
            ParamValue::ComplexRgb(v) | ParamValue::RgbPair(v) => {
                f.write_str("[")?;
                write_list(f, &v[0])?;
                f.write_str(", ")?;
                write_list(f, &v[1])?;
                f.write_str("]")
            }
            ParamValue::Text(s) => write!(f, "\"{s}\""),
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Computed(_) => f.write_str("computed"),
        }
    }
}

/// What a parameter controls (BBM's attribute flags plus descriptive tags).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ParamFlags(pub u16);

impl ParamFlags {
    pub const NONE: ParamFlags = ParamFlags(0);
    /// Scales the diffuse lobe (an albedo).
    pub const DIFFUSE_SCALE: ParamFlags = ParamFlags(0x01);
    /// Shapes the diffuse lobe.
    pub const DIFFUSE_PARAM: ParamFlags = ParamFlags(0x02);
    /// Scales the specular lobe.
    pub const SPECULAR_SCALE: ParamFlags = ParamFlags(0x04);
    /// Shapes the specular lobe.
    pub const SPECULAR_PARAM: ParamFlags = ParamFlags(0x08);
    /// Derived from other parameters; not enumerated for fitting (BBM's `Dependent`).
    pub const DEPENDENT: ParamFlags = ParamFlags(0x10);
    /// A roughness (or sharpness) parameter.
    pub const ROUGHNESS: ParamFlags = ParamFlags(0x20);
    /// A Fresnel parameter (index of refraction or normal reflectance).
    pub const FRESNEL: ParamFlags = ParamFlags(0x40);

    pub const fn union(self, o: ParamFlags) -> ParamFlags {
        ParamFlags(self.0 | o.0)
    }
    pub const fn contains(self, o: ParamFlags) -> bool {
        self.0 & o.0 == o.0
    }
    /// Human-readable tags, e.g. `["specular", "roughness"]`.
    pub fn tags(self) -> Vec<&'static str> {
        let mut t = vec![];
        if self.0 & 0x03 != 0 {
            t.push("diffuse");
        }
        if self.0 & 0x0C != 0 {
            t.push("specular");
        }
        if self.0 & 0x05 != 0 {
            t.push("scale");
        }
        if self.contains(Self::ROUGHNESS) {
            t.push("roughness");
        }
        if self.contains(Self::FRESNEL) {
            t.push("fresnel");
        }
        if self.contains(Self::DEPENDENT) {
            t.push("dependent");
        }
        t
    }
}

impl std::ops::BitOr for ParamFlags {
    type Output = ParamFlags;
    fn bitor(self, o: ParamFlags) -> ParamFlags {
        self.union(o)
    }
}

/// One entry of a model's parameter table.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSpec {
    pub name: &'static str,
    pub kind: ParamKind,
    /// `None` for a required parameter (Merl's file name).
    pub default: Option<ParamValue>,
    pub lower: Option<ParamValue>,
    pub upper: Option<ParamValue>,
    pub flags: ParamFlags,
    /// A range of plausible values per number, for random tests and fitting, where the bounds
    /// are open-ended (e.g. sharpness up to FLT_MAX). Defaults to the bounds.
    pub typical: Option<(f64, f64)>,
    pub description: &'static str,
}

/// Qualified labels of the models of a tree (depth first): each model's name, with `[k]`
/// after a name that occurs more than once (`GGX[2]`). `bbm fit` and the gradients name
/// parameters `label.param` with these.
pub fn node_labels(names: &[&str]) -> Vec<String> {
    let mut seen = std::collections::HashMap::new();
    names
        .iter()
        .map(|&name| {
            let total = names.iter().filter(|&&m| m == name).count();
            let k = seen.entry(name).or_insert(0);
            *k += 1;
            if total > 1 {
                format!("{name}[{k}]")
            } else {
                name.to_string()
            }
        })
        .collect()
}

/// The suffix that names number `i` of a parameter of `count` numbers: none for one number,
/// `[r]`/`[g]`/`[b]` for an RGB triple, `[i]` otherwise.
pub fn number_suffix(kind: ParamKind, i: usize, count: usize) -> String {
    const CHANNELS: [&str; 3] = ["r", "g", "b"];
    match (kind, count) {
        (_, 1) => String::new(),
        (ParamKind::Rgb, _) => format!("[{}]", CHANNELS[i]),
        _ => format!("[{i}]"),
    }
}

/// Largest single-precision float: BBM's "no upper bound".
pub const FLT_MAX: f64 = f32::MAX as f64;

impl ParamSpec {
    const fn base(
        name: &'static str,
        kind: ParamKind,
        d: ParamValue,
        lo: ParamValue,
        hi: ParamValue,
        flags: ParamFlags,
    ) -> Self {
        ParamSpec {
            name,
            kind,
            default: Some(d),
            lower: Some(lo),
            upper: Some(hi),
            flags,
            typical: None,
            description: "",
        }
    }
    pub const fn scalar(
        name: &'static str,
        default: f64,
        lower: f64,
        upper: f64,
        flags: ParamFlags,
    ) -> Self {
        Self::base(
            name,
            ParamKind::Scalar,
            ParamValue::Scalar(default),
            ParamValue::Scalar(lower),
            ParamValue::Scalar(upper),
            flags,
        )
    }
    pub const fn vec2(
        name: &'static str,
        default: [f64; 2],
        lower: f64,
        upper: f64,
        flags: ParamFlags,
    ) -> Self {
        Self::base(
            name,
            ParamKind::Vec2,
            ParamValue::Vec2(default),
            ParamValue::Vec2([lower; 2]),
            ParamValue::Vec2([upper; 2]),
            flags,
        )
    }
    pub const fn rgb(
        name: &'static str,
        default: f64,
        lower: f64,
        upper: f64,
        flags: ParamFlags,
    ) -> Self {
        Self::rgb3(name, [default; 3], lower, upper, flags)
    }
    /// An RGB parameter whose default differs per channel.
    pub const fn rgb3(
        name: &'static str,
        default: [f64; 3],
        lower: f64,
        upper: f64,
        flags: ParamFlags,
    ) -> Self {
        Self::base(
            name,
            ParamKind::Rgb,
            ParamValue::Rgb(default),
            ParamValue::Rgb([lower; 3]),
            ParamValue::Rgb([upper; 3]),
            flags,
        )
    }
    pub const fn complex(
        name: &'static str,
        default: [f64; 2],
        lower: [f64; 2],
        upper: [f64; 2],
        flags: ParamFlags,
    ) -> Self {
        Self::base(
            name,
            ParamKind::Complex,
            ParamValue::Complex(default),
            ParamValue::Complex(lower),
            ParamValue::Complex(upper),
            flags,
        )
    }
    pub const fn complex_rgb(
        name: &'static str,
        default: [f64; 2],
        lower: [f64; 2],
        upper: [f64; 2],
        flags: ParamFlags,
    ) -> Self {
        Self::base(
            name,
            ParamKind::ComplexRgb,
            ParamValue::ComplexRgb([[default[0]; 3], [default[1]; 3]]),
            ParamValue::ComplexRgb([[lower[0]; 3], [lower[1]; 3]]),
            ParamValue::ComplexRgb([[upper[0]; 3], [upper[1]; 3]]),
            flags,
        )
    }
    pub const fn rgb_pair(
        name: &'static str,
        default: [f64; 2],
        lower: [f64; 2],
        upper: [f64; 2],
        flags: ParamFlags,
    ) -> Self {
        Self::base(
            name,
            ParamKind::RgbPair,
            ParamValue::RgbPair([[default[0]; 3], [default[1]; 3]]),
            ParamValue::RgbPair([[lower[0]; 3], [lower[1]; 3]]),
            ParamValue::RgbPair([[upper[0]; 3], [upper[1]; 3]]),
            flags,
        )
    }
    /// An RGB parameter that depends on the others (flag DEPENDENT): not given, the model
    /// computes it ([`ParamValue::Computed`]).
    pub const fn computed_rgb(
        name: &'static str,
        lower: f64,
        upper: f64,
        flags: ParamFlags,
    ) -> Self {
        Self::base(
            name,
            ParamKind::Rgb,
            ParamValue::Computed(ParamKind::Rgb),
            ParamValue::Rgb([lower; 3]),
            ParamValue::Rgb([upper; 3]),
            flags.union(ParamFlags::DEPENDENT),
        )
    }
    /// A required text parameter (no default, no bounds).
    pub const fn text(name: &'static str) -> Self {
        ParamSpec {
            name,
            kind: ParamKind::Text,
            default: None,
            lower: None,
            upper: None,
            flags: ParamFlags::NONE,
            typical: None,
            description: "",
        }
    }
    /// A switch with a default (no bounds).
    pub const fn boolean(name: &'static str, default: bool, flags: ParamFlags) -> Self {
        ParamSpec {
            name,
            kind: ParamKind::Bool,
            default: Some(ParamValue::Bool(default)),
            lower: None,
            upper: None,
            flags,
            typical: None,
            description: "",
        }
    }
    /// Set the plausible range used by random tests (per number).
    pub const fn typical(mut self, lo: f64, hi: f64) -> Self {
        self.typical = Some((lo, hi));
        self
    }
    /// Set a one-line description.
    pub const fn describe(mut self, d: &'static str) -> Self {
        self.description = d;
        self
    }

    /// `v` with every number clamped to the bounds (a value without bounds or numbers is
    /// returned as it is).
    pub fn clamp(&self, v: &ParamValue) -> ParamValue {
        let (Some(lo), Some(hi)) = (&self.lower, &self.upper) else {
            return v.clone();
        };
        let (nums, lo, hi) = (v.numbers(), lo.numbers(), hi.numbers());
        if nums.is_empty() || nums.len() != lo.len() || lo.len() != hi.len() {
            return v.clone();
        }
        let c: Vec<f64> = nums
            .iter()
            .zip(lo.iter().zip(&hi))
            .map(|(&x, (&l, &h))| x.clamp(l, h))
            .collect();
        ParamValue::from_numbers(v.kind(), &c).unwrap_or_else(|| v.clone())
    }

    /// True when every number of `v` lies within the bounds.
    pub fn in_bounds(&self, v: &ParamValue) -> bool {
        let (Some(lo), Some(hi)) = (&self.lower, &self.upper) else {
            return true;
        };
        let (v, lo, hi) = (v.numbers(), lo.numbers(), hi.numbers());
        v.iter()
            .zip(lo.iter().zip(hi.iter()))
            .all(|(x, (l, h))| x >= l && x <= h)
    }
}

/// The policy for values outside their bounds: they are used as given (BBM does, and
/// published fits have such values, e.g. every Bagher fit), as long as the model built with
/// them gives finite values; where it does not (`GGX(roughness = 1e-300)`: α² underflows),
/// every number outside its bounds is clamped to them, with a warning that says so. The
/// importer applies it to every model through the registry ([`crate::registry::representable`]
/// decides). These are the values clamped: `None` when every value is within its bounds.
pub fn clamped_to_bounds(specs: &[ParamSpec], values: &[ParamValue]) -> Option<Vec<ParamValue>> {
    let outside = specs
        .iter()
        .zip(values)
        .any(|(s, v)| !v.is_computed() && !s.in_bounds(v));
    outside.then(|| {
        specs
            .iter()
            .zip(values)
            .map(|(s, v)| {
                if v.is_computed() {
                    v.clone()
                } else {
                    s.clamp(v)
                }
            })
            .collect()
    })
}

/// Resolved parameter values of one model instance, in table order.
#[derive(Clone, Debug)]
pub struct Params {
    specs: &'static [ParamSpec],
    values: Vec<ParamValue>,
}

impl Params {
    /// Build from values in table order; checks kinds (a developer error otherwise).
    pub fn new(specs: &'static [ParamSpec], values: Vec<ParamValue>) -> Self {
        assert_eq!(specs.len(), values.len(), "parameter count");
        for (s, v) in specs.iter().zip(&values) {
            assert_eq!(s.kind, v.kind(), "kind of parameter {}", s.name);
        }
        Params { specs, values }
    }
    /// All defaults (panics for a required parameter: use only for models without one).
    pub fn defaults(specs: &'static [ParamSpec]) -> Self {
        Params::new(
            specs,
            specs
                .iter()
                .map(|s| s.default.clone().expect("required parameter"))
                .collect(),
        )
    }
    pub fn specs(&self) -> &'static [ParamSpec] {
        self.specs
    }
    pub fn values(&self) -> &[ParamValue] {
        &self.values
    }
    pub fn into_values(self) -> Vec<ParamValue> {
        self.values
    }
    /// Replace one value by name (kinds must match).
    pub fn set(&mut self, name: &str, v: ParamValue) {
        let i = self.index(name);
        assert_eq!(self.specs[i].kind, v.kind());
        self.values[i] = v;
    }
    fn index(&self, name: &str) -> usize {
        self.specs
            .iter()
            .position(|s| s.name == name)
            .unwrap_or_else(|| panic!("no parameter `{name}` in this table"))
    }
    pub fn get(&self, name: &str) -> &ParamValue {
        &self.values[self.index(name)]
    }
    pub fn scalar(&self, name: &str) -> f64 {
        match self.get(name) {
            ParamValue::Scalar(v) => *v,
            v => panic!("{name} is {:?}, not a scalar", v.kind()),
        }
    }
    pub fn vec2(&self, name: &str) -> [f64; 2] {
        match self.get(name) {
            ParamValue::Vec2(v) | ParamValue::Complex(v) => *v,
            v => panic!("{name} is {:?}, not a 2-vector", v.kind()),
        }
    }
    /// A 2-vector, or a scalar standing for both numbers (the isotropic table of a model
    /// whose other table has the anisotropic 2-vector).
    pub fn vec2_or_scalar(&self, name: &str) -> [f64; 2] {
        match self.get(name) {
            ParamValue::Scalar(v) => [*v, *v],
            _ => self.vec2(name),
        }
    }
    pub fn rgb(&self, name: &str) -> Spectrum {
        match self.get(name) {
            ParamValue::Rgb(v) => Spectrum(*v),
            v => panic!("{name} is {v:?}, not RGB"),
        }
    }
    /// An RGB value, or `None` where it is left to the model ([`ParamValue::Computed`]).
    pub fn rgb_given(&self, name: &str) -> Option<Spectrum> {
        match self.get(name) {
            ParamValue::Computed(_) => None,
            _ => Some(self.rgb(name)),
        }
    }
    /// (first, second) triple of a complex RGB or RGB pair value.
    pub fn rgb_pair(&self, name: &str) -> (Spectrum, Spectrum) {
        match self.get(name) {
            ParamValue::ComplexRgb(v) | ParamValue::RgbPair(v) => (Spectrum(v[0]), Spectrum(v[1])),
            v => panic!("{name} is {:?}, not a pair of RGB", v.kind()),
        }
    }
    pub fn boolean(&self, name: &str) -> bool {
        match self.get(name) {
            ParamValue::Bool(v) => *v,
            v => panic!("{name} is {:?}, not a switch", v.kind()),
        }
    }
    pub fn text(&self, name: &str) -> &str {
        match self.get(name) {
            ParamValue::Text(v) => v,
            v => panic!("{name} is {:?}, not text", v.kind()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_through_text() {
        for v in [
            0.1,
            3.0,
            std::f64::consts::FRAC_PI_2,
            1e-7,
            1.6e109,
            -0.57735026919,
            5e-324,
            0.0,
        ] {
            let s = format_number(v);
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
        }
        assert_eq!(format_number(3.0), "3");
        assert_eq!(format_number(0.1), "0.1");
        assert_eq!(format_number(1e-7), "1e-7");
    }

    #[test]
    fn values_print_in_bbm_form() {
        assert_eq!(ParamValue::Rgb([0.5; 3]).to_string(), "[0.5, 0.5, 0.5]");
        assert_eq!(
            ParamValue::ComplexRgb([[1.3; 3], [0.0; 3]]).to_string(),
            "[[1.3, 1.3, 1.3], [0, 0, 0]]"
        );
        assert_eq!(ParamValue::Complex([1.3, 0.0]).to_string(), "[1.3, 0]");
        assert_eq!(ParamValue::Bool(true).to_string(), "true");
        assert_eq!(
            ParamValue::Text("a.binary".into()).to_string(),
            "\"a.binary\""
        );
    }

    #[test]
    fn values_are_clamped_per_number_and_only_outside_the_bounds() {
        let s = ParamSpec::rgb("albedo", 0.5, 0.0, 1.0, ParamFlags::DIFFUSE_SCALE);
        assert_eq!(
            s.clamp(&ParamValue::Rgb([-1.0, 0.5, 1e300])),
            ParamValue::Rgb([0.0, 0.5, 1.0])
        );
        let t = [
            s.clone(),
            ParamSpec::scalar("r", 0.1, 1e-7, 1.0, ParamFlags::ROUGHNESS),
        ];
        let inside = [ParamValue::Rgb([0.5; 3]), ParamValue::Scalar(0.2)];
        assert_eq!(clamped_to_bounds(&t, &inside), None);
        let outside = [ParamValue::Rgb([0.5; 3]), ParamValue::Scalar(1e-300)];
        assert_eq!(
            clamped_to_bounds(&t, &outside),
            Some(vec![ParamValue::Rgb([0.5; 3]), ParamValue::Scalar(1e-7)])
        );
    }

    #[test]
    fn bounds_are_checked_per_number() {
        let s = ParamSpec::rgb("albedo", 0.5, 0.0, 1.0, ParamFlags::DIFFUSE_SCALE);
        assert!(s.in_bounds(&ParamValue::Rgb([0.0, 0.5, 1.0])));
        assert!(!s.in_bounds(&ParamValue::Rgb([0.0, 1.5, 1.0])));
    }
}
