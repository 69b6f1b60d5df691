/* The run's checkpoint pair: learner.ckpt and planner.ckpt in one folder, each written atomically
 * (the stack: at every trial's end, fsync'd; hrl-train: every [run] checkpoint_every trials, at the
 * end and on a signal, without fsync) with the version before kept as *.prev.ckpt. The two processes write theirs
 * independently, so a kill can leave one a trial ahead of the other; a resume takes the newest
 * pair saved at the same trial. */
#ifndef HRL_LEARN_NODE_CKPT_H
#define HRL_LEARN_NODE_CKPT_H

#include <stddef.h>
#include <stdio.h>

#include "learn/node/learner_node.h"

/* Writes DIR/NAME.ckpt (keeping DIR/NAME.prev.ckpt) with write(f, ctx). 0 or -1 (err). */
int hrl_ckpt_write(const char *dir, const char *name, int (*write)(FILE *f, void *ctx), void *ctx,
                   char *err, size_t errlen);
/* The same; durable = 0 without fsync (hrl-train: a rerun makes the files again; the stack, which
 * may drive the robot, always uses hrl_ckpt_write). */
int hrl_ckpt_write_opt(const char *dir, const char *name, int durable,
                       int (*write)(FILE *f, void *ctx), void *ctx, char *err, size_t errlen);
/* The paths of the newest learner and planner checkpoints of DIR saved at the same trial.
 * 0, or -1 with the reason (none there, or no matching pair). */
int hrl_ckpt_pick(const char *dir, char *learner, char *planner, size_t n, char *err, size_t errlen);
/* Makes the run folder DIR and DIR/checkpoints (fine if they exist); the latter's path in ckdir.
 * 0, or -1 (err). */
int hrl_ckpt_mkdir(const char *dir, char *ckdir, size_t n, char *err, size_t errlen);
/* Opens the checkpoint to resume from: `resume` itself when it is a file, or, when it is a
 * checkpoints folder, the learner's (planner = 0) or planner's file of its newest matching pair.
 * The path opened goes to path. NULL, with the reason in err, when it cannot. */
FILE *hrl_ckpt_open(const char *resume, int planner, char *path, size_t n, char *err, size_t errlen);
/* A bytes writer for hrl_ckpt_write: ctx is a hrl_ckpt_bytes_t. */
typedef struct {
    const void *p;
    size_t n;
} hrl_ckpt_bytes_t;
int hrl_ckpt_write_bytes(FILE *f, void *ctx);

/* The stack learner's checkpoint (hrl-learner, at every trial's end): DIR/learner.ckpt holds the
 * learner's header and the lower level with, for each module, a reference (file name, length, CRC)
 * to its own file DIR/learner-c<cell>-t<trial>-p<pid>-s<n>.ckpt; a module's file is written only when
 * its bytes changed since the last checkpoint (the modules a trial used), before learner.ckpt, so
 * that learner.ckpt and learner.prev.ckpt always find their modules' files complete. A module file
 * no longer named by either is removed. At a clean exit between trials hrl_ckpt_learner_full
 * rewrites learner.ckpt with the same state whole, the form hrl-train writes. */
typedef struct hrl_ckpt_split hrl_ckpt_split_t;
hrl_ckpt_split_t *hrl_ckpt_split_new(void);
void hrl_ckpt_split_free(hrl_ckpt_split_t *s);
/* Writes the split checkpoint of ln into dir (durable: fsync'd). 0 or -1 (err). The number of
 * module files written this time goes to *written (may be NULL). */
int hrl_ckpt_learner_split(const char *dir, const hrl_learner_t *ln, hrl_ckpt_split_t *s,
                           int durable, int *written, char *err, size_t errlen);
/* The whole state into DIR/learner.ckpt (as hrl-train), in its place (learner.prev.ckpt is kept):
 * only for the state learner.ckpt already holds (the stack's learner, exiting between trials). s
 * (may be NULL) then removes the module files learner.prev.ckpt does not name. */
int hrl_ckpt_learner_full(const char *dir, const hrl_learner_t *ln, hrl_ckpt_split_t *s,
                          int durable, char *err, size_t errlen);
/* Loads a learner checkpoint of either form from f, opened from `path` (a split one's module files
 * are next to it); s (may be NULL) remembers the modules' files, so the next split checkpoint
 * rewrites only what changed. transfer as hrl_learner_load_transfer. 0 or -1 (err). */
int hrl_ckpt_learner_load(hrl_learner_t *ln, FILE *f, const char *path, int transfer,
                          hrl_ckpt_split_t *s, char *err, size_t errlen);

#endif
