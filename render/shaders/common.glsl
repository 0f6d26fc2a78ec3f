// Shared by every shader (prepended after #version and the stage define).
precision highp float;

const float AB_PI = 3.14159265358979;

float ab_luma(vec3 c) { return dot(c, vec3(0.2126, 0.7152, 0.0722)); }

#ifdef VERTEX
// A triangle that covers the viewport, from gl_VertexID alone (a VAO with
// no attributes is bound): uv runs 0..1 over the screen.
vec4 ab_fullscreen(out vec2 uv)
{
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    uv = p;
    return vec4(p * 2.0 - 1.0, 0.0, 1.0);
}

// Joint matrices live in a buffer texture, 4 RGBA32F texels (columns) each.
uniform samplerBuffer u_joints;

mat4 ab_joint(int i)
{
    int b = i * 4;
    return mat4(texelFetch(u_joints, b), texelFetch(u_joints, b + 1),
                texelFetch(u_joints, b + 2), texelFetch(u_joints, b + 3));
}

mat4 ab_skin(uvec4 j, vec4 w, int base)
{
    return ab_joint(base + int(j.x)) * w.x + ab_joint(base + int(j.y)) * w.y +
           ab_joint(base + int(j.z)) * w.z + ab_joint(base + int(j.w)) * w.w;
}
#endif
