// Per-pixel depth of the compute path, operation for operation as lavapipe
// (llvmpipe) evaluates a triangle's depth plane, so both paths compare the
// same f32 depths and pick the same visible triangle, z-fighting included.
// The plane (dzdx, dzdy, a0) is set up on the host exactly as llvmpipe sets
// it up (`DepthPlane::lavapipe` in src/geom/depth.rs, whose `eval` is the
// CPU twin of this file). llvmpipe evaluates
//     z = fmuladd(dzdy, y, fmuladd(dzdx, x, a0)),
// fused where the host CPU has FMA. GLSL fma() does not promise a fused
// result (llvmpipe itself lowers it to a multiply and an add), so the fused
// form is computed exactly in f64: a*b is exact there, the sum is rounded to
// odd (its exact error is known from TwoSum), and rounding that to f32 is
// then the correctly rounded fused result.
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require

float fma_f32(float a, float b, float c) {
    precise double p = double(a) * double(b);
    precise double dc = double(c);
    precise double s = p + dc;
    precise double bb = s - p;
    precise double err = (p - (s - bb)) + (dc - bb);
    if (err != 0.0lf) {
        uvec2 w = unpackDouble2x32(s);
        if ((w.x & 1u) == 0u) {
            // The odd neighbour of s on the exact value's side.
            bool grow = (err > 0.0lf) == (s > 0.0lf);
            if (grow) {
                w.x += 1u;
            } else {
                if (w.x == 0u) {
                    w.y -= 1u;
                }
                w.x -= 1u;
            }
            s = packDouble2x32(w);
        }
    }
    return float(s);
}

// flags & DEPTH_FLAG_FUSED: the host fuses (see `depth::host_fuses`).
float plane_depth(vec4 plane, int x, int y, bool fused) {
    precise float z;
    if (fused) {
        z = fma_f32(plane.y, float(y), fma_f32(plane.x, float(x), plane.z));
    } else {
        precise float t = plane.x * float(x);
        precise float u = t + plane.z;
        precise float v = plane.y * float(y);
        z = v + u;
    }
    z = z + 0.0;
    return isnan(z) ? 1.0 : clamp(z, 0.0, 1.0);
}
