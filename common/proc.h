/* What every process main shares: the SIGINT/SIGTERM flag, the one-line fatal error, the LCM URL,
 * the microsecond clocks. */
#ifndef HRL_COMMON_PROC_H
#define HRL_COMMON_PROC_H

#include <signal.h>
#include <stdint.h>

/* Set to 0 by SIGINT/SIGTERM once hrl_proc_signals() was called; loops check it. */
extern volatile sig_atomic_t hrl_running;
/* Installs the handlers (without SA_RESTART, so a blocking poll() returns EINTR). */
void hrl_proc_signals(void);

/* Prints "prog: message" to stderr and exits with status 1 (bad input) or the given code. */
void hrl_die(const char *prog, const char *fmt, ...) __attribute__((format(printf, 2, 3), noreturn));
void hrl_warn(const char *prog, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* The LCM URL: --lcm URL, else [lcm] url in config, else $LCM_DEFAULT_URL, else
 * "udpm://239.255.76.67:7667?ttl=0" (this host only). */
#define HRL_LCM_DEFAULT_URL "udpm://239.255.76.67:7667?ttl=0"

/* Picks the URL as described above; `cli` may be NULL. */
const char *hrl_lcm_url(const char *cli, const char *from_config);

/* Waits up to timeout_ms for LCM traffic and handles what came (lcm_handle_timeout would block for
 * a whole message; this polls the fd first). Returns 1 handled, 0 nothing came, -1 on error. A signal
 * returns 0 with hrl_running cleared by the handler. */
typedef struct _lcm_t lcm_t;
int hrl_lcm_wait(lcm_t *lcm, int timeout_ms);

/* Lockstep over UDP survives a lost datagram by resending: a process that waits longer than this
 * for its answer publishes its last message again, and every process answers a repeated message
 * with the answer it gave before (docs/stack.md). */
#define HRL_RESEND_US 100000

/* Fault injection for tests: HRL_TEST_DROP="CHANNEL=N[,CHANNEL=N...]" makes this return 1 for every
 * N-th message the process publishes on CHANNEL (the caller then does not send it). */
int hrl_test_drop(const char *channel);

int64_t hrl_now_us(void);      /* CLOCK_MONOTONIC, us */
int64_t hrl_wall_us(void);     /* CLOCK_REALTIME, us */

#endif
