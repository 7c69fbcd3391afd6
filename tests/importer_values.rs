//! What the importers make of values: every parameter kind, broadcasting, BBM's quirks
//! (a scalar for a complex value sets the real part only, see docs/deviations.md), the syntax
//! (comments, newlines, trailing commas, exponents, BBM's () and {} lists, unquoted text), and
//! the string form models print.
//!
//! A test registry with one model per situation resolves the trees, so every kind is covered
//! whatever models are registered.

use bbm::importer::ast::ModelExpr;
use bbm::importer::resolve::Resolver;
use bbm::importer::{json, string, BsdfImporter, StringImporter};
use bbm::math::DVec3;
use bbm::params::{ParamFlags, ParamSpec, ParamValue, Params};
use bbm::registry::{ModelError, ModelRegistration, Registry};
use bbm::{Bsdf, BsdfSample, Component, Spectrum, TransportMode};
use std::sync::OnceLock;

/// A model that only remembers its parameters.
#[derive(Debug)]
struct Probe(Vec<ParamValue>);

impl Bsdf for Probe {
    fn name(&self) -> &'static str {
        "Probe"
    }
    fn param_values(&self) -> Vec<ParamValue> {
        self.0.clone()
    }
    fn eval(&self, _: DVec3, _: DVec3, _: Component, _: TransportMode) -> Spectrum {
        Spectrum::ZERO
    }
    fn sample(&self, _: DVec3, _: [f64; 2], _: Component, _: TransportMode) -> Option<BsdfSample> {
        None
    }
    fn pdf(&self, _: DVec3, _: DVec3, _: Component, _: TransportMode) -> f64 {
        0.0
    }
    fn reflectance(&self, _: DVec3, _: Component, _: TransportMode) -> Spectrum {
        Spectrum::ZERO
    }
}

fn build(p: &Params, _: Vec<Box<dyn Bsdf>>) -> Result<Box<dyn Bsdf>, ModelError> {
    Ok(Box::new(Probe(p.values().to_vec())))
}

const KINDS: &[ParamSpec] = &[
    ParamSpec::scalar("s", 0.5, 0.0, 1.0, ParamFlags::NONE),
    ParamSpec::vec2("v", [0.1, 0.2], 0.0, 1.0, ParamFlags::NONE),
    ParamSpec::rgb("c", 0.5, 0.0, 1.0, ParamFlags::NONE),
    ParamSpec::complex("z", [1.3, 0.0], [1.0, 0.0], [5.0, 10.0], ParamFlags::NONE),
    ParamSpec::complex_rgb(
        "eta",
        [1.3, 0.0],
        [0.0, 0.0],
        [10.0, 10.0],
        ParamFlags::NONE,
    ),
    ParamSpec::rgb_pair("f", [1.0, 0.0], [0.0, 0.0], [1.0, 1.0], ParamFlags::NONE),
];
const FILE: &[ParamSpec] = &[ParamSpec::text("filename")];

static REG_KINDS: ModelRegistration = ModelRegistration {
    name: "Kinds",
    params: KINDS,
    build,
    ..ModelRegistration::DEFAULT
};
static REG_FILE: ModelRegistration = ModelRegistration {
    name: "File",
    params: FILE,
    build,
    ..ModelRegistration::DEFAULT
};
static REG_GROUP: ModelRegistration = ModelRegistration {
    name: "Group",
    build,
    takes_children: true,
    ..ModelRegistration::DEFAULT
};

fn registry() -> &'static Registry {
    static R: OnceLock<Registry> = OnceLock::new();
    R.get_or_init(|| Registry::from_records([&REG_KINDS, &REG_FILE, &REG_GROUP]).unwrap())
}

fn resolve(
    src: &str,
    tree: Result<ModelExpr, bbm::importer::ImportError>,
) -> Result<(Vec<ParamValue>, Vec<String>), String> {
    let tree = tree.map_err(|e| e.to_string())?;
    let mut r = Resolver::new(src, registry(), true);
    let b = r.build(&tree).map_err(|e| e.to_string())?;
    Ok((
        b.param_values(),
        r.warnings.iter().map(|w| w.to_string()).collect(),
    ))
}

fn values(src: &str) -> Vec<ParamValue> {
    resolve(src, string::parse(src))
        .unwrap_or_else(|e| panic!("{src}: {e}"))
        .0
}

fn error(src: &str) -> String {
    resolve(src, string::parse(src))
        .err()
        .unwrap_or_else(|| panic!("{src} imported"))
}

fn defaults() -> Vec<ParamValue> {
    KINDS.iter().map(|p| p.default.clone().unwrap()).collect()
}

fn with(i: usize, v: ParamValue) -> Vec<ParamValue> {
    let mut d = defaults();
    d[i] = v;
    d
}

