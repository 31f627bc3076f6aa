// HDR to display: automatic exposure from the frame's log-average luminance (smoothed over
// the last EXPOSURE_WINDOW frames) or a fixed one, then the ACES filmic fit. Needs model.wgsl
// and fullscreen.wgsl before it.

@group(0) @binding(0) var hdr_texture: texture_2d<f32>;
// [exposure, frames measured (EXPOSURE_WINDOW + the ring's head once full), key, fixed
// exposure (> 0 to use it), the last EXPOSURE_WINDOW frames' log target exposures (a ring)]
@group(0) @binding(1) var<storage, read_write> exposure_state: array<f32, 20>;

// Frames the exposure remembers: a finite window, so that frame i's exposure depends on
// frames i − 15 … i only and a shard of a walk warmed up over 15 frames matches a whole run
// (tonemap.rs: `exposure_from_window`, its CPU twin).
const EXPOSURE_WINDOW: u32 = 16u;
// Weight of each older frame against the next newer one (the adaptation's pace).
const EXPOSURE_DECAY: f32 = 0.85;

const GRID_X: u32 = 64u;
const GRID_Y: u32 = 36u;
var<workgroup> partial: array<f32, 256>;

@compute @workgroup_size(256)
fn cs_exposure(@builtin(local_invocation_index) li: u32) {
    let dims = textureDimensions(hdr_texture);
    var sum = 0.0;
    for (var k = li; k < GRID_X * GRID_Y; k += 256u) {
        let p = vec2<u32>(((k % GRID_X) * 2u + 1u) * dims.x / (2u * GRID_X), ((k / GRID_X) * 2u + 1u) * dims.y / (2u * GRID_Y));
        let c = textureLoad(hdr_texture, p, 0).rgb;
        var l = dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
        if (!(l > 1e-4)) { l = 1e-4; }
        sum += log(min(l, 1e4));
    }
    partial[li] = sum;
    workgroupBarrier();
    for (var s = 128u; s > 0u; s = s >> 1u) {
        if (li < s) { partial[li] += partial[li + s]; }
        workgroupBarrier();
    }
    if (li == 0u) {
        let avg = exp(partial[0] / f32(GRID_X * GRID_Y));
        let target_e = clamp(exposure_state[2] / avg, 0.01, 100.0);
        if (exposure_state[3] > 0.0) {
            exposure_state[0] = exposure_state[3];
            return;
        }
        let n = u32(exposure_state[1]);
        exposure_state[4u + n % EXPOSURE_WINDOW] = log(target_e);
        let m = min(n + 1u, EXPOSURE_WINDOW);
        var sum = 0.0;
        var weights = 0.0;
        var w = 1.0;
        for (var k = 0u; k < m; k++) {
            sum += w * exposure_state[4u + (n + EXPOSURE_WINDOW - k) % EXPOSURE_WINDOW];
            weights += w;
            w *= EXPOSURE_DECAY;
        }
        exposure_state[0] = exp(sum / weights);
        let next = n + 1u;
        exposure_state[1] = f32(select(next, EXPOSURE_WINDOW + next % EXPOSURE_WINDOW, next >= EXPOSURE_WINDOW));
    }
}

@group(0) @binding(0) var tm_texture: texture_2d<f32>;
@group(0) @binding(1) var<storage, read> tm_exposure: array<f32, 4>;

@fragment
fn fs_tonemap(in: FullscreenOut) -> @location(0) vec4<f32> {
    let c = textureLoad(tm_texture, vec2<i32>(in.clip.xy), 0).rgb * tm_exposure[0];
    return vec4<f32>(aces_tonemap(c), 1.0);
}
