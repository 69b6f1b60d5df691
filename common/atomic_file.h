/* Files that are either the old version or the new one, never half written: write a temporary file
 * beside the target, fsync it, rename it over the target, fsync the folder. Used for checkpoints. */
#ifndef HRL_COMMON_ATOMIC_FILE_H
#define HRL_COMMON_ATOMIC_FILE_H

#include <stddef.h>
#include <stdio.h>

/* Calls write(f, ctx) on a temporary file, then commits it as `path`. 0, or -1 with a one-line
 * reason in err (the target is untouched then, and the temporary file removed). */
int hrl_atomic_write(const char *path, int (*write)(FILE *f, void *ctx), void *ctx, char *err,
                     size_t errlen);

/* The same, keeping the file it replaces as `keep` (a hard link made before the rename), so that
 * the previous version stays whole and loadable too. keep may be NULL. */
int hrl_atomic_write_keep(const char *path, const char *keep, int (*write)(FILE *f, void *ctx),
                          void *ctx, char *err, size_t errlen);

/* The same; durable = 0 leaves out both fsyncs: the file is still either the old version or the
 * new one after the process is killed, but a power loss or an OS crash may lose the new one (or,
 * on some file systems, leave it empty). For files that can be made again (an experiment's). */
int hrl_atomic_write_opt(const char *path, const char *keep, int durable,
                         int (*write)(FILE *f, void *ctx), void *ctx, char *err, size_t errlen);

#endif
