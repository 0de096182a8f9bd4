#version 450
// A raymarch loop with heavy setup: many values computed before the loop stay live through it (the talk's
// "the worst spot of the shader sets occupancy for all of it"), so VGPRs, not ALU work, set the occupancy.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform Camera { mat4 inv_view_proj; vec4 eye; vec4 light[8]; vec4 fog; } cam;
layout(set = 0, binding = 1, rgba16f) uniform writeonly image2D result;
layout(set = 0, binding = 2) uniform sampler3D density;

void main()
{
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    vec2 uv = (vec2(pixel) + 0.5) / vec2(imageSize(result));
    vec4 far = cam.inv_view_proj * vec4(uv * 2.0 - 1.0, 1.0, 1.0);
    vec3 dir = normalize(far.xyz / far.w - cam.eye.xyz);
    // Setup: per-light terms that the loop reuses every step (live across the whole loop).
    vec3 to_light[8];
    float phase[8];
    for (int l = 0; l < 8; ++l) {
        to_light[l] = normalize(cam.light[l].xyz - cam.eye.xyz);
        phase[l] = 0.25 + 0.75 * dot(dir, to_light[l]) * cam.light[l].w;
    }
    vec3 pos = cam.eye.xyz;
    vec3 scatter = vec3(0.0);
    float transmittance = 1.0;
    for (int step = 0; step < 64 && transmittance > 0.01; ++step) {
        float d = textureLod(density, pos * cam.fog.x, 0.0).x;
        vec3 lit = vec3(0.0);
        for (int l = 0; l < 8; ++l)
            lit += phase[l] * max(dot(to_light[l], dir), 0.0) * cam.light[l].rgb;
        scatter += transmittance * d * lit;
        transmittance *= exp(-d * cam.fog.y);
        pos += dir * cam.fog.z;
    }
    imageStore(result, pixel, vec4(scatter, transmittance));
}
