// rw-render's default atomic / world-sector pipeline (spec rendering §2-§4): RenderWare's
// per-vertex lighting and colour equation in world space, texture stage, alpha test and fog.
// `/*SHADE*/` is replaced by `@interpolate(flat)` for rwSHADEMODEFLAT.

struct Frame {
    view: mat4x4<f32>,
    fog: vec4<f32>,        // type (0 off, 1 linear, 2 exp, 3 exp2), fog plane, far, density
    fog_color: vec4<f32>,
    model: vec4<u32>,      // lighting model: 0 reference, 1 D3D fixed function, 2 OpenGL
};

struct Light {
    pos_type: vec4<f32>,
    dir_radius: vec4<f32>,
    color_cos: vec4<f32>,
};

struct Draw {
    clip: mat4x4<f32>,
    world: mat4x4<f32>,
    normal: mat4x4<f32>,
    material: vec4<f32>,
    surface: vec4<f32>,
    ambient: vec4<f32>,
    flags: vec4<u32>,      // bits, alpha func (0 off), alpha ref, light count
    uv0: vec4<f32>,
    uv1: vec4<f32>,
    border: vec4<f32>,
    border_axes: vec4<u32>,
    lights: array<Light, 8>,
    fx: vec4<u32>,         // MatFX: mode (0 normal, 1 env), UV set, fog colour (0 frame, 1 black, 2 white), env × dest alpha
    env_x: vec4<f32>,      // env frame right, w = coefficient
    env_y: vec4<f32>,      // env frame up
    fx_pad: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;
@group(1) @binding(0) var<uniform> draw: Draw;
@group(2) @binding(0) var tex: texture_2d<f32>;
@group(2) @binding(1) var samp: sampler;

struct VIn {
    @location(0) pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
    @location(3) uv: vec2<f32>,
    @location(4) uv2: vec2<f32>,
};

struct VOut {
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) /*SHADE*/ color: vec4<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) depth: f32,
};

const LIT: u32 = 1u;
const PRELIT: u32 = 2u;
const MODULATE: u32 = 4u;
const TEXTURED: u32 = 8u;
const NORMALS: u32 = 16u;
const PS2_ORDER: u32 = 32u;

fn attenuation(d: f32, r: f32) -> f32 {
    let model = frame.model.x;
    let q = d / r;
    if model == 1u {
        if d > r {
            return 0.0;
        }
        return 1.0 / (1.0 + 5.0 * q * q);
    }
    if model == 2u {
        return 1.0 / (1.0 + 5.0 * q * q);
    }
    return max(0.0, 1.0 - q);
}

fn light_term(l: Light, v: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    let t = u32(l.pos_type.w + 0.5);
    let c = l.color_cos.rgb;
    if t == 1u {
        return c * max(0.0, dot(n, -l.dir_radius.xyz));
    }
    let r = l.dir_radius.w;
    let lv = l.pos_type.xyz - v;
    let d = length(lv);
    if r <= 0.0 || d <= 0.0 {
        return vec3<f32>(0.0);
    }
    let ln = lv / d;
    var s = 1.0;
    if t == 0x81u || t == 0x82u {
        let cos_a = dot(-ln, l.dir_radius.xyz);
        let cos_t = l.color_cos.w;
        let inside = cos_a >= cos_t;
        if t == 0x82u && frame.model.x == 2u {
            s = select(0.0, pow(max(cos_a, 0.0), 5.0), inside);
        } else if t == 0x82u && (1.0 - cos_t) >= 0.001 {
            s = max(0.0, (cos_a - cos_t) / (1.0 - cos_t));
        } else {
            s = select(0.0, 1.0, inside);
        }
    }
    return c * (max(0.0, dot(n, ln)) * attenuation(d, r) * s);
}

