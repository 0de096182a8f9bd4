// The talk's DX9-style sampler lesson in HLSL terms. Both entry points fetch the same eight textures;
// PerTextureSamplers gives every texture its own SamplerState (as DX9 tied sampler state to the texture
// stage), SharedSampler uses one SamplerState for all. On GCN a texture is an 8-SGPR image descriptor and
// a SamplerState a 4-SGPR sampler descriptor, so per-texture samplers cost 7 x 4 more SGPRs to hold.
// Compile one with `gcnsim compile sampler_lesson.hlsl --kernel SharedSampler`.
Texture2D<float4> layers[8] : register(t0);
SamplerState per_layer[8] : register(s0);
SamplerState linear_clamp : register(s8);
RWTexture2D<float4> result : register(u0);

float2 pixel_uv(uint2 pixel)
{
    uint width, height;
    result.GetDimensions(width, height);
    return (float2(pixel) + 0.5) / float2(width, height);
}

[numthreads(8, 8, 1)]
void PerTextureSamplers(uint3 id : SV_DispatchThreadID)
{
    float2 uv = pixel_uv(id.xy);
    float4 sum = 0;
    [unroll] for (int i = 0; i < 8; ++i)
        sum += layers[i].SampleLevel(per_layer[i], uv * (i + 1), 0);
    result[id.xy] = sum * 0.125;
}

[numthreads(8, 8, 1)]
void SharedSampler(uint3 id : SV_DispatchThreadID)
{
    float2 uv = pixel_uv(id.xy);
    float4 sum = 0;
    [unroll] for (int i = 0; i < 8; ++i)
        sum += layers[i].SampleLevel(linear_clamp, uv * (i + 1), 0);
    result[id.xy] = sum * 0.125;
}
