//! The shadow passes: depth from the sun into one square map a cascade (the layers of one
//! texture), terrain and plants (full polygons, mixed plants' stems, LOD points and lines as
//! sun-facing quads). Alpha-masked parts discard outside their texture's outline, so leaves
//! cast leaf-shaped shadows.

use super::points::PointsPass;
use super::{
    Geometry, PolygonPipeline, SHADOW_BIAS, begin_depth_pass, depth_state, draw_part, draw_part_at, polygon_pipeline,
};
use crate::instances::TERRAIN;
use crate::layouts::{BindLayouts, FrameBindings};
use crate::settings::FrameStats;
use crate::shaders;
use crate::targets::DEPTH_FORMAT;

/// The cascades' shadow maps and the pipelines that write them.
pub(crate) struct ShadowPass {
    /// Every cascade's map, as the lighting passes sample them.
    pub(crate) view: wgpu::TextureView,
    /// One cascade's map each, as its shadow pass draws it.
    layers: Vec<wgpu::TextureView>,
    pub(crate) size: u32,
    opaque: wgpu::RenderPipeline,
    masked: wgpu::RenderPipeline,
}

impl ShadowPass {
    /// `cascades` maps of `size`² texels (clamped to 16..the adapter's limit).
    pub(crate) fn new(device: &wgpu::Device, layouts: &BindLayouts, size: u32, cascades: u32) -> Self {
        let size = size.clamp(16, device.limits().max_texture_dimension_2d);
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow maps"),
            size: wgpu::Extent3d { width: size, height: size, depth_or_array_layers: cascades },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let module = shaders::SHADOW.module(device);
        let layout = layouts.pipeline(device, "shadow", false, Some(&layouts.material));
        let pipeline = |masked: bool, label: &str| {
            let p = PolygonPipeline {
                label,
                layout: &layout,
                module: &module,
                vertex: "vs_shadow",
                // Both faces cast: leaves are cards and stems may be seen from inside the map.
                cull: None,
                depth: depth_state(true, wgpu::CompareFunction::Less, SHADOW_BIAS),
                fragment: masked.then_some(("fs_shadow_masked", &[][..])),
                multisample: Default::default(),
            };
            polygon_pipeline(device, p)
        };
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let layers = (0..cascades)
            .map(|k| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: k,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        Self { view, layers, size, opaque: pipeline(false, "shadow opaque"), masked: pipeline(true, "shadow masked") }
    }

    /// Records cascade `k`'s pass: clears its layer and draws its casters (slot `slot` of
    /// this frame's caster runs, the terrain's copies at `terrain_bases`) into the `texels`
    /// (width, height) at the layer's first texel (the whole layer, or a tight map's part
    /// of it).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn record(
        &self,
        enc: &mut wgpu::CommandEncoder,
        (k, slot, texels): (usize, usize, glam::UVec2),
        terrain_bases: &[i32],
        frame: &FrameBindings,
        (geometry, points): (&Geometry, &PointsPass),
        timestamps: Option<wgpu::RenderPassTimestampWrites>,
        stats: &mut FrameStats,
    ) {
        let mut pass = begin_depth_pass(enc, "shadow", &self.layers[k], timestamps);
        let part = texels.clamp(glam::UVec2::ONE, glam::UVec2::splat(self.size)).as_vec2();
        pass.set_viewport(0.0, 0.0, part.x, part.y, 0.0, 1.0);
        pass.set_bind_group(0, &frame.cascades[k].1, &[]);
        let g = geometry;
        draw_part_at(&mut pass, &self.opaque, (g.terrain, terrain_bases), g.instances, TERRAIN, stats);
        stats.shadow_triangles += u64::from(g.terrain.index_count / 3) * terrain_bases.len() as u64;
        for (sp, runs) in g.species.iter().zip(g.runs) {
            let run = runs.casters[slot];
            if run.count > 0 {
                for part in &sp.parts {
                    let pipe = if part.masked { &self.masked } else { &self.opaque };
                    draw_part(&mut pass, pipe, part, g.instances, run, stats);
                }
                stats.shadow_instances += run.count;
                stats.shadow_triangles += sp.triangles * run.count;
            }
        }
        for (sp, runs) in g.species.iter().zip(g.runs) {
            let run = runs.mixed_casters[slot];
            if run.count > 0 {
                for part in sp.stems() {
                    draw_part(&mut pass, &self.opaque, part, g.instances, run, stats);
                    stats.shadow_triangles += part.triangles() * run.count;
                }
            }
        }
        points.record_shadow(&mut pass, slot, stats);
    }
}
