/* The CAN transport hrl-can and the virtual robot talk through: a raw SocketCAN socket on a named
 * interface, or one end of a socketpair(AF_UNIX, SOCK_SEQPACKET) carrying struct can_frame, which
 * the tests and benches put in its place. Both are non-blocking file descriptors to poll(). */
#ifndef HRL_DRIVERS_CAN_TRANSPORT_H
#define HRL_DRIVERS_CAN_TRANSPORT_H

#include <linux/can.h>
#include <stddef.h>

typedef enum { HRL_CAN_TP_NONE = 0, HRL_CAN_TP_SOCKETCAN, HRL_CAN_TP_SEQPACKET, HRL_CAN_TP_UNIX }
    hrl_can_tp_kind_t;

typedef struct {
    int fd;
    hrl_can_tp_kind_t kind;
} hrl_can_tp_t;

/* PF_CAN/SOCK_RAW/CAN_RAW bound to ifname, receiving only `ids` (standard 11-bit, exact match; ids
 * NULL: every frame) and,
 * when err_mask is non-zero, the error frames of that class mask (CAN_RAW_ERR_FILTER). loopback
 * (CAN_RAW_LOOPBACK) on: other sockets of this host (candump) see the frames sent; off: they do
 * not. CAN_RAW_RECV_OWN_MSGS is always off: this socket never reads its own frames back. 0, or -1
 * with a reason in err. */
int hrl_can_tp_open(hrl_can_tp_t *t, const char *ifname, const int *ids, int nids,
                    unsigned err_mask, int loopback, char *err, size_t errlen);
/* Two connected ends of a socketpair. 0 or -1 (errno set). */
int hrl_can_tp_pair(hrl_can_tp_t *a, hrl_can_tp_t *b);
/* The socketpair's stand-in between processes: a SOCK_SEQPACKET unix socket at `path`, carrying the
 * same struct can_frame records. The virtual robot listens (one peer at a time), hrl-can connects.
 * Both 0 or -1 with a reason in err. */
int hrl_can_tp_listen_unix(int *listen_fd, const char *path, char *err, size_t errlen);
int hrl_can_tp_accept_unix(hrl_can_tp_t *t, int listen_fd); /* 1 a peer, 0 none yet, -1 error */
int hrl_can_tp_connect_unix(hrl_can_tp_t *t, const char *path, char *err, size_t errlen);
/* "unix:PATH" connects there; anything else is a SocketCAN interface name (hrl_can_tp_open, with
 * loopback on: candump on the robot sees hrl-can's commands). */
int hrl_can_tp_open_spec(hrl_can_tp_t *t, const char *spec, const int *ids, int nids,
                         unsigned err_mask, char *err, size_t errlen);

/* 1 sent, 0 the queue is full (EAGAIN/ENOBUFS: the frame is dropped), -1 another error (errno). */
int hrl_can_tp_send(hrl_can_tp_t *t, const struct can_frame *f);
/* 1 a frame read, 0 none waiting, -1 an error or the other end closed (errno, 0 for closed). */
int hrl_can_tp_recv(hrl_can_tp_t *t, struct can_frame *f);
void hrl_can_tp_close(hrl_can_tp_t *t);
/* A SocketCAN transport's interface: 1 up (IFF_UP), 0 down, -1 unknown (not SocketCAN, an error). */
int hrl_can_tp_link_up(const hrl_can_tp_t *t, const char *ifname);

#endif
