//! Built-in species: L-systems, turtle and mesh settings, generated textures and optics.

use std::sync::Arc;

use serde::Serialize;

mod forest;

use crate::error::PlantError;
use crate::lsystem::LSystem;
use crate::mesh::{MeshParams, build_primitives};
use crate::model::{Material, PlantModel};
use crate::optics::{Falloff, Optics};
use crate::texture::{self, Palette};
use crate::turtle::{TurtleParams, interpret};

/// A built-in species recipe.
#[derive(Debug, Clone)]
pub struct SpeciesRecipe {
    /// Name, also the file stem of its `.glb`.
    pub name: &'static str,
    /// Axiom of the L-system.
    pub axiom: &'static str,
    /// Productions (see [`LSystem::add_rule`]).
    pub rules: &'static [&'static str],
    /// Derivation steps.
    pub iterations: u32,
    /// Seed for stochastic productions.
    pub seed: u64,
    /// Turtle geometry.
    pub turtle: TurtleParams,
    /// Mesh resolution.
    pub mesh: MeshParams,
    /// Which organ texture the leaves use.
    pub leaf_texture: LeafTexture,
    /// Petal colours, for flowering species.
    pub petal: Option<Palette>,
    /// Lighting parameters.
    pub optics: Optics,
}

/// The texture family of a species' leaves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LeafTexture {
    /// A broad leaf of these colours.
    Broad(Palette),
    /// A twig with this many broad leaves of these colours.
    Spray(Palette, u32),
    /// A conifer needle twig.
    Needles,
}

/// The built-in species, in a fixed order: the open-grown ones and flowers, then the
/// stand-grown forest forms.
pub fn builtin() -> Vec<SpeciesRecipe> {
    let base = TurtleParams::default();
    vec![
        SpeciesRecipe {
            name: "broadleaf",
            axiom: "!(1)FF!(0.75)A",
            rules: &[
                "A=(1)F(0.85)[^(35)L][/(120)^(35)L][/(240)^(35)L][&(36)!A]/(137.5)[&(30)!A]/(137.5)[&(40)!A]",
                "A=(0.45)F(0.85)[^(35)L][/(180)^(35)L][&(34)!A]/(180)[&(34)!A]",
            ],
            iterations: 7,
            seed: 11,
            turtle: TurtleParams {
                angle_deg: 30.0,
                step: 1.1,
                width: 0.42,
                width_decay: 0.72,
                taper: 0.96,
                leaf_size: (0.75, 0.75),
                tropism: glam::Vec3::new(0.0, 0.22, 0.0),
                ..base.clone()
            },
            mesh: MeshParams { sides: 6, min_width: 0.03, bark_repeat: 1.0 },
            leaf_texture: LeafTexture::Spray(texture::LEAF_GREEN, 7),
            petal: None,
            optics: Optics { falloff: Falloff::Sqrt, transmission: 0.22, specular: 0.25, shininess: 24.0, fit: None },
        },
        SpeciesRecipe {
            name: "conifer",
            axiom: "!(1)FT",
            rules: &[
                "T=F[&(95)!(0.25)B]/(72)[&(95)!(0.25)B]/(72)[&(95)!(0.25)B]/(72)[&(95)!(0.25)B]/(72)[&(95)!(0.25)B]/(31)!(0.93)T",
                "B=!(0.85)F(0.35)[+(50)^(20)L][-(50)^(20)L][^(40)L(0.9)][&(30)L(0.9)]B",
            ],
            iterations: 13,
            seed: 5,
            turtle: TurtleParams {
                angle_deg: 20.0,
                step: 0.7,
                width: 0.32,
                width_decay: 0.7,
                taper: 0.985,
                leaf_size: (0.7, 0.6),
                tropism: glam::Vec3::new(0.0, -0.015, 0.0),
                ..base.clone()
            },
            mesh: MeshParams { sides: 6, min_width: 0.03, bark_repeat: 1.0 },
            leaf_texture: LeafTexture::Needles,
            petal: None,
            optics: Optics {
                falloff: Falloff::Quadratic,
                transmission: 0.08,
                specular: 0.15,
                shininess: 16.0,
                fit: None,
            },
        },
        SpeciesRecipe {
            name: "bush",
            axiom: "!(1)A",
            rules: &[
                "A=(1)F(0.8)[^(30)L][/(120)^(30)L][/(240)^(30)L][&(40)!A]/(137.5)[&(34)!A]/(137.5)[&(46)!A]",
                "A=(0.5)F(0.8)[^(30)L][/(180)^(30)L][&(38)!A]/(180)[&(38)!A]",
            ],
            iterations: 5,
            seed: 3,
            turtle: TurtleParams {
                angle_deg: 30.0,
                step: 0.32,
                width: 0.07,
                width_decay: 0.72,
                taper: 0.96,
                leaf_size: (0.34, 0.34),
                tropism: glam::Vec3::new(0.0, 0.15, 0.0),
                ..base.clone()
            },
            mesh: MeshParams { sides: 5, min_width: 0.012, bark_repeat: 3.0 },
            leaf_texture: LeafTexture::Spray(texture::SHRUB_GREEN, 5),
            petal: None,
            optics: Optics {
                falloff: Falloff::Quadratic,
                transmission: 0.18,
                specular: 0.2,
                shininess: 20.0,
                fit: None,
            },
        },
        flower("poppy", texture::PETAL_RED, 21),
        flower("cornflower", texture::PETAL_BLUE, 22),
        flower("buttercup", texture::PETAL_YELLOW, 23),
    ]
    .into_iter()
    .chain(forest::forest_forms())
    .collect()
}

