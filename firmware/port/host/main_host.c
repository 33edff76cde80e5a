/*
 * Host port: the controller as a process on a CAN transport, for software-in-the-loop.
 *
 *   snake_ctrl --can fd:N     an inherited SOCK_SEQPACKET socket whose records are one or
 *                             more (up to SNAKE_BATCH_MAX) Linux 16-byte struct can_frame (no
 *                             kernel CAN needed); the replies to a record go out as one record
 *                             too, so a scan costs one read and one write each way
 *   snake_ctrl --can vcan0    a SocketCAN CAN_RAW socket on that interface
 *
 * Reads frames until the peer closes the transport (exit 0) or SIGTERM; the cost in
 * CTRL_STATUS is the control step's wall time in microseconds (CLOCK_MONOTONIC).
 */
#define _DEFAULT_SOURCE /* struct ifreq, ioctl: Linux networking beyond POSIX */
#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "snake_app.h"

#define SNAKE_BATCH_MAX 64 /* frames a record, as hil_sim/socketpair_bus.py's BATCH_MAX */

static int snake_fd = -1;
static int snake_batching;                          /* socketpair: replies are gathered */
static struct can_frame snake_out[SNAKE_BATCH_MAX]; /* replies gathered while a record is handled */
static size_t snake_out_count;

/* Write the gathered replies as one record; the number of frames that did not go out (a
 * short write: the peer is gone or the bus is full). */
static uint32_t host_flush(void)
{
    size_t count = snake_out_count;
    size_t n = count * sizeof(struct can_frame);
    snake_out_count = 0u;
    return n == 0u || write(snake_fd, snake_out, n) == (ssize_t)n ? 0u : (uint32_t)count;
}

static int host_send(void *ctx, const snake_frame_t *f)
{
    struct can_frame *cf;
    (void)ctx;
    if (snake_out_count == SNAKE_BATCH_MAX && host_flush() != 0u) {
        return -1;
    }
    cf = &snake_out[snake_out_count++];
    memset(cf, 0, sizeof(*cf));
    cf->can_id = f->id & CAN_SFF_MASK;
    cf->can_dlc = f->len;
    memcpy(cf->data, f->data, 8u);
    return snake_batching || host_flush() == 0u ? 0 : -1; /* CAN_RAW: one frame a write; the core counts a failure */
}

static uint32_t host_now_us(void *ctx)
{
    struct timespec ts;
    (void)ctx;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint32_t)((uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u);
}

static uint32_t host_cost_us(void *ctx, uint32_t begin)
{
    return host_now_us(ctx) - begin;
}

static int open_socketcan(const char *ifname)
{
    struct ifreq ifr;
    struct sockaddr_can addr;
    int fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        fprintf(stderr, "snake_ctrl: no kernel CAN here (%s); use --can fd:N\n", strerror(errno));
        return -1;
    }
    memset(&ifr, 0, sizeof(ifr));
    strncpy(ifr.ifr_name, ifname, IFNAMSIZ - 1);
    if (ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
        fprintf(stderr, "snake_ctrl: no CAN interface %s: modprobe vcan; ip link add dev %s type vcan; ip link set up %s\n",
                ifname, ifname, ifname);
        close(fd);
        return -1;
    }
    memset(&addr, 0, sizeof(addr));
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (bind(fd, (struct sockaddr *)&addr, sizeof(addr)) < 0) {
        fprintf(stderr, "snake_ctrl: cannot bind to %s: %s\n", ifname, strerror(errno));
        close(fd);
        return -1;
    }
    return fd;
}

static void usage(void)
{
    fprintf(stderr, "usage: snake_ctrl --can fd:N | --can IFNAME\n");
}

int main(int argc, char **argv)
{
    static snake_app_t app;
    static struct can_frame in[SNAKE_BATCH_MAX];
    snake_port_t port;
    snake_frame_t f;
    ssize_t n;
    size_t k;
    if (argc != 3 || strcmp(argv[1], "--can") != 0) {
        usage();
        return 2;
    }
    if (strncmp(argv[2], "fd:", 3) == 0) {
        char *end = NULL;
        long v = strtol(argv[2] + 3, &end, 10);
        if (end == argv[2] + 3 || *end != '\0' || v < 0 || v > 65535) {
            usage();
            return 2;
        }
        snake_fd = (int)v;
        snake_batching = 1;
    } else {
        snake_fd = open_socketcan(argv[2]);
        if (snake_fd < 0) {
            return 1;
        }
    }
    port.ctx = NULL;
    port.send = host_send;
    port.cost_begin = host_now_us;
    port.cost_end = host_cost_us;
    snake_app_init(&app, &port);
    for (;;) {
        n = read(snake_fd, in, snake_batching ? sizeof(in) : sizeof(in[0]));
        if (n == 0) {
            return 0; /* the harness closed the bus */
        }
        if (n < 0) {
            if (errno == EINTR) {
                continue;
            }
            if (errno == ECONNRESET) {
                return 0;
            }
            fprintf(stderr, "snake_ctrl: read: %s\n", strerror(errno));
            return 1;
        }
        if ((size_t)n % sizeof(in[0]) != 0u) {
            snake_app_count_port_fault(&app, SNAKE_PORT_BAD_RECORD, 1u); /* not whole struct can_frame: dropped */
            continue;
        }
        for (k = 0u; k < (size_t)n / sizeof(in[0]); k++) {
            if ((in[k].can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0u) {
                snake_app_count_port_fault(&app, SNAKE_PORT_NOT_CLASSIC, 1u); /* not a classic data frame */
                continue;
            }
            f.id = in[k].can_id & CAN_SFF_MASK;
            f.len = in[k].can_dlc;
            memcpy(f.data, in[k].data, 8u);
            (void)snake_app_on_frame(&app, &f);
        }
        snake_app_count_port_fault(&app, SNAKE_PORT_TX_FAILURE, host_flush()); /* replies that did not go out */
    }
}
