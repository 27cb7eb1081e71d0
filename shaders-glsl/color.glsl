// Tonemapping curves: HDR linear colour in, display-referred linear colour in 0..1 out (the
// sRGB target encodes it).
#ifndef COAL_COLOR_GLSL
#define COAL_COLOR_GLSL

#define TONEMAP_ACES 0
#define TONEMAP_AGX 1
#define TONEMAP_REINHARD 2
#define TONEMAP_NONE 3

// Krzysztof Narkowicz's fit of the ACES filmic curve (2015), on linear sRGB.
vec3 tonemap_aces(vec3 x) {
    const float a = 2.51, b = 0.03, c = 2.43, d = 0.59, e = 0.14;
    return clamp((x * (a * x + b)) / (x * (c * x + d) + e), 0.0, 1.0);
}

// AgX (Troy Sobotka), with the 6th-order polynomial fit of its log-encoded sigmoid by
// Benjamin Wrensch (2023); default "base" look.
vec3 agx_contrast(vec3 x) {
    vec3 x2 = x * x;
    vec3 x4 = x2 * x2;
    return 15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x - 0.00232;
}

vec3 tonemap_agx(vec3 color) {
    const mat3 inset = mat3(0.842479062253094, 0.0423282422610123, 0.0423756549057051,
                            0.0784335999999992, 0.878468636469772, 0.0784336,
                            0.0792237451477643, 0.0791661274605434, 0.879142973793104);
    const mat3 outset = mat3(1.19687900512017, -0.0528968517574562, -0.0529716355144438,
                             -0.0980208811401368, 1.15190312990417, -0.0980434501171241,
                             -0.0990297440797205, -0.0989611768448433, 1.15107367264116);
    const float min_ev = -12.47393, max_ev = 4.026069;
    vec3 x = inset * max(color, vec3(1e-10));
    x = clamp((log2(x) - min_ev) / (max_ev - min_ev), 0.0, 1.0);
    x = agx_contrast(x);
    x = outset * x;
    // The curve's output is display-encoded (gamma 2.2): back to linear for the sRGB target.
    return pow(clamp(x, 0.0, 1.0), vec3(2.2));
}

vec3 tonemap(vec3 hdr, int curve) {
    // NaN and Inf never reach a pixel: treat them as black and as the brightest white.
    hdr = mix(hdr, vec3(0.0), isnan(hdr));
    hdr = clamp(hdr, vec3(0.0), vec3(65504.0));
    if (curve == TONEMAP_ACES) return tonemap_aces(hdr);
    if (curve == TONEMAP_AGX) return tonemap_agx(hdr);
    if (curve == TONEMAP_REINHARD) return hdr / (1.0 + hdr);
    return clamp(hdr, 0.0, 1.0);
}

#endif
