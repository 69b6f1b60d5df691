/* SocketCAN raw sockets and the socketpair stand-in: open, filters, non-blocking send and receive
 * of whole struct can_frame records. */
#define _GNU_SOURCE /* accept4 */
#include "drivers/can_transport.h"

#include <errno.h>
#include <fcntl.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#ifndef AF_CAN
#define AF_CAN 29
#endif
#ifndef PF_CAN
#define PF_CAN AF_CAN
#endif

static int nonblock(int fd)
{
    int fl = fcntl(fd, F_GETFL);
    return fl < 0 ? -1 : fcntl(fd, F_SETFL, fl | O_NONBLOCK);
}

int hrl_can_tp_open(hrl_can_tp_t *t, const char *ifname, const int *ids, int nids,
                    unsigned err_mask, int loopback, char *err, size_t errlen)
{
    t->fd = -1;
    t->kind = HRL_CAN_TP_NONE;
    int fd = socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) {
        snprintf(err, errlen, "socket(PF_CAN, SOCK_RAW, CAN_RAW): %s%s", strerror(errno),
                 errno == EAFNOSUPPORT ? " (this kernel has no CAN support)" : "");
        return -1;
    }
    const char *what = NULL;
    struct can_filter flt[16];
    if (nids < 0 || nids > 16) {
        snprintf(err, errlen, "too many CAN filters (%d, at most 16)", nids);
        goto fail_quiet;
    }
    for (int i = 0; i < nids; i++) {
        flt[i].can_id = (canid_t)ids[i];
        flt[i].can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG; /* standard data frames only */
    }
    /* ids NULL: no filter, every frame (hrl-can-probe); else exactly these */
    if (ids && setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, nids ? flt : NULL,
                          (socklen_t)(nids * sizeof flt[0])) < 0) {
        what = "setsockopt(CAN_RAW_FILTER)";
        goto fail;
    }
    can_err_mask_t em = err_mask;
    if (em && setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &em, sizeof em) < 0) {
        what = "setsockopt(CAN_RAW_ERR_FILTER)";
        goto fail;
    }
    int lb = loopback ? 1 : 0;
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_LOOPBACK, &lb, sizeof lb) < 0) {
        what = "setsockopt(CAN_RAW_LOOPBACK)";
        goto fail;
    }
    /* never this socket's own frames back (the kernel's default, said explicitly: the driver must
     * not read its commands as traffic; on reply_id = motor they share the motors' ids) */
    int own = 0;
    if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own) < 0) {
        what = "setsockopt(CAN_RAW_RECV_OWN_MSGS)";
        goto fail;
    }
    unsigned idx = if_nametoindex(ifname);
    if (!idx) {
        snprintf(err, errlen, "CAN interface '%s': %s", ifname, strerror(errno));
        goto fail_quiet;
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = (int)idx;
    if (bind(fd, (struct sockaddr *)&addr, sizeof addr) < 0) {
        what = "bind";
        goto fail;
    }
    if (nonblock(fd) < 0) {
        what = "fcntl(O_NONBLOCK)";
        goto fail;
    }
    t->fd = fd;
    t->kind = HRL_CAN_TP_SOCKETCAN;
    return 0;
fail:
    snprintf(err, errlen, "%s on %s: %s", what, ifname, strerror(errno));
fail_quiet:
    close(fd);
    return -1;
}

int hrl_can_tp_pair(hrl_can_tp_t *a, hrl_can_tp_t *b)
{
    int sv[2];
    if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, sv) < 0) return -1;
    if (nonblock(sv[0]) < 0 || nonblock(sv[1]) < 0) {
        close(sv[0]);
        close(sv[1]);
        return -1;
    }
    *a = (hrl_can_tp_t){.fd = sv[0], .kind = HRL_CAN_TP_SEQPACKET};
    *b = (hrl_can_tp_t){.fd = sv[1], .kind = HRL_CAN_TP_SEQPACKET};
    return 0;
}

static int unix_addr(struct sockaddr_un *a, const char *path, char *err, size_t errlen)
{
    memset(a, 0, sizeof *a);
    a->sun_family = AF_UNIX;
    if (strlen(path) >= sizeof a->sun_path) {
        snprintf(err, errlen, "unix socket path too long: %s", path);
        return -1;
    }
    memcpy(a->sun_path, path, strlen(path) + 1);
    return 0;
}

