//! The plants of ABOP Fig. 1.24 a–f: the derivation matches symbol counts computed
//! independently (by iterating the rules' count matrix), and the turtle draws them flat.

use std::collections::BTreeMap;

use sylva_plants::lsystem::LSystem;
use sylva_plants::turtle::{TurtleParams, interpret};

struct Fig {
    name: &'static str,
    axiom: &'static str,
    rules: &'static [(char, &'static str)],
    n: u32,
    angle: f32,
}

const FIGS: [Fig; 6] = [
    Fig { name: "a", axiom: "F", rules: &[('F', "F[+F]F[-F]F")], n: 5, angle: 25.7 },
    Fig { name: "b", axiom: "F", rules: &[('F', "F[+F]F[-F][F]")], n: 5, angle: 20.0 },
    Fig { name: "c", axiom: "F", rules: &[('F', "FF-[-F+F+F]+[+F-F-F]")], n: 4, angle: 22.5 },
    Fig { name: "d", axiom: "X", rules: &[('X', "F[+X]F[-X]+X"), ('F', "FF")], n: 7, angle: 20.0 },
    Fig { name: "e", axiom: "X", rules: &[('X', "F[+X][-X]FX"), ('F', "FF")], n: 7, angle: 25.7 },
    Fig { name: "f", axiom: "X", rules: &[('X', "F-[[X]+X]+F[+FX]-X"), ('F', "FF")], n: 5, angle: 22.5 },
];

fn count(s: &str) -> BTreeMap<char, u64> {
    let mut m = BTreeMap::new();
    for c in s.chars() {
        *m.entry(c).or_insert(0) += 1;
    }
    m
}

/// Symbol counts after n steps by iterating the successor count matrix.
fn predicted(fig: &Fig) -> BTreeMap<char, u64> {
    let mut counts = count(fig.axiom);
    for _ in 0..fig.n {
        let mut next = BTreeMap::new();
        for (&c, &k) in &counts {
            let succ = fig.rules.iter().find(|(p, _)| *p == c).map(|(_, s)| *s);
            match succ {
                Some(s) => {
                    for (d, j) in count(s) {
                        *next.entry(d).or_insert(0) += j * k;
                    }
                }
                None => *next.entry(c).or_insert(0) += k,
            }
        }
        counts = next;
    }
    counts
}

#[test]
fn figure_1_24_derivations() {
    for fig in &FIGS {
        let mut sys = LSystem::new(fig.axiom);
        for (p, s) in fig.rules {
            sys.add_rule(&format!("{p}={s}")).unwrap();
        }
        let text = sys.derive(fig.n).unwrap();
        assert_eq!(count(&text), predicted(fig), "fig 1.24{}", fig.name);
        let sk = interpret(&text, &TurtleParams { angle_deg: fig.angle, ..Default::default() }).unwrap();
        let f = predicted(fig).get(&'F').copied().unwrap_or(0) as usize;
        assert_eq!(sk.segments.len(), f, "fig 1.24{}", fig.name);
        // Only + and − turn: the plant lies in the turtle's starting plane (z = 0) and grows up.
        assert!(sk.segments.iter().all(|s| s.end.z.abs() < 1e-3), "fig 1.24{} leaves the plane", fig.name);
        let top = sk.segments.iter().map(|s| s.end.y).fold(0.0f32, f32::max);
        assert!(top > 0.0);
    }
}

#[test]
fn figure_1_24a_first_step_is_the_rule() {
    let sys = LSystem::new("F").with_rule("F=F[+F]F[-F]F").unwrap();
    assert_eq!(sys.derive(1).unwrap(), "F[+F]F[-F]F");
    assert_eq!(sys.derive(2).unwrap().len(), 61);
    let d = LSystem::new("X").with_rule("X=F[+X]F[-X]+X").unwrap().with_rule("F=FF").unwrap();
    assert_eq!(d.derive(2).unwrap(), "FF[+F[+X]F[-X]+X]FF[-F[+X]F[-X]+X]+F[+X]F[-X]+X");
}