@vertex
fn vs_main(in: VIn) -> VOut {
    var out: VOut;
    let p = vec4<f32>(in.pos, 1.0);
    out.clip = draw.clip * p;
    let wp = (draw.world * p).xyz;
    out.depth = (frame.view * vec4<f32>(wp, 1.0)).z;
    let f = draw.flags.x;
    let m = select(vec4<f32>(1.0), draw.material, (f & MODULATE) != 0u);
    let prelit = (f & PRELIT) != 0u;
    if (f & LIT) != 0u {
        let p0 = select(vec4<f32>(0.0, 0.0, 0.0, 1.0), in.color, prelit);
        var n = vec3<f32>(0.0);
        if (f & NORMALS) != 0u {
            let tn = (draw.normal * vec4<f32>(in.normal, 0.0)).xyz;
            let len2 = dot(tn, tn);
            if len2 > 0.0 {
                n = tn * inverseSqrt(len2);
            }
        }
        var d = vec3<f32>(0.0);
        let count = min(draw.flags.w, 8u);
        for (var i = 0u; i < count; i = i + 1u) {
            d = d + light_term(draw.lights[i], wp, n);
        }
        let sum = p0.rgb + draw.surface.x * draw.ambient.rgb + draw.surface.y * d;
        var rgb: vec3<f32>;
        if (f & PS2_ORDER) != 0u {
            rgb = clamp(sum, vec3<f32>(0.0), vec3<f32>(1.0)) * m.rgb;
        } else {
            rgb = clamp(m.rgb * sum, vec3<f32>(0.0), vec3<f32>(1.0));
        }
        out.color = vec4<f32>(rgb, m.a * p0.a);
    } else {
        let p1 = select(vec4<f32>(1.0), in.color, prelit);
        out.color = m * p1;
    }
    let uvw = vec3<f32>(select(in.uv, in.uv2, draw.fx.y == 1u), 1.0);
    out.uv = vec2<f32>(dot(draw.uv0.xyz, uvw), dot(draw.uv1.xyz, uvw));
    if draw.fx.x == 1u {
        // MatFX env pass (spec ch22-23 §3.1.1): n' = the normal in the env frame's axes,
        // u = 0.5·(1 + n'.x), v = 0.5 − 0.5·n'.y; lighting off, colour (1, 1, 1, coef).
        var n = vec3<f32>(0.0);
        if (f & NORMALS) != 0u {
            let tn = (draw.normal * vec4<f32>(in.normal, 0.0)).xyz;
            let len2 = dot(tn, tn);
            if len2 > 0.0 {
                n = tn * inverseSqrt(len2);
            }
        }
        out.uv = vec2<f32>(0.5 * (1.0 + dot(n, draw.env_x.xyz)), 0.5 - 0.5 * dot(n, draw.env_y.xyz));
        let k = draw.env_x.w;
        out.color = select(vec4<f32>(1.0, 1.0, 1.0, k), vec4<f32>(k, k, k, 1.0), draw.fx.w != 0u);
    }
    return out;
}

fn alpha_pass(func: u32, a: f32, r: f32) -> bool {
    switch func {
        case 1u: { return false; }
        case 2u: { return a < r; }
        case 3u: { return a == r; }
        case 4u: { return a <= r; }
        case 5u: { return a > r; }
        case 6u: { return a != r; }
        case 7u: { return a >= r; }
        default: { return true; }
    }
}

@fragment
fn fs_main(in: VOut) -> @location(0) vec4<f32> {
    var t = textureSample(tex, samp, in.uv);
    if draw.border_axes.x != 0u && (in.uv.x < 0.0 || in.uv.x > 1.0) {
        t = draw.border;
    }
    if draw.border_axes.y != 0u && (in.uv.y < 0.0 || in.uv.y > 1.0) {
        t = draw.border;
    }
    var c = in.color;
    if (draw.flags.x & TEXTURED) != 0u {
        c = c * t;
    }
    let func = draw.flags.y;
    if func != 0u {
        let a8 = round(clamp(c.a, 0.0, 1.0) * 255.0);
        if !alpha_pass(func, a8, f32(draw.flags.z)) {
            discard;
        }
    }
    let fog_type = u32(frame.fog.x + 0.5);
    if fog_type != 0u {
        let z = in.depth;
        let fog_plane = frame.fog.y;
        let far = frame.fog.z;
        let density = frame.fog.w;
        var k = 1.0;
        if fog_type == 1u {
            if far <= fog_plane {
                k = select(0.0, 1.0, z < far);
            } else {
                k = clamp((far - z) / (far - fog_plane), 0.0, 1.0);
            }
        } else if fog_type == 2u {
            k = exp(-density * z);
        } else {
            let e = density * z;
            k = exp(-(e * e));
        }
        var fog_rgb = frame.fog_color.rgb;
        if draw.fx.z == 1u {
            fog_rgb = vec3<f32>(0.0);
        } else if draw.fx.z == 2u {
            fog_rgb = vec3<f32>(1.0);
        }
        c = vec4<f32>(k * c.rgb + (1.0 - k) * fog_rgb, c.a);
    }
    return c;
}
