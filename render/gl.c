#include "render/gl.h"

#include <GL/osmesa.h>
#include <stdio.h>
#include <string.h>

#include "core/arena.h"
#include "core/embedded.h"

bool ab_gl_init(ab_gl *g, ab_err *err)
{
    memset(g, 0, sizeof *g);
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           0,
                           OSMESA_PROFILE,
                           OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION,
                           3,
                           OSMESA_CONTEXT_MINOR_VERSION,
                           3,
                           0};
    OSMesaContext ctx = OSMesaCreateContextAttribs(attribs, NULL);
    if (!ctx)
        return ab_err_set(err, AB_E_FAILED, NULL, 0, 0,
                          "OSMesa could not create an OpenGL 3.3 core context");
    if (!OSMesaMakeCurrent(ctx, g->dummy, GL_UNSIGNED_BYTE, 1, 1)) {
        OSMesaDestroyContext(ctx);
        return ab_err_set(err, AB_E_FAILED, NULL, 0, 0, "OSMesa could not make its context current");
    }
    g->ctx = ctx;
    const char *r = (const char *)glGetString(GL_RENDERER);
    const char *v = (const char *)glGetString(GL_VERSION);
    snprintf(g->renderer, sizeof g->renderer, "%s", r ? r : "unknown");
    snprintf(g->version, sizeof g->version, "%s", v ? v : "unknown");
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &g->max_texture_size);
    int major = 0, minor = 0;
    glGetIntegerv(GL_MAJOR_VERSION, &major);
    glGetIntegerv(GL_MINOR_VERSION, &minor);
    if (major * 10 + minor < 33) {
        ab_gl_free(g);
        return ab_err_set(err, AB_E_FAILED, NULL, 0, 0, "OpenGL %d.%d is too old (3.3 needed)",
                          major, minor);
    }
    return ab_gl_check(err, "context creation");
}

void ab_gl_free(ab_gl *g)
{
    if (g->ctx) {
        OSMesaMakeCurrent(NULL, NULL, GL_UNSIGNED_BYTE, 0, 0);
        OSMesaDestroyContext((OSMesaContext)g->ctx);
    }
    g->ctx = NULL;
}

static const char *gl_error_name(GLenum e)
{
    switch (e) {
    case GL_INVALID_ENUM:
        return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE:
        return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION:
        return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION:
        return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY:
        return "GL_OUT_OF_MEMORY (the image may be too large for this machine)";
    default:
        return "unknown GL error";
    }
}

bool ab_gl_check(ab_err *err, const char *what)
{
    GLenum first = glGetError();
    if (first == GL_NO_ERROR)
        return true;
    /* Drain the rest so the next check starts clean. */
    for (int i = 0; i < 16 && glGetError() != GL_NO_ERROR; i++)
        ;
    return ab_err_set(err, AB_E_FAILED, NULL, 0, 0, "%s in %s", gl_error_name(first), what);
}

static GLuint compile_stage(GLenum stage, const char *name, const char *defines,
                            const struct ab_embedded_file *common,
                            const struct ab_embedded_file *body, ab_err *err)
{
    const char *stage_def = stage == GL_VERTEX_SHADER ? "#define VERTEX 1\n" : "#define FRAGMENT 1\n";
    /* Source string 1 is common.glsl, 2 the shader itself, so the log's
     * "2:14(3)" is line 14 of the named file. */
    const char *src[] = {"#version 330 core\n", stage_def, defines ? defines : "",
                         "#line 1 1\n", (const char *)common->data, "\n#line 1 2\n",
                         (const char *)body->data};
    GLuint sh = glCreateShader(stage);
    glShaderSource(sh, (GLsizei)(sizeof src / sizeof src[0]), src, NULL);
    glCompileShader(sh);
    GLint ok = 0;
    glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[400];
        GLsizei n = 0;
        glGetShaderInfoLog(sh, sizeof log, &n, log);
        log[n > 0 && n < (GLsizei)sizeof log ? n : 0] = '\0';
        for (char *p = log; *p; p++)
            if (*p == '\n')
                *p = ' ';
        glDeleteShader(sh);
        ab_err_set(err, AB_E_FAILED, NULL, 0, 0,
                   "shader render/shaders/%s.glsl (%s stage; 1: = common.glsl, 2: = the file) "
                   "does not compile: %s",
                   name, stage == GL_VERTEX_SHADER ? "vertex" : "fragment", log);
        return 0;
    }
    return sh;
}

GLuint ab_gl_program(const char *name, const char *defines, ab_err *err)
{
    char path[160];
    snprintf(path, sizeof path, "render/shaders/%s.glsl", name);
    const struct ab_embedded_file *body = ab_embedded_find(path);
    const struct ab_embedded_file *common = ab_embedded_find("render/shaders/common.glsl");
    if (!body || !common) {
        ab_err_set(err, AB_E_FAILED, NULL, 0, 0, "shader %s is not built into the binary",
                   body ? "render/shaders/common.glsl" : path);
        return 0;
    }
    GLuint vs = compile_stage(GL_VERTEX_SHADER, name, defines, common, body, err);
    if (!vs)
        return 0;
    GLuint fs = compile_stage(GL_FRAGMENT_SHADER, name, defines, common, body, err);
    if (!fs) {
        glDeleteShader(vs);
        return 0;
    }
    GLuint p = glCreateProgram();
    glAttachShader(p, vs);
    glAttachShader(p, fs);
    glLinkProgram(p);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[400];
        GLsizei n = 0;
        glGetProgramInfoLog(p, sizeof log, &n, log);
        log[n > 0 && n < (GLsizei)sizeof log ? n : 0] = '\0';
        glDeleteProgram(p);
        ab_err_set(err, AB_E_FAILED, NULL, 0, 0, "shader program %s does not link: %s", name, log);
        return 0;
    }
    if (!ab_gl_check(err, path)) {
        glDeleteProgram(p);
        return 0;
    }
    return p;
}

GLuint ab_gl_texture(int w, int h, GLenum internal, GLenum format, GLenum type, GLenum filter)
{
    GLuint t = 0;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glTexImage2D(GL_TEXTURE_2D, 0, (GLint)internal, w, h, 0, format, type, NULL);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, (GLint)filter);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, (GLint)filter);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glBindTexture(GL_TEXTURE_2D, 0);
    return t;
}

GLuint ab_gl_framebuffer(const GLuint *color, int ncolor, GLuint depth, const char *what,
                         ab_err *err)
{
    GLuint fb = 0;
    glGenFramebuffers(1, &fb);
    glBindFramebuffer(GL_FRAMEBUFFER, fb);
    GLenum bufs[4];
    for (int i = 0; i < ncolor && i < 4; i++) {
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + (GLenum)i, GL_TEXTURE_2D,
                               color[i], 0);
        bufs[i] = GL_COLOR_ATTACHMENT0 + (GLenum)i;
    }
    if (depth)
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, depth, 0);
    if (ncolor > 0) {
        glDrawBuffers(ncolor, bufs);
    } else {
        glDrawBuffer(GL_NONE);
        glReadBuffer(GL_NONE);
    }
    GLenum st = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    if (st != GL_FRAMEBUFFER_COMPLETE) {
        glDeleteFramebuffers(1, &fb);
        ab_err_set(err, AB_E_FAILED, NULL, 0, 0, "framebuffer for %s is incomplete (status 0x%x)",
                   what, (unsigned)st);
        return 0;
    }
    if (!ab_gl_check(err, what)) {
        glDeleteFramebuffers(1, &fb);
        return 0;
    }
    return fb;
}
