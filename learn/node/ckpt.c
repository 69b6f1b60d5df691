/* Checkpoint pairs: rotation on write, the matching pair on resume. */
#include "learn/node/ckpt.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "common/atomic_file.h"
#include "learn/node/learner_node.h"
#include "learn/node/planner_node.h"
#include "learn/serial.h"

int hrl_ckpt_write(const char *dir, const char *name, int (*write)(FILE *f, void *ctx), void *ctx,
                   char *err, size_t errlen)
{
    return hrl_ckpt_write_opt(dir, name, 1, write, ctx, err, errlen);
}

int hrl_ckpt_write_opt(const char *dir, const char *name, int durable,
                       int (*write)(FILE *f, void *ctx), void *ctx, char *err, size_t errlen)
{
    char path[4200], keep[4200];
    snprintf(path, sizeof path, "%s/%s.ckpt", dir, name);
    snprintf(keep, sizeof keep, "%s/%s.prev.ckpt", dir, name);
    hrl_ser_refusal_clear();
    int rc = hrl_atomic_write_opt(path, keep, durable, write, ctx, err, errlen);
    if (rc < 0 && hrl_ser_refusal()[0]) /* the state itself was refused (non-finite): say which */
        snprintf(err, errlen, "%s: %s (the last good checkpoint is kept)", path, hrl_ser_refusal());
    return rc;
}

/* fopen(path, "rb") for a regular file only: a FIFO would block in open() and then never end, a
 * directory or device is no checkpoint. NULL with errno set (EINVAL: not a regular file). */
static FILE *open_regular(const char *path)
{
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
    if (fd < 0) return NULL;
    struct stat sb;
    if (fstat(fd, &sb) < 0 || !S_ISREG(sb.st_mode)) {
        close(fd);
        errno = EINVAL;
        return NULL;
    }
    int fl = fcntl(fd, F_GETFL);
    if (fl >= 0) fcntl(fd, F_SETFL, fl & ~O_NONBLOCK);
    FILE *f = fdopen(fd, "rb");
    if (!f) close(fd);
    return f;
}

int hrl_ckpt_write_bytes(FILE *f, void *ctx)
{
    const hrl_ckpt_bytes_t *b = ctx;
    return b->n && fwrite(b->p, 1, b->n, f) != b->n ? -1 : 0;
}

static int trial_of(const char *path, int planner)
{
    FILE *f = open_regular(path);
    if (!f) return -1;
    int t = planner ? hrl_planner_ckpt_trial(f) : hrl_learner_ckpt_trial(f);
    fclose(f);
    return t;
}

int hrl_ckpt_pick(const char *dir, char *learner, char *planner, size_t n, char *err, size_t errlen)
{
    static const char *const L[2] = {"learner.ckpt", "learner.prev.ckpt"};
    static const char *const P[2] = {"planner.ckpt", "planner.prev.ckpt"};
    char lp[2][4200], pp[2][4200];
    int lt[2], pt[2];
    for (int i = 0; i < 2; i++) {
        snprintf(lp[i], sizeof lp[i], "%s/%s", dir, L[i]);
        snprintf(pp[i], sizeof pp[i], "%s/%s", dir, P[i]);
        lt[i] = trial_of(lp[i], 0);
        pt[i] = trial_of(pp[i], 1);
    }
    int best = -1, bi = 0, bj = 0;
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++)
            if (lt[i] >= 0 && lt[i] == pt[j] && lt[i] > best) best = lt[i], bi = i, bj = j;
    if (best < 0) {
        snprintf(err, errlen,
                 "%s: no learner and planner checkpoints of the same trial (learner %d/%d, planner "
                 "%d/%d; -1: missing or unreadable)",
                 dir, lt[0], lt[1], pt[0], pt[1]);
        return -1;
    }
    snprintf(learner, n, "%s", lp[bi]);
    snprintf(planner, n, "%s", pp[bj]);
    return 0;
}

int hrl_ckpt_mkdir(const char *dir, char *ckdir, size_t n, char *err, size_t errlen)
{
    snprintf(ckdir, n, "%s/checkpoints", dir);
    const char *steps[2] = {dir, ckdir};
    for (int i = 0; i < 2; i++)
        if (mkdir(steps[i], 0777) < 0 && errno != EEXIST) {
            snprintf(err, errlen, "%s: cannot create: %s", steps[i], strerror(errno));
            return -1;
        }
    return 0;
}

FILE *hrl_ckpt_open(const char *resume, int planner, char *path, size_t n, char *err, size_t errlen)
{
    struct stat sb;
    if (stat(resume, &sb) == 0 && S_ISDIR(sb.st_mode)) {
        char lp[4200], pp[4200];
        if (hrl_ckpt_pick(resume, lp, pp, sizeof lp, err, errlen) < 0) return NULL;
        snprintf(path, n, "%s", planner ? pp : lp);
    } else {
        snprintf(path, n, "%s", resume);
    }
    FILE *f = open_regular(path);
    if (!f)
        snprintf(err, errlen, "--resume %s: cannot open: %s", path,
                 errno == EINVAL ? "not a regular file" : strerror(errno));
    return f;
}
