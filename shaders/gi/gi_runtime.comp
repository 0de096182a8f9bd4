#version 450
#extension GL_EXT_samplerless_texture_functions : require
// GLSL compute version of gi_runtime (shaders/gi/gi.cl) for the texture/sampler lessons on RADV (ACO or LLVM):
// the same probe fetches, blend, reconstruction, height fade, ambient cube and AO. Not run on PoCL; compile it
// with `gcnsim compile shaders/gi/gi_runtime.comp --target ps4 [-D FETCH_LOAD=1 | -D DX9_SAMPLERS=1 | -D BASIS=6]`.
//   FETCH_LOAD   1: texelFetch of 2x2 texels + manual bilinear instead of textureLod through a sampler
//   DX9_SAMPLERS 1: every fetch has its own sampler state (9 samplers), as a DX9 port binds them
//   BASIS        4 (HL2 basis + down vector) or 6 (cubemap basis, second texture)
#ifndef BASIS
#define BASIS 4
#endif
#ifndef FETCH_LOAD
#define FETCH_LOAD 0
#endif
#ifndef DX9_SAMPLERS
#define DX9_SAMPLERS 0
#endif
#define PROBES 16
#define HOURS 8
#define SPACING_M 2.0
#define NORM_SCALE 2.0

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform texture2D pos_ao;
layout(set = 0, binding = 1) uniform texture2D normal_shadow;
layout(set = 0, binding = 2) uniform texture2D albedo;
layout(set = 0, binding = 3) uniform texture2D irr0;
layout(set = 0, binding = 4) uniform texture2D irr1;
layout(set = 0, binding = 5) uniform texture2D heights;
#if DX9_SAMPLERS
layout(set = 0, binding = 6) uniform sampler smp[9];
#define SMP(i) smp[i]
#else
layout(set = 0, binding = 6) uniform sampler smp;
#define SMP(i) smp
#endif
layout(set = 0, binding = 7) uniform Cube { vec4 cube[6]; };
layout(set = 0, binding = 8) writeonly buffer Lit { vec4 lit[]; };
layout(set = 0, binding = 9) writeonly buffer Bounce { vec4 bounce[]; };
layout(push_constant) uniform Frame {
    vec4 light;      // weather light colour (rgb) x intensity (w)
    vec4 sun;        // direction to the sun
    vec4 blend;      // hour 0, hour 1, fraction
    vec4 inv_size;   // 1 / (width, height) of the irradiance atlas (xy) and of the probe-height image (zw)
    ivec2 screen;
    float sector_m;
};

#if FETCH_LOAD
vec4 fetch(texture2D tex, sampler s, ivec2 base, vec2 uv)
{
    vec2 f0 = floor(uv);
    vec2 f = uv - f0;
    ivec2 i0 = ivec2(f0), i1 = min(i0 + 1, PROBES - 1);
    vec4 a = texelFetch(tex, base + ivec2(i0.x, i0.y), 0), b = texelFetch(tex, base + ivec2(i1.x, i0.y), 0);
    vec4 c = texelFetch(tex, base + ivec2(i0.x, i1.y), 0), d = texelFetch(tex, base + ivec2(i1.x, i1.y), 0);
    vec4 top = a + (b - a) * f.x, bottom = c + (d - c) * f.x;
    return top + (bottom - top) * f.y;
}
#define FETCH(tex, s, base, uv) fetch(tex, s, base, uv)
#else
// unnormalised texel coordinates -> normalised for textureLod; texel centres at +0.5
#define FETCH_SIZED(tex, s, base, uv, inv) textureLod(sampler2D(tex, s), (vec2(base) + (uv) + 0.5) * (inv), 0.0)
#define FETCH(tex, s, base, uv) FETCH_SIZED(tex, s, base, uv, inv_size.xy)
#endif

