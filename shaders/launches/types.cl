// Narrow and wide types: bytes, shorts, longs and doubles in buffers; vector loads and stores.
__kernel void types(__global const uchar* b, __global const short* h, __global const long* l,
                    __global uchar4* b4, __global long* lo, __global float4* f4, __global const float4* in4,
                    int bias)
{
    uint i = get_global_id(0);
    uchar4 q = (uchar4)(b[i], b[i] + 1, (uchar)(h[i] >> 2), (uchar)bias);
    b4[i] = q;
    lo[i] = l[i] * 3 + (long)h[i] - ((long)bias << 33);
    float4 v = in4[i];
    f4[i] = (float4)(v.w, v.z + (float)h[i], v.y * v.x, (float)(l[i] & 0xffff));
}
