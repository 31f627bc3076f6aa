//! Bracketed L-systems after Prusinkiewicz & Lindenmayer, "The Algorithmic Beauty of Plants"
//! (ABOP): string rewriting with deterministic and seeded stochastic rules.

use rand::Rng;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

use crate::error::PlantError;

/// Longest string a derivation may produce; keeps a user's rule set from exhausting memory.
pub const MAX_SYMBOLS: usize = 20_000_000;

/// One successor of a rule with its probability weight (1.0 for deterministic rules).
#[derive(Debug, Clone, PartialEq)]
pub struct Successor {
    /// Replacement string.
    pub text: String,
    /// Relative weight; the weights of one predecessor need not sum to 1.
    pub weight: f64,
}

/// All successors of one predecessor symbol.
#[derive(Debug, Clone, PartialEq)]
pub struct Rule {
    /// The symbol this rule rewrites.
    pub predecessor: char,
    /// One successor means a deterministic rule; several are picked at random by weight.
    pub successors: Vec<Successor>,
}

/// An L-system: axiom, productions and the seed for stochastic choices.
#[derive(Debug, Clone, PartialEq)]
pub struct LSystem {
    /// The start string.
    pub axiom: String,
    /// Productions, at most one [`Rule`] per predecessor.
    pub rules: Vec<Rule>,
    /// Seed for stochastic rules; derivation is deterministic for a fixed seed.
    pub seed: u64,
}

impl LSystem {
    /// An L-system with no rules yet.
    pub fn new(axiom: &str) -> Self {
        Self { axiom: axiom.to_owned(), rules: Vec::new(), seed: 0 }
    }

    /// Adds a production written as `A=successor` or, stochastic, `A=(0.33)successor`.
    /// Several productions for the same predecessor make it stochastic.
    pub fn with_rule(mut self, text: &str) -> Result<Self, PlantError> {
        self.add_rule(text)?;
        Ok(self)
    }

    /// Sets the seed for stochastic productions.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Parses and adds one production (see [`LSystem::with_rule`]).
    pub fn add_rule(&mut self, text: &str) -> Result<(), PlantError> {
        let bad = |why: &str| PlantError::Rule { rule: text.to_owned(), why: why.to_owned() };
        let (lhs, rhs) = text.split_once('=').ok_or_else(|| bad("expected `A=successor`"))?;
        let lhs = lhs.trim();
        let mut chars = lhs.chars();
        let predecessor = match (chars.next(), chars.next()) {
            (Some(c), None) => c,
            _ => return Err(bad("the predecessor must be exactly one symbol")),
        };
        let rhs = rhs.trim();
        let (weight, succ) = if let Some(rest) = rhs.strip_prefix('(') {
            let (w, s) = rest.split_once(')').ok_or_else(|| bad("unclosed `(` in probability"))?;
            let w: f64 = w.trim().parse().map_err(|_| bad("probability is not a number"))?;
            if !(w.is_finite() && w > 0.0) {
                return Err(bad("probability must be a positive finite number"));
            }
            (w, s)
        } else {
            (1.0, rhs)
        };
        check_brackets(succ).map_err(|why| bad(&why))?;
        let successor = Successor { text: succ.to_owned(), weight };
        match self.rules.iter_mut().find(|r| r.predecessor == predecessor) {
            Some(rule) => rule.successors.push(successor),
            None => self.rules.push(Rule { predecessor, successors: vec![successor] }),
        }
        Ok(())
    }

    /// Rewrites the axiom `iterations` times. Fails if the string would pass [`MAX_SYMBOLS`].
    pub fn derive(&self, iterations: u32) -> Result<String, PlantError> {
        check_brackets(&self.axiom).map_err(|why| PlantError::Axiom { axiom: self.axiom.clone(), why })?;
        let mut table: [Option<&Rule>; 128] = [None; 128];
        let mut others: Vec<&Rule> = Vec::new();
        for rule in &self.rules {
            match table.get_mut(rule.predecessor as usize) {
                Some(slot) => *slot = Some(rule),
                None => others.push(rule),
            }
        }
        let mut rng = Pcg64Mcg::seed_from_u64(self.seed);
        let mut current = self.axiom.clone();
        for _ in 0..iterations {
            let mut next = String::with_capacity(current.len() * 2);
            for c in current.chars() {
                let rule = table
                    .get(c as usize)
                    .copied()
                    .flatten()
                    .or_else(|| others.iter().copied().find(|r| r.predecessor == c));
                match rule {
                    Some(rule) => next.push_str(pick(rule, &mut rng)),
                    None => next.push(c),
                }
                if next.len() > MAX_SYMBOLS {
                    return Err(PlantError::TooLarge { what: "L-system string", limit: MAX_SYMBOLS });
                }
            }
            current = next;
        }
        Ok(current)
    }
}

fn pick<'a>(rule: &'a Rule, rng: &mut Pcg64Mcg) -> &'a str {
    if rule.successors.len() == 1 {
        return &rule.successors[0].text;
    }
    let total: f64 = rule.successors.iter().map(|s| s.weight).sum();
    let mut x = rng.random::<f64>() * total;
    for s in &rule.successors {
        if x < s.weight {
            return &s.text;
        }
        x -= s.weight;
    }
    &rule.successors[rule.successors.len() - 1].text
}

fn check_brackets(s: &str) -> Result<(), String> {
    let mut depth = 0i64;
    for c in s.chars() {
        match c {
            '[' => depth += 1,
            ']' => {
                depth -= 1;
                if depth < 0 {
                    return Err("`]` without a matching `[`".into());
                }
            }
            _ => {}
        }
    }
    if depth != 0 {
        return Err("unbalanced brackets".into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_derivation_matches_abop_1_24a_counts() {
        let sys = LSystem::new("F").with_rule("F=F[+F]F[-F]F").unwrap();
        let s = sys.derive(5).unwrap();
        // F(n) = 5^n; every rewrite of F adds 6 non-F symbols.
        let f = 5usize.pow(5);
        let non_f: usize = (0..5).map(|k| 6 * 5usize.pow(k)).sum();
        assert_eq!(s.chars().filter(|&c| c == 'F').count(), f);
        assert_eq!(s.len(), f + non_f);
    }

    #[test]
    fn stochastic_rules_are_seeded() {
        let make = |seed| {
            LSystem::new("F")
                .with_rule("F=(1)F[+F]F")
                .unwrap()
                .with_rule("F=(1)F[-F]F")
                .unwrap()
                .with_rule("F=(1)F")
                .unwrap()
                .with_seed(seed)
                .derive(5)
                .unwrap()
        };
        assert_eq!(make(7), make(7));
        assert_ne!(make(7), make(8));
    }

    #[test]
    fn bad_rules_are_rejected() {
        assert!(LSystem::new("F").with_rule("F").is_err());
        assert!(LSystem::new("F").with_rule("FF=F").is_err());
        assert!(LSystem::new("F").with_rule("F=F[").is_err());
        assert!(LSystem::new("F").with_rule("F=(nan)F").is_err());
        assert!(LSystem::new("F").with_rule("F=(-1)F").is_err());
    }

    #[test]
    fn runaway_growth_is_capped() {
        let sys = LSystem::new("F").with_rule("F=FFFFFFFFFF").unwrap();
        assert!(matches!(sys.derive(9), Err(PlantError::TooLarge { .. })));
    }
}
