//! The frame uniform of one frame: camera and jitter, sun and sky in the HDR path's
//! proportions, shadow-map lookup constants, and the sky's SH projection (cached per sky).

use glam::Vec3;
use sylva_population::right_up;

use super::Renderer;
use super::ShadowPlan;
use crate::atmosphere::gpu::ViewKey;
use crate::atmosphere::light::{SUN_ABOVE_AIR, sky_sh, sun_colour};
use crate::cascades::MAX_CASCADES;
use crate::gpu::Gpu;
use crate::gpu_types::FrameUniform;
use crate::settings::FrameSettings;
use crate::sky::{Sh9, SkyModel};

/// Sun and sky scale of the HDR path (relative to the 8-bit path's display-referred values,
/// which keep both at 1): a clear-sky sun gives about eight times the sky's light.
const HDR_SUN: f32 = 5.0;
/// Sky scale of the HDR path (see [`HDR_SUN`]).
const HDR_SKY: f32 = 1.6;
/// Normal offset of the shadow lookup, in shadow-map texels: enough to clear the acne of a
/// surface at a grazing sun without detaching contact shadows.
const SHADOW_NORMAL_OFFSET_TEXELS: f32 = 1.5;
/// Widest PCF kernel radius the shader loops over (a (2r + 1)² kernel).
const MAX_PCF_RADIUS: u32 = 4;
/// Linear colour of the ground seen from below the horizon in the sky model (a meadow's
/// mean albedo): what the SH projection bounces up into crown undersides.
const SKY_GROUND_COLOR: Vec3 = Vec3::new(0.11, 0.14, 0.06);
/// Share of the sun's colour in the sky's glow around it.
const SUN_GLOW: f32 = 0.6;
/// The default `sky_scale`: with the atmosphere the SH light is the sky's own at it.
const ANALYTIC_SKY_SCALE: f32 = 0.65;
/// Camera altitudes the atmosphere's tables are remade for (km): a walker's ups and downs
/// change the sky by far less than this.
const ALTITUDE_STEP_KM: f32 = 0.05;

impl Renderer {
    /// Colours the ground cover (blades, lines and sward) for the season: a linear factor
    /// on their own colours (1, 1, 1: the covers as defined).
    pub fn set_ground_season(&mut self, factor: [f32; 3]) {
        self.ground_season = factor;
    }

    /// Replaces the terrain's cover tint map (the same size as the scene's; the season's
    /// leaf litter under the crowns).
    pub fn update_cover_tint(&self, gpu: &Gpu, img: &image::RgbaImage) {
        let s = self.cover_tint.size();
        if (s.width, s.height) == img.dimensions() {
            crate::textures::rewrite(&gpu.queue, &self.cover_tint, img, None);
        }
    }

    /// The frame uniform for these settings.
    pub(super) fn frame_uniform(
        &mut self,
        settings: &FrameSettings,
        plan: &ShadowPlan,
        shadows: bool,
        atmosphere: Option<ViewKey>,
    ) -> FrameUniform {
        let cam = settings.camera;
        let jitter = self.taa.as_ref().map_or(glam::Mat4::IDENTITY, |t| t.jitter_matrix(self.targets.size()));
        let view_proj = jitter * cam.projection() * cam.view_rotation();
        let mut effects = settings.effects;
        effects.shadows &= shadows;
        let l = settings.to_sun.normalize_or(Vec3::Y);
        let (cam_right, cam_up) = right_up(cam.forward());
        let (light_right, light_up) = right_up(-l);
        let (sun_k, sky_k) = if self.tonemap.is_some() { (HDR_SUN, HDR_SKY) } else { (1.0, 1.0) };
        let n = plan.cascades.len().min(MAX_CASCADES);
        let mut cascades = [glam::Mat4::ZERO.to_cols_array_2d(); MAX_CASCADES];
        let (mut cascade_far, mut cascade_offset) = ([0.0f32; MAX_CASCADES], [0.0f32; MAX_CASCADES]);
        let (mut cascade_extent, mut cascade_extent_y) = ([1.0f32; MAX_CASCADES], [1.0f32; MAX_CASCADES]);
        for (k, c) in plan.cascades.iter().take(n).enumerate() {
            cascades[k] = c.fit.view_proj_rel.to_cols_array_2d();
            cascade_far[k] = c.far;
            cascade_offset[k] = c.fit.texel_world * SHADOW_NORMAL_OFFSET_TEXELS;
            let extent = c.texels.min(glam::UVec2::splat(self.shadow.size)).as_vec2() / self.shadow.size.max(1) as f32;
            (cascade_extent[k], cascade_extent_y[k]) = (extent.x, extent.y);
        }
        // With the atmosphere: the sun's transmitted colour, its SH sky, and the sky at the
        // sun's scale (the HDR path's sky factor is for the analytic sky).
        let (sun_color, sh, sh_scale, atmosphere) = match atmosphere {
            Some(key) => {
                let (sun, sh) = self.atmosphere_light(key);
                let gain = std::f32::consts::PI * SUN_ABOVE_AIR as f32 * sun_k;
                let air = [gain, key.altitude_km, key.reach_km * 1000.0, key.air.mie_g as f32];
                (sun, sh, settings.sky_scale / ANALYTIC_SKY_SCALE * sun_k, air)
            }
            None => (settings.sun_color, self.sky_sh(settings), settings.sky_scale * sky_k, [0.0; 4]),
        };
        let mut wind = crate::wind::WindState::new(settings.wind, settings.time).rows(cam.eye);
        // The time TAA's history was drawn at, from which the wind's motion is taken (the
        // frame's own where there is none: no motion).
        wind[1][3] = self.taa.as_ref().and_then(|t| t.prev_time()).unwrap_or(settings.time);
        FrameUniform {
            view_proj: view_proj.to_cols_array_2d(),
            light_view_proj: cascades[0],
            inv_view_proj: view_proj.inverse().to_cols_array_2d(),
            cascades,
            cascade_far,
            cascade_offset,
            cascade_extent,
            cascade_extent_y,
            to_sun: l.to_array(),
            cascade_overlap: self.cascades.overlap,
            sun_color: (sun_color * sun_k).to_array(),
            shadow_texel: 1.0 / self.shadow.size as f32,
            ambient: (settings.ambient * sky_k).to_array(),
            fog_density: settings.fog_density.max(0.0),
            sky_zenith: (settings.sky_zenith * sky_k).to_array(),
            sh_scale,
            sky_horizon: (settings.sky_horizon * sky_k).to_array(),
            effects: effects.bits(),
            pcf_radius: settings.pcf_radius.min(MAX_PCF_RADIUS),
            view: settings.view as u32,
            cascade_count: n as u32,
            _pad0: 0,
            cam_right: cam_right.to_array(),
            pixel_angle: 2.0 * (cam.fov_y_deg.to_radians() * 0.5).tan() / self.targets.size().1 as f32,
            cam_up: cam_up.to_array(),
            mip_bias: self.taa.as_ref().map_or(0.0, |_| crate::passes::taa::MIP_BIAS),
            cam_forward: cam.forward().to_array(),
            _pad1: 0.0,
            light_right: light_right.to_array(),
            _pad2: 0.0,
            light_up: light_up.to_array(),
            _pad3: 0.0,
            sh: sh.c.map(|c| c.extend(0.0).to_array()),
            cover_map: self.cover_map(cam.eye),
            sward_band: [0.0; 4],
            sward: self.seasoned_sward(),
            atmosphere,
            ground_season: [self.ground_season[0], self.ground_season[1], self.ground_season[2], 0.0],
            wind: wind[0],
            wind_clock: wind[1],
        }
    }

