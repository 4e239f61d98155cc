//! Input hardening: scene files are validated field by field with messages that name the field,
//! a scene too large for the machine is refused before anything is allocated, and a property
//! test throws random files (random text, and well-formed files with random values) at the
//! parser and the builders: every one ends in `Ok` or a typed error, never a panic.
use mca::prelude::*;
use mca::scene_file::{self, Built};
use proptest::prelude::*;

const BAR: &str = include_str!("../../examples/scenes/notched_bar.toml");

fn err(text: &str) -> String {
    match scene_file::parse(text, "t.toml").and_then(|f| f.build("t.toml")) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn small(body: &str) -> String {
    format!("dim = 2\nthickness = 1e-3\n[[materials]]\nname = \"A\"\npreset = \"d16\"\n{body}")
}

#[test]
fn the_example_scene_builds_and_runs() {
    let f = scene_file::parse(BAR, "notched_bar.toml").unwrap();
    let run = f.run.clone().unwrap();
    let Built::D2(scene, settings) = f.build("notched_bar.toml").unwrap() else {
        panic!("a 2D scene")
    };
    let mut sim = Simulation::new(scene, settings).unwrap();
    run.apply(&mut sim, "notched_bar.toml").unwrap();
    // The notch removed automata: fewer than the full 10 × 2.5 mm bar.
    println!("notched bar: {} automata", sim.len());
    assert!(sim.len() > 400 && sim.len() < 480);
    sim.run_steps(100).unwrap();
    assert!(sim.energy().external > 0.0);
}

#[test]
fn errors_name_the_field() {
    let body = |spacing: &str, packing: &str, region: &str| {
        small(&format!(
            "[[bodies]]\nname = \"bar\"\nmaterial = \"A\"\npacking = \"{packing}\"\nspacing = \
             {spacing}\nregion = {region}\n"
        ))
    };
    let bx = "{ box = { min = [0, 0, 0], max = [1e-3, 1e-3, 0] } }";
    let cases: Vec<(String, &str)> = vec![
        (body("-1e-4", "hexagonal", bx), "bodies[0] 'bar'.spacing"),
        (body("1e-4", "hexagnal", bx), "bodies[0] 'bar'.packing = \"hexagnal\""),
        (body("1e-4", "fcc", bx), "is 3D but the scene is 2D"),
        (
            body(
                "1e-4",
                "hexagonal",
                "{ box = { min = [0, 0, 0], max = [-1e-3, 1e-3, 0] } }",
            ),
            "bodies[0] 'bar'.region: invalid input: box: max",
        ),
        (
            body("1e-4", "hexagonal", "{ ball = { center = [0, 0, 0], radius = -1 } }"),
            "ball.radius",
        ),
        (
            body("1e-4", "hexagonal", "{ cube = { min = [0, 0, 0] } }"),
            "unknown variant `cube`",
        ),
        (format!("{}\nspacingg = 1", body("1e-4", "hexagonal", bx)), "unknown field `spacingg`"),
        (
            "dim = 4\n[[materials]]\nname = \"A\"\npreset = \"d16\"\n[[bodies]]\nname = \"b\"\nmaterial = \"A\"\npacking = \"fcc\"\nspacing = 1e-4\nregion = { box = { min = [0, 0, 0], max = [1e-3, 1e-3, 1e-3] } }\n".into(),
            "dim = 4: allowed 2 or 3",
        ),
        (
            "dim = 2\n[[materials]]\nname = \"A\"\nyoung = 70e9\npoisson = 0.7\ndensity = 2700\n[[bodies]]\nname = \"b\"\nmaterial = \"A\"\npacking = \"square\"\nspacing = 1e-4\nregion = { box = { min = [0, 0, 0], max = [1e-3, 1e-3, 0] } }\n".into(),
            "materials[0] 'A'",
        ),
        (
            "dim = 2\n[[materials]]\nname = \"A\"\nyoung = 70e9\n[[bodies]]\nname = \"b\"\nmaterial = \"A\"\npacking = \"square\"\nspacing = 1e-4\nregion = { box = { min = [0, 0, 0], max = [1e-3, 1e-3, 0] } }\n".into(),
            "missing poisson, density",
        ),
        (
            small("[[bodies]]\nname = \"b\"\nmaterial = \"B\"\npacking = \"square\"\nspacing = 1e-4\nregion = { box = { min = [0, 0, 0], max = [1e-3, 1e-3, 0] } }\n"),
            "bodies[0] 'b'.material: no material named 'B'",
        ),
        (
            format!(
                "{}[[groups]]\nname = \"g\"\nbody = \"nobody\"\n",
                body("1e-4", "hexagonal", bx)
            ),
            "groups[0] 'g'.body: no body named 'nobody'",
        ),
        (
            format!("{}[settings]\nthreads = 0\n", body("1e-4", "hexagonal", bx)),
            "settings.threads = 0",
        ),
        (
            format!(
                "{}[settings]\nstep_fraction = \"half\"\n",
                body("1e-4", "hexagonal", bx)
            ),
            "step_fraction",
        ),
        ("dim = 2\n[[materials]\n".into(), "t.toml: TOML parse error"),
    ];
    for (text, want) in cases {
        let e = err(&text);
        assert!(e.contains(want), "expected '{want}' in: {e}");
    }
}

#[test]
fn a_scene_too_large_for_the_machine_is_refused_before_allocating() {
    // 1 m³ at 10 μm is 1.4e15 automata: refused from the bounding box, at once.
    let text = "dim = 3\n[[materials]]\nname = \"A\"\npreset = \"d16\"\n[[bodies]]\nname = \
                \"huge\"\nmaterial = \"A\"\npacking = \"fcc\"\nspacing = 1e-5\nregion = { box = \
                { min = [0, 0, 0], max = [1, 1, 1] } }\n";
    let e = err(text);
    assert!(e.contains("body 'huge' would make the scene about"), "{e}");
    // And the same through the builder, with an explicit limit.
    let builder = |side: f64| {
        let mut b = SceneBuilder::<D2>::new();
        b.memory_limit(1e6).unwrap();
        let m = b.material(Material::duralumin_d16());
        let lat = Lattice::new(Packing::Hexagonal, 1e-4).unwrap();
        b.body("plate", &Region::rect(0.0, 0.0, side, side), &lat, m)
            .unwrap();
        b.build()
    };
    let r = builder(1e-2);
    assert!(matches!(r, Err(McaError::TooLarge { .. })), "{:?}", r.err());
    // A small one passes the same limit.
    assert!(builder(1e-3).is_ok());
}

fn num() -> impl Strategy<Value = String> {
    prop_oneof![
        (-1e-2f64..1e-2).prop_map(|x| format!("{x:e}")),
        (1e-5f64..1e-3).prop_map(|x| format!("{x:e}")),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("0".to_string()),
        Just("1e300".to_string()),
        Just("-1e-300".to_string()),
        Just("\"x\"".to_string()),
    ]
}

fn vec3() -> impl Strategy<Value = String> {
    (num(), num(), num()).prop_map(|(a, b, c)| format!("[{a}, {b}, {c}]"))
}

fn region() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        (vec3(), vec3()).prop_map(|(a, b)| format!("{{ box = {{ min = {a}, max = {b} }} }}")),
        (vec3(), num()).prop_map(|(c, r)| format!("{{ ball = {{ center = {c}, radius = {r} }} }}")),
        (vec3(), vec3(), num(), num()).prop_map(|(c, a, r, h)| format!(
            "{{ cylinder = {{ center = {c}, axis = {a}, radius = {r}, half_length = {h} }} }}"
        )),
    ];
    leaf.prop_recursive(3, 8, 2, |inner| {
        (
            prop_oneof![Just("union"), Just("difference"), Just("intersection")],
            inner.clone(),
            inner,
        )
            .prop_map(|(op, a, b)| format!("{{ {op} = [{a}, {b}] }}"))
    })
}