float reconstruct(vec4 e0, vec4 e1, vec3 n)
{
#if BASIS == 4
    const vec3 b0 = vec3(0.81649658, 0.0, 0.57735027), b1 = vec3(-0.40824829, 0.70710678, 0.57735027);
    const vec3 b2 = vec3(-0.40824829, -0.70710678, 0.57735027), b3 = vec3(0.0, 0.0, -1.0);
    vec4 w = max(vec4(dot(b0, n), dot(b1, n), dot(b2, n), dot(b3, n)), 0.0);
    float ws = w.x + w.y + w.z + w.w;
    return ws > 0.0 ? dot(e0, w) / ws : 0.0;
#else
    vec3 n2 = n * n;
    return (n.x > 0.0 ? e0.x : e0.y) * n2.x + (n.y > 0.0 ? e0.z : e0.w) * n2.y + (n.z > 0.0 ? e1.x : e1.y) * n2.z;
#endif
}

float colour(int c, ivec2 tex, ivec2 hours, vec2 uv, vec3 n, sampler sa, sampler sb, sampler sc, sampler sd)
{
    ivec2 b0 = tex + ivec2(c * PROBES, hours.x * PROBES), b1 = tex + ivec2(c * PROBES, hours.y * PROBES);
    vec4 k0 = mix(FETCH(irr0, sa, b0, uv), FETCH(irr0, sb, b1, uv), blend.z);
#if BASIS == 6
    vec4 k1 = mix(FETCH(irr1, sc, b0, uv), FETCH(irr1, sd, b1, uv), blend.z);
#else
    vec4 k1 = vec4(0.0);
#endif
    return reconstruct(k0, k1, n);
}

void main()
{
    ivec2 px = ivec2(gl_GlobalInvocationID.xy);
    if (px.x >= screen.x || px.y >= screen.y)
        return;
    int idx = px.y * screen.x + px.x;
    vec4 pa = texelFetch(pos_ao, px, 0), ns = texelFetch(normal_shadow, px, 0);
    vec3 alb = texelFetch(albedo, px, 0).xyz, n = ns.xyz;
    if (n == vec3(0.0)) {
        lit[idx] = vec4(alb, 1.0);
        bounce[idx] = vec4(0.0);
        return;
    }
    ivec2 sector = ivec2(floor(pa.xy / sector_m));
    vec2 uv = clamp((pa.xy - vec2(sector) * sector_m) / SPACING_M - 0.5, 0.0, float(PROBES - 1));
    ivec2 tex = ivec2(sector.x * 3 * PROBES, sector.y * HOURS * PROBES), hours = ivec2(blend.xy);
    vec3 e = vec3(colour(0, tex, hours, uv, n, SMP(0), SMP(1), SMP(6), SMP(7)),
                  colour(1, tex, hours, uv, n, SMP(2), SMP(3), SMP(6), SMP(7)),
                  colour(2, tex, hours, uv, n, SMP(4), SMP(5), SMP(6), SMP(7)));
#if FETCH_LOAD
    float probe_h = FETCH(heights, SMP(8), sector * PROBES, uv).x;
#else
    float probe_h = FETCH_SIZED(heights, SMP(8), sector * PROBES, uv, inv_size.zw).x;
#endif
    float fade = clamp(1.0 - (abs(pa.z - probe_h) - 2.0) / 4.0, 0.0, 1.0);
    vec3 gi = e * (light.xyz * (light.w / NORM_SCALE)) * fade;
    vec3 n2 = n * n;
    vec3 sky = cube[n.x > 0.0 ? 0 : 1].xyz * n2.x + cube[n.y > 0.0 ? 2 : 3].xyz * n2.y
             + cube[n.z > 0.0 ? 4 : 5].xyz * n2.z;
    vec3 direct = light.xyz * (light.w * max(dot(n, sun.xyz), 0.0) * ns.w);
    lit[idx] = vec4(alb * (direct + (gi + sky) * pa.w), 1.0);
    bounce[idx] = vec4(gi, fade);
}
