// Raymarch with heavy setup: a camera basis, light and fog terms computed once per pixel stay live through a
// sphere-tracing loop over a small SDF scene. The talk's first lesson: the setup's live values, held across the
// loop, set the VGPR peak for the whole shader.
typedef struct {
    float4 eye;        // xyz position
    float4 target;     // xyz look-at point
    float4 light_dir;  // xyz, normalised
    float4 fog;        // x density, y height falloff, z max distance
} Camera;

static float scene(float3 p, float t)
{
    float sphere = length(p - (float3)(0.0f, 1.0f + 0.25f * sin(t), 0.0f)) - 1.0f;
    float3 q = fabs(p - (float3)(2.5f, 0.75f, 0.0f)) - (float3)(0.75f);
    float box = length(fmax(q, 0.0f)) + fmin(fmax(q.x, fmax(q.y, q.z)), 0.0f);
    float ground = p.y;
    return fmin(fmin(sphere, box), ground);
}

__kernel __attribute__((reqd_work_group_size(8, 8, 1)))
void raymarch(__global const Camera *restrict camera, __global float4 *restrict image, int width, int height,
              float time, int max_steps)
{
    int x = get_global_id(0), y = get_global_id(1);
    Camera cam = *camera;
    float3 forward = normalize(cam.target.xyz - cam.eye.xyz);
    float3 right = normalize(cross(forward, (float3)(0.0f, 1.0f, 0.0f)));
    float3 up = cross(right, forward);
    float2 uv = ((float2)(x, y) + 0.5f) / (float2)(width, height) * 2.0f - 1.0f;
    uv.x *= (float)width / (float)height;
    float3 dir = normalize(forward * 1.5f + right * uv.x + up * uv.y);
    float3 light = normalize(cam.light_dir.xyz);
    float3 half_vec = normalize(light - dir);
    float3 sky = mix((float3)(0.6f, 0.7f, 0.9f), (float3)(0.2f, 0.3f, 0.6f), clamp(dir.y, 0.0f, 1.0f));
    float fog_density = cam.fog.x * exp(-cam.fog.y * cam.eye.y);

    float t = 0.0f;
    float hit = 0.0f;
    for (int i = 0; i < max_steps; ++i) {
        float d = scene(cam.eye.xyz + dir * t, time);
        if (d < 0.001f * t) { hit = 1.0f; break; }
        t += d;
        if (t > cam.fog.z) break;
    }
    float3 p = cam.eye.xyz + dir * t;
    float e = 0.001f;
    float3 n = normalize((float3)(scene(p + (float3)(e, 0, 0), time) - scene(p - (float3)(e, 0, 0), time),
                                  scene(p + (float3)(0, e, 0), time) - scene(p - (float3)(0, e, 0), time),
                                  scene(p + (float3)(0, 0, e), time) - scene(p - (float3)(0, 0, e), time)));
    float diffuse = fmax(dot(n, light), 0.0f);
    float specular = pow(fmax(dot(n, half_vec), 0.0f), 32.0f);
    float3 colour = mix(sky, (float3)(0.8f, 0.7f, 0.6f) * diffuse + specular, hit);
    float fog = 1.0f - exp(-fog_density * t);
    colour = mix(colour, sky, fog);
    if (x < width && y < height)
        image[y * width + x] = (float4)(colour, t);
}
