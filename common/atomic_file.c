/* Atomic replacement of a file: temp + fsync + rename + fsync(dir); without the fsyncs when the
 * caller does not need the file to survive a power loss (only a crash of the process). */
#include "common/atomic_file.h"

#include <errno.h>
#include <fcntl.h>
#include <libgen.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

int hrl_atomic_write(const char *path, int (*write)(FILE *f, void *ctx), void *ctx, char *err,
                     size_t errlen)
{
    return hrl_atomic_write_keep(path, NULL, write, ctx, err, errlen);
}

int hrl_atomic_write_keep(const char *path, const char *keep, int (*write)(FILE *f, void *ctx),
                          void *ctx, char *err, size_t errlen)
{
    return hrl_atomic_write_opt(path, keep, 1, write, ctx, err, errlen);
}

int hrl_atomic_write_opt(const char *path, const char *keep, int durable,
                         int (*write)(FILE *f, void *ctx), void *ctx, char *err, size_t errlen)
{
    char tmp[4096];
    if (snprintf(tmp, sizeof tmp, "%s.tmp.%d", path, (int)getpid()) >= (int)sizeof tmp) {
        snprintf(err, errlen, "%s: path too long", path);
        return -1;
    }
    FILE *f = fopen(tmp, "wb");
    if (!f) {
        snprintf(err, errlen, "%s: %s", tmp, strerror(errno));
        return -1;
    }
    int rc = write(f, ctx);
    if (rc == 0 && fflush(f) != 0) rc = -1;
    if (rc == 0 && durable && fsync(fileno(f)) != 0) rc = -1;
    int saved = errno;
    if (fclose(f) != 0 && rc == 0) {
        rc = -1;
        saved = errno;
    }
    if (rc != 0) {
        snprintf(err, errlen, "%s: write failed: %s", path, saved ? strerror(saved) : "error");
        unlink(tmp);
        return -1;
    }
    if (keep) {
        /* killed between these two steps, keep and path are both the old version: still a pair */
        if (unlink(keep) != 0 && errno != ENOENT) {
            snprintf(err, errlen, "%s: %s", keep, strerror(errno));
            unlink(tmp);
            return -1;
        }
        if (link(path, keep) != 0 && errno != ENOENT) {
            snprintf(err, errlen, "%s: link: %s", keep, strerror(errno));
            unlink(tmp);
            return -1;
        }
    }
    if (rename(tmp, path) != 0) {
        snprintf(err, errlen, "%s: rename: %s", path, strerror(errno));
        unlink(tmp);
        return -1;
    }
    if (!durable) return 0;
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", path);
    int dfd = open(dirname(dir), O_RDONLY | O_DIRECTORY);
    if (dfd >= 0) {
        fsync(dfd);
        close(dfd);
    }
    return 0;
}