    /// The sward's rows with their base and tip colours in the season's colours, as far as
    /// each cover follows them (its shape row's z).
    fn seasoned_sward(&self) -> [[f32; 4]; 48] {
        let mut rows = self.sward;
        for cover in rows.chunks_exact_mut(3) {
            let w = cover[2][2];
            for row in &mut cover[..2] {
                for (c, f) in row.iter_mut().zip(self.ground_season) {
                    *c *= 1.0 + (f - 1.0) * w;
                }
            }
        }
        rows
    }

    /// Camera-relative (x, z) → the cover tint map's uv (zero without a ground cover).
    fn cover_map(&self, eye: Vec3) -> [f32; 4] {
        let Some((lo, hi)) = self.cover_bounds else { return [0.0; 4] };
        let scale = [1.0 / (hi[0] - lo[0]).max(1e-3), 1.0 / (hi[1] - lo[1]).max(1e-3)];
        [scale[0], scale[1], (eye.x - lo[0]) * scale[0], (eye.z - lo[1]) * scale[1]]
    }

    /// The SH projection of the analytic sky for these settings (cached per sky).
    fn sky_sh(&mut self, s: &FrameSettings) -> Sh9 {
        let sky = SkyModel {
            zenith: s.sky_zenith,
            horizon: s.sky_horizon,
            ground: SKY_GROUND_COLOR,
            to_sun: s.to_sun,
            glow: s.sun_color * SUN_GLOW,
        };
        if let Some((k, sh)) = &self.sky_cache
            && *k == sky
        {
            return *sh;
        }
        let sh = sky.sh();
        self.sky_cache = Some((sky, sh));
        sh
    }

    /// Brings the atmosphere's tables up to this frame's sun and camera (when the frame has
    /// an atmosphere): the key the frame uniform's light is taken from.
    pub(super) fn update_atmosphere(&mut self, gpu: &Gpu, settings: &FrameSettings) -> Option<ViewKey> {
        let air = settings.atmosphere?;
        let cam = settings.camera;
        let altitude_km = ((cam.eye.y.max(0.0) / 1000.0) / ALTITUDE_STEP_KM).round() * ALTITUDE_STEP_KM;
        let reach_km = (cam.far / 100.0).ceil().max(1.0) / 10.0;
        let key = ViewKey { air, to_sun: settings.to_sun.normalize_or(Vec3::Y), altitude_km, reach_km };
        let mut enc = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("atmosphere") });
        if self.atmosphere.update(gpu, &mut enc, key) {
            gpu.queue.submit([enc.finish()]);
        }
        Some(key)
    }

    /// The sun's colour and the SH sky of the atmosphere's key (cached per key).
    fn atmosphere_light(&mut self, key: ViewKey) -> (Vec3, Sh9) {
        if let Some((k, sun, sh)) = &self.atmosphere_light
            && *k == key
        {
            return (*sun, *sh);
        }
        let Some(tables) = self.atmosphere.cpu().cloned() else { return (Vec3::ZERO, Sh9 { c: [Vec3::ZERO; 9] }) };
        let (h, l) = (f64::from(key.altitude_km), key.to_sun.as_dvec3());
        let (sun, sh) = (sun_colour(&tables, h, l.y), sky_sh(&tables, h, l));
        self.atmosphere_light = Some((key, sun, sh));
        (sun, sh)
    }
}
