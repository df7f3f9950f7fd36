// RwCameraClear as a scissored full-screen triangle (spec rendering §1.10): writes the clear
// colour and/or depth 1.0, ignoring blend and cull state.

struct Clear {
    color: vec4<f32>,
};

@group(0) @binding(0) var<uniform> clear: Clear;

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let x = f32(i32(i & 1u) * 4 - 1);
    let y = f32(i32(i >> 1u) * 4 - 1);
    return vec4<f32>(x, y, 1.0, 1.0);
}

@fragment
fn fs_main() -> @location(0) vec4<f32> {
    return clear.color;
}
