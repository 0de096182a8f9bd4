// Texture Sample vs Load (the irradiance-probe lesson): SampleLevel needs a SamplerState (4 more SGPRs) and
// UV arithmetic and goes through the filtering path; Load addresses texels directly with integer coordinates.
Texture2D<float4> probes : register(t0);
SamplerState point_clamp : register(s0);
RWStructuredBuffer<float4> result : register(u0);

cbuffer Params : register(b0)
{
    float2 inv_size;
    uint width;
};

[numthreads(64, 1, 1)]
void SampleProbes(uint3 id : SV_DispatchThreadID)
{
    uint2 texel = uint2(id.x % width, id.x / width);
    result[id.x] = probes.SampleLevel(point_clamp, (float2(texel) + 0.5) * inv_size, 0);
}

[numthreads(64, 1, 1)]
void LoadProbes(uint3 id : SV_DispatchThreadID)
{
    uint2 texel = uint2(id.x % width, id.x / width);
    result[id.x] = probes.Load(int3(texel, 0));
}
