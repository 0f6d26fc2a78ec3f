/* realpath is XSI. */
#define _XOPEN_SOURCE 700
#include "core/io.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/arena.h"

bool ab_file_read(const char *path, size_t max, char **bytes, size_t *len, ab_err *err)
{
    return ab_file_read_looking(path, max, NULL, bytes, len, err);
}

bool ab_file_read_looking(const char *path, size_t max, ab_file_look look, char **bytes,
                          size_t *len, ab_err *err)
{
    int is_stdin = strcmp(path, "-") == 0;
    FILE *f = is_stdin ? stdin : fopen(path, "rb");
    *bytes = NULL;
    *len = 0;
    if (!f)
        return ab_err_set(err, AB_E_IO, path, 0, 0, "cannot open: %s", strerror(errno));
    struct stat st;
    if (!is_stdin && fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
        fclose(f);
        return ab_err_set(err, AB_E_IO, path, 0, 0, "cannot open: it is a directory");
    }
    size_t cap = 0, n = 0;
    char *buf = NULL;
    if (!is_stdin && fseek(f, 0, SEEK_END) == 0) {
        long size = ftell(f);
        if (size >= 0) {
            if ((unsigned long)size > max) {
                fclose(f);
                return ab_err_set(err, AB_E_LIMIT, path, 0, 0,
                                  "file is %ld bytes, larger than the limit of %zu", size, max);
            }
            cap = (size_t)size + 1;
        }
        rewind(f);
    }
    if (cap == 0)
        cap = AB_IO_FIRST_LOOK + 1;
    buf = ab_mem_alloc(cap);
    if (!buf) {
        if (!is_stdin)
            fclose(f);
        return ab_err_set(err, AB_E_NOMEM, path, 0, 0, "out of memory reading the file");
    }
    for (;;) {
        if (n + 1 >= cap) {
            if (cap > max) {
                ab_mem_free(buf);
                if (!is_stdin)
                    fclose(f);
                return ab_err_set(err, AB_E_LIMIT, path, 0, 0, "input larger than the limit of %zu bytes", max);
            }
            size_t ncap = cap * 2;
            char *nb = ab_mem_realloc(buf, ncap);
            if (!nb) {
                ab_mem_free(buf);
                if (!is_stdin)
                    fclose(f);
                return ab_err_set(err, AB_E_NOMEM, path, 0, 0, "out of memory reading the file");
            }
            buf = nb;
            cap = ncap;
        }
        size_t want = cap - 1 - n;
        if (look && n < AB_IO_FIRST_LOOK && want > AB_IO_FIRST_LOOK - n)
            want = AB_IO_FIRST_LOOK - n; /* the first look comes at this many */
        size_t got = fread(buf + n, 1, want, f);
        n += got;
        if (look && (n >= AB_IO_FIRST_LOOK || got < want)) {
            buf[n] = '\0';
            bool fine = look(buf, n, got < want, path, err);
            look = NULL;
            if (!fine) {
                ab_mem_free(buf);
                if (!is_stdin)
                    fclose(f);
                return false;
            }
        }
        if (got == 0)
            break;
    }
    int failed = ferror(f);
    if (!is_stdin)
        fclose(f);
    if (failed) {
        ab_mem_free(buf);
        return ab_err_set(err, AB_E_IO, path, 0, 0, "read error");
    }
    buf[n] = '\0';
    *bytes = buf;
    *len = n;
    return true;
}

/* The outputs whose temporary files exist, linked through next_open, for
 * ab_out_remove_temps (which may run in a signal handler at any point: each
 * output is linked in whole before it is published). */
static ab_out *volatile open_outs;

static void track(ab_out *o, bool on)
{
    if (on) {
        o->next_open = open_outs;
        open_outs = o;
        return;
    }
    for (ab_out *volatile *p = &open_outs; *p; p = &(*p)->next_open) {
        if (*p == o) {
            *p = o->next_open;
            return;
        }
    }
}

void ab_out_remove_temps(void)
{
    for (ab_out *o = open_outs; o; o = o->next_open)
        if (o->tmp[0])
            unlink(o->tmp);
}

/* A target that is not a regular file (a FIFO, a terminal, /dev/null) or
 * that cannot be resolved (a dangling link) is written as a plain write
 * would: opened and written in place, nothing renamed over it. */
static bool open_direct(ab_out *o, const char *path, ab_err *err)
{
    o->f = fopen(path, "wb");
    if (!o->f)
        return ab_err_set(err, AB_E_IO, path, 0, 0, "cannot create output: %s", strerror(errno));
    o->direct = 1;
    return true;
}

