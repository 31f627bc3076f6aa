//! Property tests: scene files built from random field values, and random
//! command-line values, never panic or abort — they load or they fail with an error.

use proptest::prelude::*;
use sylva_scene::load_scene_file;

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f32>().prop_map(|v| format!("{v:?}")),
        (-1.0e4f32..1.0e4).prop_map(|v| format!("{v:?}")),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e38".to_string()),
        Just("-0.0".to_string()),
        Just("\"text\"".to_string()),
        Just("[1.0, 2.0, 3.0]".to_string()),
        Just("[]".to_string()),
    ]
}

fn count() -> impl Strategy<Value = String> {
    prop_oneof![
        (0u64..400).prop_map(|v| v.to_string()),
        Just("4000000000".to_string()),
        Just("-1".to_string()),
        Just("1.5".to_string()),
        Just("18446744073709551615".to_string()),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn scene_files_never_panic(
        plants in count(), size in number(), relief in number(), cells in number(),
        az in number(), el in number(), density in number(), s0 in number(), s1 in number(),
        eye in number(), kx in number(), kz in number(), falloff in "(linear|sqrt|cubic|)",
        builtin in "(bush|poppy|baobab|)",
    ) {
        let text = format!(
            "plants = {plants}\n[terrain]\nsize = {size}\nrelief = {relief}\n[cells]\nsize = {cells}\n\
             [sun]\nazimuth = {az}\nelevation = {el}\n[[species]]\nbuiltin = \"{builtin}\"\ndensity = {density}\n\
             scale = [{s0}, {s1}]\nfalloff = \"{falloff}\"\n[camera]\neye_height = {eye}\nkeys = [[{kx}, {kz}]]\n"
        );
        let dir = std::env::temp_dir().join(format!("sylva-prop-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("scene.toml");
        std::fs::write(&p, &text).unwrap();
        // Ok or Err; a panic fails the property.
        let _ = load_scene_file(&p);
    }

    #[test]
    fn command_line_values_never_panic(a in any::<f32>(), b in any::<f32>(), c in any::<f32>(), s in ".{0,40}") {
        for text in [format!("{a},{b},{c}"), format!("{a},{b}"), s.clone()] {
            let _ = sylva::cli::parse_vec3_arg(&text);
            let _ = sylva::cli::parse_pair_arg(&text);
            let _ = sylva_lighting::model::Effects::parse(&text);
        }
        let _ = sylva::cli::check_fov(a, "--fov");
        let _ = sylva::cli::check_sun((a, b), "--sun");
    }
}

/// The binary with random camera values: exit 0 or 2, never a crash.
#[test]
fn cull_with_random_cameras_exits_0_or_2() {
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig { cases: 16, ..ProptestConfig::default() });
    let json = std::env::temp_dir().join(format!("sylva-prop-cull-{}.json", std::process::id()));
    runner
        .run(
            &(
                prop_oneof![any::<f32>(), 1.0f32..170.0],
                -200.0f32..200.0,
                prop_oneof![any::<f32>(), 0.3f32..4.0],
                0.0f32..400.0,
            ),
            |(fov, x, aspect, far)| {
                let out = std::process::Command::new(env!("CARGO_BIN_EXE_sylva"))
                    .args(["cull", "--plants", "40"])
                    .arg(format!("--eye={x},1.7,5"))
                    .args(["--target", "0,1,0", "--fov", &fov.to_string(), "--aspect", &aspect.to_string()])
                    .args(["--far", &far.to_string(), "--json"])
                    .arg(&json)
                    .output()
                    .unwrap();
                let code = out.status.code();
                prop_assert!(
                    code == Some(0) || code == Some(2),
                    "exit {code:?}: {}",
                    String::from_utf8_lossy(&out.stderr)
                );
                Ok(())
            },
        )
        .unwrap();
    let _ = std::fs::remove_file(&json);
}
