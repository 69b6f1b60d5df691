/* Checkpoint format helpers: explicit little-endian fields into a growable buffer, and framed blocks
 * on a FILE*: magic (4 bytes), version (u32), payload length (u64), payload, CRC32 of all before it.
 * A block is read and checked whole before any field is parsed, so a damaged file is one clear error. */
#ifndef HRL_LEARN_SERIAL_H
#define HRL_LEARN_SERIAL_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "common/rng.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A block's length field is checked against the bytes left in the file before anything is allocated;
 * beyond either limit it is damage, not data. */
#define HRL_SER_MAX_PAYLOAD ((uint64_t)1 << 30)
/* The most a loader may preallocate for the state a checkpoint's parameters describe (the module
 * pool: max_modules x capacity units); a larger claim is refused before allocating. The default
 * configuration needs 12 MB. */
#define HRL_SER_MAX_STATE ((uint64_t)1 << 30)

/* Where a value is, for the messages about a non-finite one: writers and readers set these as they
 * go ("module 3" "critic" "weights"). */
typedef struct {
    int module;        /* 1 + the module's index while one is written/read, else 0 */
    const char *part;  /* "critic", "actor", "Q(lambda)", ... (NULL: none) */
    const char *field; /* "weights", "centres", "Q values", ... (NULL: none) */
} hrl_ser_where_t;

typedef struct {
    uint8_t *buf;
    size_t len, cap;
    int oom; /* set once an allocation failed; later writes are ignored */
    hrl_ser_where_t at;
    char bad[160]; /* where the first non-finite double was written ("" if none): not saved */
} hrl_wbuf_t;

void hrl_wbuf_init(hrl_wbuf_t *w);
void hrl_wbuf_free(hrl_wbuf_t *w);
void hrl_wbuf_bytes(hrl_wbuf_t *w, const void *p, size_t n);
void hrl_wbuf_u32(hrl_wbuf_t *w, uint32_t v);
void hrl_wbuf_i32(hrl_wbuf_t *w, int32_t v);
void hrl_wbuf_u64(hrl_wbuf_t *w, uint64_t v);
void hrl_wbuf_i64(hrl_wbuf_t *w, int64_t v);
void hrl_wbuf_f64(hrl_wbuf_t *w, double v); /* the IEEE-754 bits, so values round-trip exactly */
void hrl_wbuf_f64s(hrl_wbuf_t *w, const double *v, size_t n);
void hrl_wbuf_rng(hrl_wbuf_t *w, const hrl_rng_t *g); /* the whole RNG state, field by field */

typedef struct {
    const uint8_t *p;
    size_t len, pos;
    int err; /* set on reading past the end (or a flag not 0/1); every later read returns 0 */
    hrl_ser_where_t at;
    char bad[160]; /* where the first non-finite double was read ("" if none): refuse the load */
} hrl_rbuf_t;

void hrl_rbuf_init(hrl_rbuf_t *r, const void *p, size_t len);
uint32_t hrl_rbuf_u32(hrl_rbuf_t *r);
int32_t hrl_rbuf_i32(hrl_rbuf_t *r);
uint64_t hrl_rbuf_u64(hrl_rbuf_t *r);
int64_t hrl_rbuf_i64(hrl_rbuf_t *r);
double hrl_rbuf_f64(hrl_rbuf_t *r);
void hrl_rbuf_f64s(hrl_rbuf_t *r, double *v, size_t n);
void hrl_rbuf_bytes(hrl_rbuf_t *r, void *p, size_t n);
/* A flag stored as 0 or 1; anything else sets err (it would load as 1 and re-save differently). */
int hrl_rbuf_flag(hrl_rbuf_t *r);
void hrl_rbuf_rng(hrl_rbuf_t *r, hrl_rng_t *g);
size_t hrl_rbuf_left(const hrl_rbuf_t *r);
/* Sets r->at / w->at (module: -1 for none). */
void hrl_ser_at(hrl_ser_where_t *at, int module, const char *part, const char *field);

/* The index-th 32-bit field of the first block of f (checked whole as by hrl_ser_read_block), when
 * the block starts with 32-bit fields; -1 when unreadable. For headers such as a trial number. */
int64_t hrl_ser_peek_i32(FILE *f, const char magic[4], uint32_t version, int index);

uint32_t hrl_crc32(uint32_t crc, const void *p, size_t n); /* crc = 0 to start */

/* Writes one framed block. 0, or -1 (write error or the buffer ran out of memory). When the payload
 * holds a non-finite double it writes nothing and returns -1 with errno EDOM and the reason (which
 * value) in hrl_ser_refusal(): a diverged learner is never saved to be resumed. */
int hrl_ser_write_block(FILE *f, const char magic[4], uint32_t version, const hrl_wbuf_t *payload);
/* Reads one framed block with this magic and version; *payload is malloc'd (free it). 0, or -1 with
 * a one-line reason in err ("not a ... file", "checksum mismatch", "truncated", "version 3, want 1").
 * Only a regular file (or a memory stream) is read: a FIFO, a pipe or a device is refused before
 * reading. The length field is checked against the bytes left and HRL_SER_MAX_PAYLOAD before the
 * payload is allocated. */
int hrl_ser_read_block(FILE *f, const char magic[4], uint32_t version, uint8_t **payload,
                       size_t *len, char *err, size_t errlen);

/* Why the last hrl_ser_write_block of this thread refused to write ("" if none did since the
 * last hrl_ser_refusal_clear). */
const char *hrl_ser_refusal(void);
void hrl_ser_refusal_clear(void);
/* After the last block of a checkpoint: 0 at the end of f, or -1 ("trailing bytes after a complete
 * <what> checkpoint") when anything follows. */
int hrl_ser_expect_end(FILE *f, const char *what, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
