//! The integer hash every ground blade and tile is made from, shared bit for bit with
//! `shaders/grass_select.wgsl`.

/// PCG hash (Jarzynski & Olano, "Hash functions for GPU rendering", 2020): one round of a
/// PCG step and its output permutation; the WGSL twin is `pcg` in `grass_select.wgsl`.
pub fn pcg(v: u32) -> u32 {
    let state = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// A hash's top 24 bits as a float in [0, 1): exact in f32 on both sides.
pub fn unit(h: u32) -> f32 {
    (h >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// The seed of tile (ix, iz) of a scene seeded `seed`.
pub fn tile_seed(seed: u32, ix: i32, iz: i32) -> u32 {
    pcg(seed ^ pcg((ix as u32) ^ pcg(iz as u32).wrapping_add(0x68bc_21eb)))
}