fn flower(name: &'static str, petal: Palette, seed: u64) -> SpeciesRecipe {
    SpeciesRecipe {
        name,
        axiom: "[&(8)S]/(137)[&(22)S]/(137)[&(15)S]/(137)[&(30)S]",
        rules: &[
            "S=(1)FF[&(55)L]/(137)FF[&(55)L]/(137)FFK",
            "S=(1)FF[&(50)L]/(137)F[&(60)L]FK",
            "K=[&(80)P]/(72)[&(80)P]/(72)[&(80)P]/(72)[&(80)P]/(72)[&(80)P]/(36)[&(50)P(0.7)]/(72)[&(50)P(0.7)]/(72)[&(50)P(0.7)]/(72)[&(50)P(0.7)]/(72)[&(50)P(0.7)]",
        ],
        iterations: 2,
        seed,
        turtle: TurtleParams {
            angle_deg: 18.0,
            step: 0.08,
            width: 0.008,
            width_decay: 0.8,
            taper: 0.95,
            leaf_size: (0.12, 0.05),
            petal_size: (0.06, 0.045),
            tropism: glam::Vec3::ZERO,
        },
        mesh: MeshParams { sides: 4, min_width: 0.0, bark_repeat: 4.0 },
        leaf_texture: LeafTexture::Broad(texture::LEAF_GREEN),
        petal: Some(petal),
        optics: Optics { falloff: Falloff::Linear, transmission: 0.3, specular: 0.3, shininess: 32.0, fit: None },
    }
}

/// Stem colour of herbaceous species.
const STEM_GREEN: Palette = Palette { base: [0.20, 0.36, 0.12], variation: [0.26, 0.42, 0.14], vein: [0.3, 0.45, 0.2] };

/// Counts of one derivation, as printed by `sylva lsystem --stats`.
#[derive(Debug, Clone, Serialize)]
pub struct DerivationStats {
    /// Length of the derived string.
    pub symbols: usize,
    /// Number of `F` drawn (branch segments).
    pub segments: usize,
    /// Leaves placed.
    pub leaves: usize,
    /// Petals placed.
    pub petals: usize,
    /// Triangles of the built mesh.
    pub triangles: usize,
    /// Bounding sphere of the built mesh.
    pub bounding_sphere: crate::model::BoundingSphere,
}

impl SpeciesRecipe {
    /// The L-system of this recipe.
    pub fn lsystem(&self) -> Result<LSystem, PlantError> {
        let mut sys = LSystem::new(self.axiom).with_seed(self.seed);
        for r in self.rules {
            sys.add_rule(r)?;
        }
        Ok(sys)
    }

    /// Derives, interprets and meshes the species with its generated textures.
    pub fn build(&self) -> Result<(PlantModel, DerivationStats), PlantError> {
        let text = self.lsystem()?.derive(self.iterations)?;
        let skeleton = interpret(&text, &self.turtle)?;
        let seed = self.seed as u32;
        let herb = self.petal.is_some();
        let stem_tex = if herb { texture::leaf(seed, STEM_GREEN) } else { texture::bark(seed) };
        let stem_tex = if herb { solid_centre(&stem_tex) } else { stem_tex };
        let leaf_tex = match self.leaf_texture {
            LeafTexture::Broad(p) => texture::leaf(seed + 1, p),
            LeafTexture::Spray(p, n) => texture::leaf_spray(seed + 1, p, n),
            LeafTexture::Needles => texture::needles(seed + 1),
        };
        let mut materials = vec![
            Material {
                name: "stem".into(),
                base_color: Arc::new(stem_tex),
                alpha_cutoff: None,
                double_sided: false,
                transmission: None,
                repeat: false,
            },
            Material {
                name: "leaf".into(),
                base_color: Arc::new(leaf_tex),
                alpha_cutoff: Some(0.5),
                double_sided: true,
                transmission: None,
                repeat: false,
            },
        ];
        if let Some(p) = self.petal {
            materials.push(Material {
                name: "petal".into(),
                base_color: Arc::new(texture::petal(seed + 2, p)),
                alpha_cutoff: Some(0.5),
                double_sided: true,
                transmission: None,
                repeat: false,
            });
        }
        let primitives = build_primitives(&skeleton, &self.mesh, [0, 1, 2]);
        let model = PlantModel { name: self.name.to_owned(), primitives, materials };
        let stats = DerivationStats {
            symbols: text.len(),
            segments: skeleton.segments.len(),
            leaves: skeleton.organs.iter().filter(|o| o.kind == crate::turtle::OrganKind::Leaf).count(),
            petals: skeleton.organs.iter().filter(|o| o.kind == crate::turtle::OrganKind::Petal).count(),
            triangles: model.triangles(),
            bounding_sphere: model.bounding_sphere(),
        };
        Ok((model, stats))
    }
}

/// A stem texture for herbs: the leaf texture's colours without its outline.
fn solid_centre(img: &image::RgbaImage) -> image::RgbaImage {
    let (w, h) = img.dimensions();
    image::RgbaImage::from_fn(w, h, |x, y| {
        let mut p = *img.get_pixel(w / 2 + (x % 4), (y % (h / 2)) + h / 4);
        p.0[3] = 255;
        p
    })
}

/// Looks a built-in species up by name.
pub fn recipe(name: &str) -> Option<SpeciesRecipe> {
    builtin().into_iter().find(|r| r.name == name)
}