#[test]
fn no_arguments_give_the_defaults() {
    assert_eq!(values("Kinds()"), defaults());
}

#[test]
fn scalars_broadcast_and_lists_fill_every_kind() {
    assert_eq!(
        values("Kinds(v = 0.3)"),
        with(1, ParamValue::Vec2([0.3; 2]))
    );
    assert_eq!(
        values("Kinds(v = [0.3])"),
        with(1, ParamValue::Vec2([0.3; 2]))
    );
    assert_eq!(
        values("Kinds(c = 0.25)"),
        with(2, ParamValue::Rgb([0.25; 3]))
    );
    assert_eq!(
        values("Kinds(c = [0.1, 0.2, 0.3])"),
        with(2, ParamValue::Rgb([0.1, 0.2, 0.3]))
    );
    assert_eq!(
        values("Kinds(z = [1.5, 2])"),
        with(3, ParamValue::Complex([1.5, 2.0]))
    );
    assert_eq!(
        values("Kinds(eta = [[1, 2, 3], [4, 5, 6]])"),
        with(
            4,
            ParamValue::ComplexRgb([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
        )
    );
    assert_eq!(
        values("Kinds(eta = [1.5, [0.1, 0.2, 0.3]])"),
        with(4, ParamValue::ComplexRgb([[1.5; 3], [0.1, 0.2, 0.3]]))
    );
    // Bagher's (F0, F1) pair is not complex: a scalar fills both halves, as in BBM.
    assert_eq!(
        values("Kinds(f = 0.5)"),
        with(5, ParamValue::RgbPair([[0.5; 3]; 2]))
    );
    assert_eq!(
        values(r#"File("data/a b.binary")"#),
        [ParamValue::Text("data/a b.binary".into())]
    );
    assert_eq!(
        values("File('x.binary')"),
        [ParamValue::Text("x.binary".into())]
    );
}

/// docs/deviations.md, "Importer: a scalar for a complex index of refraction".
#[test]
fn a_scalar_for_a_complex_value_sets_the_real_part_and_leaves_the_imaginary_part_zero() {
    assert_eq!(
        values("Kinds(z = 1.5)"),
        with(3, ParamValue::Complex([1.5, 0.0]))
    );
    assert_eq!(
        values("Kinds(eta = 1.5)"),
        with(4, ParamValue::ComplexRgb([[1.5; 3], [0.0; 3]]))
    );
    let src = r#"{"model": "Kinds", "eta": 1.5}"#;
    let (v, _) = resolve(src, json::parse(src)).unwrap();
    assert_eq!(v, with(4, ParamValue::ComplexRgb([[1.5; 3], [0.0; 3]])));
}

#[test]
fn positional_arguments_fill_the_table_in_order_then_names_follow() {
    assert_eq!(values("Kinds(0.25, [0.3, 0.4], c = 0.1)"), {
        let mut d = defaults();
        d[0] = ParamValue::Scalar(0.25);
        d[1] = ParamValue::Vec2([0.3, 0.4]);
        d[2] = ParamValue::Rgb([0.1; 3]);
        d
    });
    // Named arguments in any order.
    assert_eq!(values("Kinds(c = 0.1, s = 0.2)"), {
        let mut d = with(0, ParamValue::Scalar(0.2));
        d[2] = ParamValue::Rgb([0.1; 3]);
        d
    });
    let e = error("Kinds(c = 0.1, 0.2)");
    assert!(
        e.contains("positional argument after the named argument `c`"),
        "{e}"
    );
    let e = error("Kinds(1, 2, 3, 4, 5, 6, 7)");
    assert!(
        e.contains("too many arguments for `Kinds`: it takes at most 6"),
        "{e}"
    );
    assert!(e.contains("1:25"), "{e}");
    let e = error("Kinds(0.5, s = 0.5)");
    assert!(
        e.contains("parameter `s` is given twice") && e.contains("first given at 1:7"),
        "{e}"
    );
}

#[test]
fn the_syntax_takes_comments_newlines_trailing_commas_and_exponents() {
    let src = "# a comment line\nKinds(\n  s = 5e-1,   # end-of-line comment\n  v = [1E-1, .25,],\n  c = [+1e0, 5., 2.5e-1],\n)\n";
    let mut d = defaults();
    d[0] = ParamValue::Scalar(0.5);
    d[1] = ParamValue::Vec2([0.1, 0.25]);
    d[2] = ParamValue::Rgb([1.0, 5.0, 0.25]);
    assert_eq!(values(src), d);
    // BBM's other list brackets.
    assert_eq!(
        values("Kinds(c = (0.1, 0.2, 0.3))"),
        with(2, ParamValue::Rgb([0.1, 0.2, 0.3]))
    );
    assert_eq!(
        values("Kinds(c = {0.1, 0.2, 0.3})"),
        with(2, ParamValue::Rgb([0.1, 0.2, 0.3]))
    );
    assert!(error("Kinds(c = [0.1, 0.2, 0.3))").contains("expected `,` or `]`, found `)`"));
    // BBM's optional quotes for a file name.
    assert_eq!(
        values("File(data/gold.binary)"),
        [ParamValue::Text("data/gold.binary".into())]
    );
    // Numbers: exact decimal parsing, including huge exponents (bagher_sgd.fit has 1.6e109).
    assert_eq!(values("Kinds(s = 1.6e109)")[0], ParamValue::Scalar(1.6e109));
    assert_eq!(values("Kinds(s = 0.1)")[0], ParamValue::Scalar(0.1));
    for bad in [
        "Kinds(s = 1e309)",
        "Kinds(s = -inf)",
        "Kinds(s = nan)",
        "Kinds(s = Infinity)",
    ] {
        assert!(error(bad).contains("is not finite"), "{bad}");
    }
}

#[test]
fn values_outside_bounds_are_kept_with_a_warning() {
    let src = "Kinds(s = 2, c = [0.5, -1, 0.5])";
    let (v, w) = resolve(src, string::parse(src)).unwrap();
    assert_eq!(v[0], ParamValue::Scalar(2.0));
    assert_eq!(v[2], ParamValue::Rgb([0.5, -1.0, 0.5]));
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(
        w[0].starts_with("warning: `s = 2` is outside its bounds [0, 1] for `Kinds`"),
        "{}",
        w[0]
    );
    assert!(w[1].contains("`c = [0.5, -1, 0.5]`"), "{}", w[1]);
    let src = "Kinds(z = [0.5, 0])";
    let (_, w) = resolve(src, string::parse(src)).unwrap();
    assert!(w[0].contains("bounds re [1, 5], im [0, 10]"), "{}", w[0]);
    let (_, w) = resolve("Kinds(0.5)", string::parse("Kinds(0.5)")).unwrap();
    assert!(w.is_empty());
}

#[test]
fn kinds_are_checked() {
    for (src, msg) in [
        (
            "Kinds(s = [0.3])",
            "`s` takes a number, found a list of 1 value",
        ),
        (
            "Kinds(c = [0.1, 0.2])",
            "`c` takes 3 numbers, found a list of 2",
        ),
        (
            "Kinds(v = [1, 2, 3])",
            "`v` takes 2 numbers, found a list of 3",
        ),
        (
            "Kinds(eta = [1, 2, 3])",
            "`eta` takes a pair [[r, g, b], [r, g, b]], found a list of 3",
        ),
        ("Kinds(c = \"red\")", "`c` takes RGB, found the text `red`"),
        (
            "File(3)",
            "`filename` takes a quoted string, found a number",
        ),
        ("File()", "`File` needs the parameter `filename`"),
        ("Kinds(c = Kinds())", "`c` takes RGB, found a model `Kinds`"),
        ("Group()", "`Group()` needs at least one model"),
        ("Group(s = 1)", "`Group` takes models, not named parameters"),
        ("Kind()", "did you mean `Kinds`?"),
        ("Kinds(ss = 1)", "did you mean `s`?"),
    ] {
        let e = error(src);
        assert!(e.contains(msg), "{src}: {e}");
    }
}

#[test]
fn composites_take_nested_models() {
    let src = "Group(Kinds(), Group(File(\"a\")), Kinds(0.2))";
    let tree = string::parse(src).unwrap();
    let mut r = Resolver::new(src, registry(), true);
    assert!(r.build(&tree).is_ok());
    let src = r#"{"model": "Group", "models": [{"model": "Kinds"}, {"model": "Group", "models": [{"model": "File", "filename": "a"}]}]}"#;
    let tree = json::parse(src).unwrap();
    assert!(Resolver::new(src, registry(), true).build(&tree).is_ok());
}

/// issue 2 / spec 5.1: the printed form of an aggregate (and parsing it back).
#[test]
fn aggregate_prints_in_bbm_form() {
    let b = StringImporter
        .import("Aggregate(Lambertian(0.3), GGX(roughness=0.3))")
        .unwrap()
        .bsdf;
    let printed = b.to_string();
    assert_eq!(
        printed,
        "Aggregate(Lambertian(albedo = [0.3, 0.3, 0.3]), GGX(albedo = [0.5, 0.5, 0.5], roughness = 0.3, eta = 1.3))"
    );
    let again = StringImporter.import(&printed).unwrap().bsdf;
    assert_eq!(again.to_string(), printed);
    assert_eq!(b.children().len(), 2);
}
