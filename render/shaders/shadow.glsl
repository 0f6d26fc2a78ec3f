// Depth from the sun for the shadow map.
uniform mat4 u_viewproj;
uniform int u_base;

#ifdef VERTEX
layout(location = 0) in vec3 a_pos;
layout(location = 3) in uvec4 a_joint;
layout(location = 4) in vec4 a_weight;
void main()
{
    gl_Position = u_viewproj * (ab_skin(a_joint, a_weight, u_base) * vec4(a_pos, 1.0));
}
#endif

#ifdef FRAGMENT
void main() {}
#endif
