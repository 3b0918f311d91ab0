// Folding one transparent layer into a pixel's running sums, front to
// back (src/shade/transparency.rs has the rule and the f64 twin):
//     acc += T e clamp(I1),  T *= t,
// with the material's factors (e, t): interpolated (1 - Kt, Kt), filtered
// (1, Kt Ot). T.w drops to 0 once a layer was folded, so the resolve pass
// leaves pixels without layers exactly as the opaque pass drew them.
struct Transmit {
    vec4 e; // w: 1 for a transparent material
    vec4 t;
};

layout(std430, set = 0, binding = TRANSMIT_BINDING) readonly buffer Transmits {
    Transmit transmits[];
};

void fold_layer(inout vec4 acc, inout vec4 through, vec3 i1, uint material) {
    Transmit f = transmits[material];
    acc.rgb += through.rgb * f.e.rgb * clamp(i1, 0.0, 1.0);
    through = vec4(through.rgb * f.t.rgb, 0.0);
}
