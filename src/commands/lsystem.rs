//! `sylva lsystem`: derive an L-system, interpret it with the turtle, print its counts.

use anyhow::{Context, Result};
use sylva_plants::lsystem::LSystem;
use sylva_plants::mesh::{MeshParams, build_primitives};
use sylva_plants::turtle::{OrganKind, TurtleParams, interpret};

/// Arguments of `sylva lsystem`.
#[derive(clap::Args)]
pub struct LsystemArgs {
    /// Start string.
    #[arg(long)]
    pub axiom: String,
    /// Production `A=successor` (repeatable; `A=(p)successor` for stochastic rules).
    #[arg(long = "rule")]
    pub rules: Vec<String>,
    /// Derivation steps.
    #[arg(long, default_value_t = 1)]
    pub iterations: u32,
    /// Turning angle in degrees.
    #[arg(long, default_value_t = 25.7)]
    pub angle: f32,
    /// Seed for stochastic rules.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print the counts as JSON (the default output).
    #[arg(long)]
    pub stats: bool,
    /// Also print the derived string.
    #[arg(long)]
    pub print: bool,
}

/// Runs `sylva lsystem`: derives, interprets and prints the counts as JSON.
pub fn lsystem(a: &LsystemArgs) -> Result<()> {
    let mut sys = LSystem::new(&a.axiom).with_seed(a.seed);
    for r in &a.rules {
        sys.add_rule(r).with_context(|| "--rule".to_string())?;
    }
    let text = sys.derive(a.iterations)?;
    let params = TurtleParams { angle_deg: a.angle, ..Default::default() };
    let sk = interpret(&text, &params)?;
    let prims = build_primitives(&sk, &MeshParams::default(), [0, 1, 2]);
    let triangles: usize = prims.iter().map(|p| p.triangles()).sum();
    let sphere = sylva_plants::BoundingSphere::from_points(prims.iter().flat_map(|p| p.positions.iter()));
    let mut out = serde_json::json!({
        "symbols": text.chars().count(),
        "segments": sk.segments.len(),
        "leaves": sk.organs.iter().filter(|o| o.kind == OrganKind::Leaf).count(),
        "petals": sk.organs.iter().filter(|o| o.kind == OrganKind::Petal).count(),
        "triangles": triangles,
        "bounding_sphere": { "center": sphere.center, "radius": sphere.radius, "diameter": sphere.diameter() },
    });
    if a.print {
        out["string"] = serde_json::Value::String(text);
    }
    crate::outln!("{}", serde_json::to_string_pretty(&out)?)?;
    Ok(())
}
