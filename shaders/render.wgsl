// Instanced discs for headless frames: one instance per element, a quad of two triangles each.
// Positions arrive in pixels (origin top left); the fragment stage cuts the disc and darkens its rim.

struct View {
    size: vec2<f32>,
    pad: vec2<f32>,
}

@group(0) @binding(0) var<uniform> view: View;

struct VertexOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) local: vec2<f32>,
    @location(1) color: vec4<f32>,
    @location(2) radius_px: f32,
}

@vertex
fn vs_disc(@builtin(vertex_index) v: u32, @location(0) center: vec2<f32>, @location(1) radius: f32, @location(2) color: vec4<f32>) -> VertexOut {
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0),
    );
    let local = corners[v];
    let p = center + local * radius;
    var out: VertexOut;
    out.pos = vec4<f32>(p.x / view.size.x * 2.0 - 1.0, 1.0 - p.y / view.size.y * 2.0, 0.0, 1.0);
    out.local = local;
    out.color = color;
    out.radius_px = radius;
    return out;
}

@fragment
fn fs_disc(in: VertexOut) -> @location(0) vec4<f32> {
    let d = length(in.local);
    if d > 1.0 {
        discard;
    }
    // A rim about 1.2 px wide, so touching discs stay apart to the eye (RIM_PX and RIM_SHADE
    // of src/render/discs.rs: the CPU rasteriser draws the same rim).
    let rim = 1.0 - 1.2 / max(in.radius_px, 1.0);
    if d > rim {
        return vec4<f32>(in.color.rgb * 0.45, 1.0);
    }
    return in.color;
}