fn scene_text() -> impl Strategy<Value = String> {
    (
        prop_oneof![Just(2u8), Just(3u8), Just(1u8)],
        prop_oneof![
            Just("hexagonal"),
            Just("square"),
            Just("fcc"),
            Just("simple-cubic"),
            Just("hex")
        ],
        num(),
        region(),
        (num(), num(), num()),
        prop_oneof![Just("d16"), Just("d16-plastic"), Just("")],
        (num(), num()),
    )
        .prop_map(
            |(dim, packing, spacing, region, (e, nu, rho), preset, (sf, th))| {
                let material = if preset.is_empty() {
                    format!("young = {e}\npoisson = {nu}\ndensity = {rho}\n")
                } else {
                    format!("preset = \"{preset}\"\n")
                };
                let thick = if dim == 2 {
                    format!("thickness = {th}\n")
                } else {
                    String::new()
                };
                format!(
                "dim = {dim}\n{thick}memory_limit = 2e6\n[[materials]]\nname = \"M\"\n{material}\
                 [[bodies]]\nname = \"b\"\nmaterial = \"M\"\npacking = \"{packing}\"\nspacing = \
                 {spacing}\nregion = {region}\n[[groups]]\nname = \"g\"\nregion = {region}\n\
                 [settings]\nstep_fraction = {sf}\n"
            )
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 96,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Well-formed files with random values: build and, if they build, start a simulation —
    /// never a panic.
    #[test]
    fn random_scene_files_never_panic(text in scene_text()) {
        if let Ok(f) = scene_file::parse(&text, "p.toml") {
            match f.build("p.toml") {
                Ok(Built::D2(s, set)) => { let _ = Simulation::new(s, set); }
                Ok(Built::D3(s, set)) => { let _ = Simulation::new(s, set); }
                Err(e) => prop_assert!(!e.to_string().is_empty()),
            }
        }
    }

    /// Random text and damaged copies of the example file: parse errors, never a panic.
    #[test]
    fn random_text_never_panics(
        junk in proptest::collection::vec(any::<u8>(), 0..400),
        cut in 0usize..BAR.len(),
        flip in 0usize..BAR.len(),
    ) {
        let text = String::from_utf8_lossy(&junk);
        let _ = scene_file::parse(&text, "junk.toml").and_then(|f| f.build("junk.toml"));
        let mut damaged = BAR.as_bytes()[..cut].to_vec();
        damaged.extend_from_slice(&BAR.as_bytes()[flip..]);
        let text = String::from_utf8_lossy(&damaged);
        let _ = scene_file::parse(&text, "damaged.toml").and_then(|f| f.build("damaged.toml"));
    }
}