bool ab_out_open(ab_out *o, const char *path, ab_err *err)
{
    memset(o, 0, sizeof *o);
    if (strcmp(path, "-") == 0) {
        o->f = stdout;
        o->is_stdout = 1;
        return true;
    }
    if (strlen(path) >= sizeof o->path)
        return ab_err_set(err, AB_E_LIMIT, path, 0, 0, "output path too long");
    snprintf(o->path, sizeof o->path, "%s", path);
    /* The new file replaces an existing one whole (by rename, below), so
     * what a plain write would refuse is refused here, before any work: a
     * folder, or a file the user may not write. It keeps that file's mode,
     * and a symbolic link stays one: the file it names is replaced. */
    struct stat st, lst;
    bool exists = stat(path, &st) == 0;
    if (exists && S_ISDIR(st.st_mode))
        return ab_err_set(err, AB_E_IO, path, 0, 0, "cannot write output: it is a directory");
    if (exists && access(path, W_OK) != 0)
        return ab_err_set(err, AB_E_IO, path, 0, 0, "cannot write output: %s", strerror(errno));
    if (exists && !S_ISREG(st.st_mode))
        return open_direct(o, path, err);
    if (lstat(path, &lst) == 0 && S_ISLNK(lst.st_mode)) {
        char *real = exists ? realpath(path, NULL) : NULL;
        bool fits = real && strlen(real) < sizeof o->path;
        if (fits)
            snprintf(o->path, sizeof o->path, "%s", real);
        free(real);
        if (!fits)
            return open_direct(o, path, err);
    }
    path = o->path;
    /* The temporary name sits in the same folder so rename is atomic. */
    snprintf(o->tmp, sizeof o->tmp, "%s.tmp-XXXXXX", path);
    int fd = mkstemp(o->tmp);
    if (fd < 0) {
        o->tmp[0] = '\0';
        return ab_err_set(err, AB_E_IO, path, 0, 0, "cannot create output: %s", strerror(errno));
    }
    o->f = fdopen(fd, "wb");
    if (!o->f) {
        close(fd);
        unlink(o->tmp);
        o->tmp[0] = '\0';
        return ab_err_set(err, AB_E_IO, path, 0, 0, "cannot create output: %s", strerror(errno));
    }
    /* mkstemp makes the file 0600; give it the mode of the file it
     * replaces, else the usual one. */
    mode_t mask = umask(0);
    umask(mask);
    fchmod(fd, exists ? st.st_mode & 07777 : 0666 & ~mask);
    setvbuf(o->f, NULL, _IOFBF, 1 << 16);
    track(o, true);
    return true;
}

bool ab_out_write(ab_out *o, const void *p, size_t n, ab_err *err)
{
    if (n && fwrite(p, 1, n, o->f) != n)
        return ab_err_set(err, AB_E_IO, o->is_stdout ? "-" : o->path, 0, 0, "write error: %s",
                          strerror(errno));
    return true;
}

bool ab_out_finish(ab_out *o, ab_err *err)
{
    if (o->is_stdout) {
        if (fflush(stdout) != 0)
            return ab_err_set(err, AB_E_IO, "-", 0, 0, "write error: %s", strerror(errno));
        o->f = NULL;
        return true;
    }
    if (!o->f)
        return o->finished ? true : ab_err_set(err, AB_E_IO, o->path, 0, 0, "output was not open");
    int bad = fflush(o->f) != 0 || ferror(o->f) || (!o->direct && fsync(fileno(o->f)) != 0);
    int saved = errno;
    bad |= fclose(o->f) != 0;
    o->f = NULL;
    if (bad) {
        ab_out_abort(o);
        return ab_err_set(err, AB_E_IO, o->path, 0, 0, "write error: %s", strerror(saved));
    }
    o->finished = 1;
    return true;
}

bool ab_out_commit(ab_out *o, ab_err *err)
{
    if (!ab_out_finish(o, err))
        return false;
    if (o->is_stdout || o->direct || !o->tmp[0])
        return true;
    track(o, false);
    if (rename(o->tmp, o->path) != 0) {
        int saved = errno;
        unlink(o->tmp);
        o->tmp[0] = '\0';
        return ab_err_set(err, AB_E_IO, o->path, 0, 0, "cannot write output: %s", strerror(saved));
    }
    o->tmp[0] = '\0';
    return true;
}

void ab_out_abort(ab_out *o)
{
    if (o->is_stdout) {
        o->f = NULL;
        return;
    }
    if (o->f) {
        fclose(o->f);
        o->f = NULL;
    }
    if (o->tmp[0]) {
        track(o, false);
        unlink(o->tmp);
        o->tmp[0] = '\0';
    }
}
