/* The offscreen OpenGL context (OSMesa, llvmpipe) and small GL helpers.
 *
 * One core-profile 3.3 context per process (Mesa gives 4.5; shaders are
 * GLSL 330). Everything is drawn into framebuffer objects: the OSMesa
 * buffer itself is a 1x1 placeholder that only makes the context current.
 * GL errors and incomplete framebuffers become ab_err messages that name
 * the operation. Shaders come from the files built into the binary
 * (render/shaders/NAME.glsl), each holding both stages between
 * `#ifdef VERTEX` / `#ifdef FRAGMENT`, with render/shaders/common.glsl
 * prepended. Only render/ includes this header. */
#ifndef AB_RENDER_GL_H
#define AB_RENDER_GL_H

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>

#include <stdbool.h>

#include "core/err.h"

typedef struct ab_gl {
    void *ctx;              /* OSMesaContext */
    unsigned char dummy[4]; /* the 1x1 RGBA buffer the context is bound to */
    char renderer[128];     /* GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)" */
    char version[128];      /* GL_VERSION */
    int max_texture_size;
} ab_gl;

/* Creates the context and makes it current. Fails (FAILED) with a message
 * when OSMesa cannot give a 3.3 core context. */
bool ab_gl_init(ab_gl *g, ab_err *err);
void ab_gl_free(ab_gl *g);

/* Drains glGetError; false with "GL error GL_INVALID_ENUM in <what>" if any
 * error was pending. */
bool ab_gl_check(ab_err *err, const char *what);

/* Compiles and links render/shaders/<name>.glsl. `defines` is extra text
 * placed after #version (may be NULL), e.g. "#define TAPS 8\n". Returns 0
 * with err set when a stage does not compile or the program does not link
 * (the info log is in the message). */
GLuint ab_gl_program(const char *name, const char *defines, ab_err *err);

/* A 2D texture with clamp-to-edge and the given filter; NULL data allowed. */
GLuint ab_gl_texture(int w, int h, GLenum internal, GLenum format, GLenum type, GLenum filter);

/* A framebuffer with up to 4 colour attachments and an optional depth
 * texture; checks completeness. */
GLuint ab_gl_framebuffer(const GLuint *color, int ncolor, GLuint depth, const char *what,
                         ab_err *err);

#endif
