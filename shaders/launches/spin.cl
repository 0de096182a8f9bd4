// A data-dependent search loop without an iteration guard (the talk's POM loop got a 24-iteration guard because
// a bad tangent frame hung the driver). With spin.toml the searched value never occurs: the waves run away and
// `gcnsim simulate ... --max-instructions N` stops them with a report naming the loop.
__kernel void spin(__global const int* values, __global int* found, int wanted, int n)
{
    int i = get_global_id(0) % n;
    while (values[i] != wanted)
        i = (i + 1) % n;
    found[get_global_id(0)] = i;
}
