"""GLSL 330 sources: one vertex shader for static (world-space) and moving geoms, a lit
fragment shader (directional light, shadow map with hardware 2x2 PCF, ambient, floor grid,
distance fade), and a depth-only fragment shader for the shadow passes.

Moving geoms read their pose from ``u_poses``: an RGBA32F texture, one row per geom slot,
three texels holding the rows of the 3x4 world-from-geom matrix (``#define DYNAMIC``).
With ``#define CUT``, geometry on or beyond any of ``u_cuts`` (planes n.x + w = 0, n
pointing into the room) is clipped away, except floor-grid surfaces: that hides the walls
between the camera and the room (a dollhouse view) whatever mesh they belong to. It uses
clip distances rather than ``discard`` so that early depth tests stay on (llvmpipe).
"""
from __future__ import annotations

VERTEX = """
in vec3 in_pos;
in vec3 in_normal;
in vec3 in_color;
in float in_aux;  // static: surface kind (0 plain, 1 floor grid); dynamic: pose slot
uniform mat4 u_view_proj;
uniform mat4 u_shadow_vp;  // shadow passes: the light's view-projection of this map
uniform mat4 u_light_vp;  // lit pass: static shadow map's light view-projection
uniform mat4 u_light_vp_dyn;  // lit pass: moving geoms' shadow map (a tight box around them)
uniform float u_normal_offset;  // metres: static lookups pushed along the normal (acne)
uniform float u_normal_offset_dyn;
#ifdef DYNAMIC
uniform sampler2D u_poses;
#endif
#ifdef CUT
uniform vec4 u_cuts[8];
uniform int u_n_cuts;
out float gl_ClipDistance[8];
#endif
out vec3 v_world;
out vec3 v_normal;
out vec3 v_color;
out float v_kind;
out vec3 v_light;
out vec3 v_light_dyn;
void main() {
    vec3 p = in_pos;
    vec3 n = in_normal;
    float kind = in_aux;
#ifdef DYNAMIC
    int slot = int(in_aux + 0.5);
    vec4 r0 = texelFetch(u_poses, ivec2(0, slot), 0);
    vec4 r1 = texelFetch(u_poses, ivec2(1, slot), 0);
    vec4 r2 = texelFetch(u_poses, ivec2(2, slot), 0);
    vec4 h = vec4(in_pos, 1.0);
    p = vec3(dot(r0, h), dot(r1, h), dot(r2, h));
    n = vec3(dot(r0.xyz, in_normal), dot(r1.xyz, in_normal), dot(r2.xyz, in_normal));
    kind = 0.0;
#endif
#ifdef CUT
    for (int i = 0; i < 8; ++i) {
        bool cut = i < u_n_cuts && kind < 0.5;
        gl_ClipDistance[i] = cut ? dot(u_cuts[i].xyz, p) + u_cuts[i].w - 0.02 : 1.0;
    }
#endif
    v_world = p;
    v_normal = n;
    v_color = in_color;
    v_kind = kind;
#ifdef SHADOW
    gl_Position = u_shadow_vp * vec4(p, 1.0);
#else
    // Orthographic light: w == 1, so the lookups interpolate linearly.
    v_light = (u_light_vp * vec4(p + n * u_normal_offset, 1.0)).xyz * 0.5 + 0.5;
    v_light_dyn = (u_light_vp_dyn * vec4(p + n * u_normal_offset_dyn, 1.0)).xyz * 0.5 + 0.5;
    gl_Position = u_view_proj * vec4(p, 1.0);
#endif
}
"""

FRAGMENT_LIT = """
in vec3 v_world;
in vec3 v_normal;
in vec3 v_color;
in float v_kind;
in vec3 v_light;
in vec3 v_light_dyn;
uniform sampler2DShadow u_shadow_static;
uniform sampler2DShadow u_shadow_dynamic;
uniform vec3 u_light_dir;  // unit, the direction light travels
uniform vec3 u_eye;
uniform vec3 u_background;
uniform float u_ambient;
uniform float u_diffuse;
uniform float u_fade_start;  // metres from the eye where far surfaces start fading
uniform float u_fade_end;
out vec4 f_color;

float inside(vec3 c) {
    return float(all(greaterThanEqual(c, vec3(0.0))) && all(lessThanEqual(c, vec3(1.0))));
}

float lit_fraction(vec3 c, vec3 d) {
    float s = inside(c) > 0.5 ? texture(u_shadow_static, c) : 1.0;
    float m = inside(d) > 0.5 ? texture(u_shadow_dynamic, d) : 1.0;
    return min(s, m);
}

void main() {
    // Kept cheap on purpose: on llvmpipe every instruction here costs ~300k times a frame.
    vec3 n = normalize(gl_FrontFacing ? v_normal : -v_normal);
    float ndl = max(dot(n, -u_light_dir), 0.0);
    float shade = ndl > 0.0 ? lit_fraction(v_light, v_light_dyn) : 0.0;
    vec3 base = v_color;
    float fade = 0.0;
    if (v_kind > 0.5) {
        // 1 m grid lines, anti-aliased by the screen-space derivative of the position.
        vec2 w = fwidth(v_world.xy);
        vec2 g = abs(fract(v_world.xy + 0.5) - 0.5) / max(w * 1.2, vec2(1e-5));
        float line = 1.0 - clamp(min(g.x, g.y), 0.0, 1.0);
        base = mix(base, base * 0.55, line);
        // Only planes reach far: fade them into the background before the far clip.
        fade = smoothstep(u_fade_start, u_fade_end, distance(u_eye, v_world));
    }
    // Hemisphere ambient (surfaces facing up get more) plus the shadowed directional light.
    vec3 color = base * (u_ambient * (0.7 + 0.3 * n.z) + u_diffuse * ndl * shade);
    f_color = vec4(mix(color, u_background, fade), 1.0);
}
"""

FRAGMENT_DEPTH = """
void main() {
}
"""


def source(body: str, *defines: str) -> str:
    """A complete shader: the version line, ``#define``s, then ``body``."""
    return "#version 330\n" + "".join(f"#define {d}\n" for d in defines) + body
