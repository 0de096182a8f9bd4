/* Improved Perlin noise (Perlin 2002), one octave, about [-1, 1]. `perm` holds a permutation of 0..255 twice
 * (512 entries), so indices never wrap. effects/scene.py perlin3() is the numpy twin used by the references. */
#ifndef GCNSIM_COMMON_NOISE_H
#define GCNSIM_COMMON_NOISE_H

static inline float noise_fade(float t) { return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f); }

static inline float noise_grad(int hash, float x, float y, float z) {
    int h = hash & 15;
    float u = h < 8 ? x : y;
    float v = h < 4 ? y : ((h == 12 || h == 14) ? x : z);
    return ((h & 1) ? -u : u) + ((h & 2) ? -v : v);
}

static inline float perlin3(float3 p, __global const int *perm) {
    float3 f = floor(p);
    int X = (int)f.x & 255, Y = (int)f.y & 255, Z = (int)f.z & 255;
    float3 r = p - f;
    float u = noise_fade(r.x), v = noise_fade(r.y), w = noise_fade(r.z);
    int a = perm[X] + Y, b = perm[X + 1] + Y;
    int aa = perm[a] + Z, ab = perm[a + 1] + Z, ba = perm[b] + Z, bb = perm[b + 1] + Z;
    float x1 = mix(noise_grad(perm[aa], r.x, r.y, r.z), noise_grad(perm[ba], r.x - 1.0f, r.y, r.z), u);
    float x2 = mix(noise_grad(perm[ab], r.x, r.y - 1.0f, r.z), noise_grad(perm[bb], r.x - 1.0f, r.y - 1.0f, r.z), u);
    float x3 = mix(noise_grad(perm[aa + 1], r.x, r.y, r.z - 1.0f),
                   noise_grad(perm[ba + 1], r.x - 1.0f, r.y, r.z - 1.0f), u);
    float x4 = mix(noise_grad(perm[ab + 1], r.x, r.y - 1.0f, r.z - 1.0f),
                   noise_grad(perm[bb + 1], r.x - 1.0f, r.y - 1.0f, r.z - 1.0f), u);
    return mix(mix(x1, x2, v), mix(x3, x4, v), w);
}

#endif