int hrl_can_tp_listen_unix(int *listen_fd, const char *path, char *err, size_t errlen)
{
    struct sockaddr_un a;
    if (unix_addr(&a, path, err, errlen) < 0) return -1;
    int fd = socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        snprintf(err, errlen, "socket(AF_UNIX, SOCK_SEQPACKET): %s", strerror(errno));
        return -1;
    }
    unlink(path); /* a stale socket file from an earlier run */
    if (bind(fd, (struct sockaddr *)&a, sizeof a) < 0 || listen(fd, 1) < 0 || nonblock(fd) < 0) {
        snprintf(err, errlen, "listen on %s: %s", path, strerror(errno));
        close(fd);
        return -1;
    }
    *listen_fd = fd;
    return 0;
}

int hrl_can_tp_accept_unix(hrl_can_tp_t *t, int listen_fd)
{
    int fd = accept4(listen_fd, NULL, NULL, SOCK_CLOEXEC | SOCK_NONBLOCK);
    if (fd < 0) return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR ? 0 : -1;
    *t = (hrl_can_tp_t){.fd = fd, .kind = HRL_CAN_TP_UNIX};
    return 1;
}

int hrl_can_tp_connect_unix(hrl_can_tp_t *t, const char *path, char *err, size_t errlen)
{
    struct sockaddr_un a;
    t->fd = -1;
    t->kind = HRL_CAN_TP_NONE;
    if (unix_addr(&a, path, err, errlen) < 0) return -1;
    int fd = socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
    if (fd < 0) {
        snprintf(err, errlen, "socket(AF_UNIX, SOCK_SEQPACKET): %s", strerror(errno));
        return -1;
    }
    if (connect(fd, (struct sockaddr *)&a, sizeof a) < 0 || nonblock(fd) < 0) {
        snprintf(err, errlen, "connect to %s: %s", path, strerror(errno));
        close(fd);
        return -1;
    }
    *t = (hrl_can_tp_t){.fd = fd, .kind = HRL_CAN_TP_UNIX};
    return 0;
}

int hrl_can_tp_open_spec(hrl_can_tp_t *t, const char *spec, const int *ids, int nids,
                         unsigned err_mask, char *err, size_t errlen)
{
    if (!strncmp(spec, "unix:", 5)) return hrl_can_tp_connect_unix(t, spec + 5, err, errlen);
    /* loopback on: other sockets of this host (candump on the robot) see the commands */
    return hrl_can_tp_open(t, spec, ids, nids, err_mask, 1, err, errlen);
}

int hrl_can_tp_send(hrl_can_tp_t *t, const struct can_frame *f)
{
    for (;;) {
        ssize_t n = write(t->fd, f, sizeof *f);
        if (n == (ssize_t)sizeof *f) return 1;
        if (n >= 0) {
            errno = EIO;
            return -1;
        }
        if (errno == EINTR) continue;
        if (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS) return 0;
        return -1;
    }
}

int hrl_can_tp_recv(hrl_can_tp_t *t, struct can_frame *f)
{
    for (;;) {
        ssize_t n = read(t->fd, f, sizeof *f);
        if (n == (ssize_t)sizeof *f) return 1;
        if (n == 0) {
            errno = 0;
            return -1;
        }
        if (n > 0) { /* a short record is not a frame; CAN FD frames are not asked for */
            errno = EPROTO;
            return -1;
        }
        if (errno == EINTR) continue;
        if (errno == EAGAIN || errno == EWOULDBLOCK) return 0;
        return -1;
    }
}

void hrl_can_tp_close(hrl_can_tp_t *t)
{
    if (t->fd >= 0) close(t->fd);
    t->fd = -1;
    t->kind = HRL_CAN_TP_NONE;
}

int hrl_can_tp_link_up(const hrl_can_tp_t *t, const char *ifname)
{
    if (t->kind != HRL_CAN_TP_SOCKETCAN || t->fd < 0) return -1;
    struct ifreq ifr;
    memset(&ifr, 0, sizeof ifr);
    snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", ifname);
    if (ioctl(t->fd, SIOCGIFFLAGS, &ifr) < 0) return -1;
    return (ifr.ifr_flags & IFF_UP) ? 1 : 0;
}
