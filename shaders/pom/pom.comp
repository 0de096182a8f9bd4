#version 450
#extension GL_EXT_control_flow_attributes : require
// Parallax occlusion mapping, GLSL compute twin of pom.cl for the Vulkan (RADV: ACO or LLVM) front end.
// The texture lesson: the height map is a real mipmapped texture read with textureLod at a level computed once
// per pixel (no gradients in the loop, no anisotropy), through one shared sampler (repeat, linear).
// Same search as pom.cl: at most 24 steps (safety guard), POM_LOOP / POM_UNROLL4 (default) / POM_UNROLL_FULL,
// distance fade. Compiled for register/ISA figures only; the PoCL run and its reference use pom.cl.
layout(local_size_x = 8, local_size_y = 8) in;

layout(set = 0, binding = 0) uniform sampler2D heights;
layout(set = 0, binding = 1) readonly buffer UvGrad { vec4 uv_grad[]; };
layout(set = 0, binding = 2) readonly buffer ViewTs { vec4 view_ts[]; };
layout(set = 0, binding = 3) writeonly buffer Texcoords { vec2 texcoords[]; };
layout(set = 0, binding = 4) writeonly buffer Shaded { vec4 shaded[]; };
layout(set = 0, binding = 5) uniform Params {
    vec4 params;      // height scale (uv), fade start m, fade end m, last mip level
    vec4 light_ts;    // light direction in tangent space, ambient
    vec4 brick_rgb;   // colour, bump strength
    vec4 mortar_rgb;
    uint width;
};

#define POM_GUARD 24
#if !defined(POM_LOOP) && !defined(POM_UNROLL_FULL)
#define POM_UNROLL4 1
#endif

float height_at(vec2 uv, float level) { return textureLod(heights, uv, level).x; }
#define GAP(i) (1.0 - height_at(uv0 + float(i) * duv, level) - float(i) * dt)

void main()
{
    uint pixel = gl_GlobalInvocationID.y * width + gl_GlobalInvocationID.x;
    vec4 g = uv_grad[pixel], v = view_ts[pixel];
    if (v.w < 0.0) {
        texcoords[pixel] = vec2(0.0);
        shaded[pixel] = vec4(0.0);
        return;
    }
    float size = float(textureSize(heights, 0).x);
    float level = clamp(floor(log2(max(g.z, g.w) * size) + 0.5), 0.0, params.w);  // once per pixel
    float fade = clamp((params.z - v.w) / (params.z - params.y), 0.0, 1.0);
    int n = 4 * int(mix(6.0, 2.0, abs(v.z)) + 0.5);
    float dt = 1.0 / float(n);
    vec2 uv0 = g.xy;
    vec2 duv = -(v.xy / v.z) * (params.x * fade) * dt;
    int hit = -1;
    float gap_prev = 0.0, gap_hit = 0.0;
    if (fade > 0.0) {
#if defined(POM_LOOP)
        for (int i = 0; i < n && i < POM_GUARD; ++i) {
            float gap = GAP(i);
            if (gap <= 0.0) { hit = i; gap_hit = gap; break; }
            gap_prev = gap;
        }
#elif defined(POM_UNROLL_FULL)
        [[unroll]] for (int i = 0; i < POM_GUARD; ++i) {
            if (hit < 0 && i < n) {
                float gap = GAP(i);
                if (gap <= 0.0) { hit = i; gap_hit = gap; } else { gap_prev = gap; }
            }
        }
#else
        for (int i = 0; i < n && i < POM_GUARD; i += 4) {
            float g0 = GAP(i), g1 = GAP(i + 1), g2 = GAP(i + 2), g3 = GAP(i + 3);  // 4 reads in flight
            int k = -1;
            if (g3 <= 0.0) k = 3;  // reverse order: the closest hit is assigned last
            if (g2 <= 0.0) k = 2;
            if (g1 <= 0.0) k = 1;
            if (g0 <= 0.0) k = 0;
            if (k >= 0) {
                hit = i + k;
                gap_hit = k == 0 ? g0 : k == 1 ? g1 : k == 2 ? g2 : g3;
                gap_prev = k == 0 ? gap_prev : k == 1 ? g0 : k == 2 ? g1 : g2;
                break;
            }
            gap_prev = g3;
        }
#endif
    }
    float steps = hit < 0 ? (fade > 0.0 ? float(min(n, POM_GUARD) - 1) : 0.0)
                : hit == 0 ? 0.0 : float(hit - 1) + gap_prev / (gap_prev - gap_hit);
    vec2 uv = uv0 + steps * duv;
    texcoords[pixel] = uv;

    float e = exp2(level) / size;
    float hx = height_at(uv + vec2(e, 0.0), level) - height_at(uv - vec2(e, 0.0), level);
    float hy = height_at(uv + vec2(0.0, e), level) - height_at(uv - vec2(0.0, e), level);
    vec3 normal = normalize(vec3(-hx * brick_rgb.w, -hy * brick_rgb.w, 1.0));
    float h = height_at(uv, level);
    vec3 albedo = mix(mortar_rgb.xyz, brick_rgb.xyz, smoothstep(0.25, 0.55, h));
    float lit = light_ts.w + max(dot(normal, light_ts.xyz), 0.0);
    shaded[pixel] = vec4(albedo * lit, steps * dt);
}
