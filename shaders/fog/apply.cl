/* Volumetric fog step 4 (deferred): one trilinear fetch of the accumulated volume per pixel at the pixel's own
 * depth, then colour * transmittance + in-scattering. range = (near, far, slices, 0).
 * Default: the lighting buffer is float4 and the result stores (rgb, transmittance): the fourth channel is kept
 * (for later transparent passes), so the compiler cannot drop it. COLOR_FLOAT3: rgb only (vload3/vstore3). */
__kernel void fog_apply(__read_only image3d_t volume, sampler_t volume_sampler, __global const float *depth,
#ifdef COLOR_FLOAT3
                        __global const float *scene, __global float *fogged,
#else
                        __global const float4 *scene, __global float4 *fogged,
#endif
                        float4 range) {
    int x = get_global_id(0), y = get_global_id(1), width = get_global_size(0), height = get_global_size(1);
    int pixel = y * width + x;
    float s = sqrt(clamp((depth[pixel] - range.x) / (range.y - range.x), 0.0f, 1.0f));
    float4 uvw = (float4)((x + 0.5f) / width, (y + 0.5f) / height, s - 0.5f / range.z, 0.0f);
    float4 fog = read_imagef(volume, volume_sampler, uvw);
#ifdef COLOR_FLOAT3
    vstore3(vload3(pixel, scene) * fog.w + fog.xyz, pixel, fogged);
#else
    float4 colour = scene[pixel];
    fogged[pixel] = (float4)(colour.xyz * fog.w + fog.xyz, colour.w * fog.w);
#endif
}
