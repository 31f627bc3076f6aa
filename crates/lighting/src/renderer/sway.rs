//! What the wind's motion bounds, from the plants themselves: how fast a map's casters'
//! crowns move (a cached shadow map's life, `shadow_wind`) and how far any plant may move
//! from its sphere (culling's margin). Each plant is taken as the shaders see it: height to
//! its sphere's top, crown its sphere's diameter, stem its model's base diameter times its
//! scale and stem factor, its model's horizontal reach times its scale and crown width.

use glam::{Vec2, Vec3};
use sylva_population::{FrameDraws, Transform, Wind, WorldSphere};

use super::Renderer;
use crate::species_gpu::SwayForm;
use crate::wind::{PlantSway, crown_speed, displacement};

/// A plant as the wind's bounds take it, and how far out its branches reach (m).
fn plant_of(t: &Transform, sphere: &WorldSphere, form: &SwayForm) -> (PlantSway, f32) {
    let [_, _, crown_width, stem] = t.shape.factors();
    let plant = PlantSway {
        base: Vec3::ZERO,
        world: Vec2::ZERO,
        height: (sphere.center.y + sphere.radius - t.position.y).max(0.05),
        stem: form.stem * t.scale * stem,
        crown: 2.0 * sphere.radius,
    };
    (plant, form.reach * t.scale * crown_width.max(1.0))
}

/// The fastest any of a map's casters' crowns moves in `wind` (m/s, [`crown_speed`]), with
/// their species' `forms`. Far cells' merged points and the terrain do not move.
pub(crate) fn casters_sway(wind: &Wind, casters: &FrameDraws, forms: &[SwayForm]) -> f32 {
    if wind.is_calm() {
        return 0.0;
    }
    let mut fastest = 0.0f32;
    for (draws, form) in casters.species.iter().zip(forms) {
        for r in sylva_population::Representation::ALL {
            for inst in draws.list(r) {
                let (plant, reach) = plant_of(&inst.transform, &inst.sphere, form);
                fastest = fastest.max(crown_speed(wind, &plant, reach));
            }
        }
    }
    fastest
}

impl Renderer {
    /// The farthest (m) the wind moves any part of any of `plants` (species index, placement,
    /// sphere) from where it stands in calm air ([`displacement`]): the margin culling
    /// widens the view by, so a crown leaning into the frame is drawn. 0 in calm air.
    pub fn sway_reach<'a>(
        &self,
        wind: &Wind,
        plants: impl Iterator<Item = (usize, &'a Transform, &'a WorldSphere)>,
    ) -> f32 {
        if wind.is_calm() {
            return 0.0;
        }
        let mut farthest = 0.0f32;
        for (s, t, sphere) in plants {
            let Some(sp) = self.species.get(s) else { continue };
            let (plant, reach) = plant_of(t, sphere, &sp.sway);
            farthest = farthest.max(displacement(wind, &plant, reach));
        }
        farthest
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A map's bound is its fastest caster's: a thick broadleaf's crown moves less than a
    /// slender one's of the same height and reach, the fastest of a set counts, calm air
    /// moves nothing.
    #[test]
    fn a_maps_sway_is_its_fastest_casters() {
        use sylva_population::{Instance, Shape, SpeciesDraws};
        let tree = |x: f32, stem: f32| {
            let t = Transform {
                position: Vec3::new(x, 0.0, 0.0),
                yaw: 0.0,
                scale: 1.0,
                shape: Shape::new(1.0, 1.0, 1.0, stem),
            };
            Instance::full(t, WorldSphere { center: Vec3::new(x, 6.0, 0.0), radius: 6.5 })
        };
        let forms = [SwayForm { stem: 0.5, reach: 5.0 }];
        let set = |trees: Vec<Instance>| FrameDraws {
            species: vec![SpeciesDraws { polygons: trees, ..Default::default() }],
            ..Default::default()
        };
        let wind = Wind::new(6.0, 240.0).unwrap();
        let thick = casters_sway(&wind, &set(vec![tree(0.0, 1.0)]), &forms);
        let slender = casters_sway(&wind, &set(vec![tree(0.0, 0.4)]), &forms);
        let both = casters_sway(&wind, &set(vec![tree(0.0, 1.0), tree(9.0, 0.4)]), &forms);
        assert!(0.0 < thick && thick < slender, "{thick} {slender}");
        assert_eq!(both, slender);
        assert_eq!(casters_sway(&Wind::CALM, &set(vec![tree(0.0, 0.4)]), &forms), 0.0);
        assert_eq!(casters_sway(&wind, &FrameDraws::default(), &forms), 0.0);
    }
}
