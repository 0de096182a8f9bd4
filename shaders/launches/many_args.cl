// More than 1 KiB of by-value arguments: kernel-argument loads beyond the 8-bit SMRD dword offset of GFX6
// (clang puts the offset in an SGPR or a literal) and the 20-bit byte offset of GFX8.
__kernel void many_args(__global float* out, float16 a0, float16 a1, float16 a2, float16 a3, float16 a4, float16 a5, float16 a6, float16 a7, float16 a8, float16 a9, float16 a10, float16 a11, float16 a12, float16 a13, float16 a14, float16 a15, float16 a16, float16 a17, float16 a18, float16 a19)
{
    out[get_global_id(0)] = a0.s0 + a1.s1 + a2.s2 + a3.s3 + a4.s4 + a5.s5 + a6.s6 + a7.s7 + a8.s8 + a9.s9 + a10.sa + a11.sb + a12.sc + a13.sd + a14.se + a15.sf + a16.s0 + a17.s1 + a18.s2 + a19.s3 + (float)get_global_id(0);
}
