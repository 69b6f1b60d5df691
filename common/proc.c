/* Process helpers: signals, errors, clocks. */
#include "common/proc.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <errno.h>
#include <lcm/lcm.h>
#include <poll.h>
#include <time.h>

volatile sig_atomic_t hrl_running = 1;

static void on_signal(int sig)
{
    (void)sig;
    hrl_running = 0;
}

void hrl_proc_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
}

void hrl_die(const char *prog, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "%s: ", prog);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    exit(1);
}

void hrl_warn(const char *prog, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "%s: warning: ", prog);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
}

static int64_t clock_us(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

int64_t hrl_now_us(void) { return clock_us(CLOCK_MONOTONIC); }
int64_t hrl_wall_us(void) { return clock_us(CLOCK_REALTIME); }

const char *hrl_lcm_url(const char *cli, const char *from_config)
{
    if (cli && *cli) return cli;
    if (from_config && *from_config) return from_config;
    const char *env = getenv("LCM_DEFAULT_URL");
    if (env && *env) return env;
    return HRL_LCM_DEFAULT_URL;
}

int hrl_lcm_wait(lcm_t *lcm, int timeout_ms)
{
    struct pollfd pfd = {.fd = lcm_get_fileno(lcm), .events = POLLIN};
    int rc = poll(&pfd, 1, timeout_ms);
    if (rc < 0) return errno == EINTR ? 0 : -1;
    if (rc == 0) return 0;
    return lcm_handle_timeout(lcm, 0) < 0 ? -1 : 1;
}

int hrl_test_drop(const char *channel)
{
    static int parsed;
    static struct {
        char ch[32];
        long every, count;
    } rule[16];
    static int nrule;
    if (!parsed) {
        parsed = 1;
        const char *env = getenv("HRL_TEST_DROP");
        char buf[512];
        snprintf(buf, sizeof buf, "%s", env ? env : "");
        for (char *sv = NULL, *t = strtok_r(buf, ",", &sv); t && nrule < 16; t = strtok_r(NULL, ",", &sv)) {
            char *eq = strchr(t, '=');
            if (!eq) continue;
            *eq = 0;
            long n = strtol(eq + 1, NULL, 10);
            if (n < 1) continue;
            snprintf(rule[nrule].ch, sizeof rule[nrule].ch, "%s", t);
            rule[nrule].every = n;
            rule[nrule].count = 0;
            nrule++;
        }
    }
    for (int i = 0; i < nrule; i++)
        if (!strcmp(rule[i].ch, channel)) return ++rule[i].count % rule[i].every == 0;
    return 0;
}
