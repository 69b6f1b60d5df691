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

#define HRL_SER_MAX_PAYLOAD ((uint64_t)1 << 31) /* a larger length field is damage, not data */

typedef struct {
    uint8_t *buf;
    size_t len, cap;
    int oom; /* set once an allocation failed; later writes are ignored */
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
    int err; /* set on reading past the end; every later read returns 0 */
} hrl_rbuf_t;

void hrl_rbuf_init(hrl_rbuf_t *r, const void *p, size_t len);
uint32_t hrl_rbuf_u32(hrl_rbuf_t *r);
int32_t hrl_rbuf_i32(hrl_rbuf_t *r);
uint64_t hrl_rbuf_u64(hrl_rbuf_t *r);
int64_t hrl_rbuf_i64(hrl_rbuf_t *r);
double hrl_rbuf_f64(hrl_rbuf_t *r);
void hrl_rbuf_f64s(hrl_rbuf_t *r, double *v, size_t n);
void hrl_rbuf_bytes(hrl_rbuf_t *r, void *p, size_t n);
void hrl_rbuf_rng(hrl_rbuf_t *r, hrl_rng_t *g);

/* The index-th 32-bit field of the first block of f (checked whole as by hrl_ser_read_block), when
 * the block starts with 32-bit fields; -1 when unreadable. For headers such as a trial number. */
int64_t hrl_ser_peek_i32(FILE *f, const char magic[4], uint32_t version, int index);

uint32_t hrl_crc32(uint32_t crc, const void *p, size_t n); /* crc = 0 to start */

/* Writes one framed block. 0, or -1 (write error or the buffer ran out of memory). */
int hrl_ser_write_block(FILE *f, const char magic[4], uint32_t version, const hrl_wbuf_t *payload);
/* Reads one framed block with this magic and version; *payload is malloc'd (free it). 0, or -1 with
 * a one-line reason in err ("not a ... file", "checksum mismatch", "truncated", "version 3, want 1"). */
int hrl_ser_read_block(FILE *f, const char magic[4], uint32_t version, uint8_t **payload,
                       size_t *len, char *err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
