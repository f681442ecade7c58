/*
 * test_vcan: SocketCAN raw sockets on a real vcan bus.
 *
 * Run through the vcan runner, which gives vcan0 and vcan1 (both up, mtu 72):
 *
 *   tests/vcan/run.sh build/tests/test_vcan
 *
 * One socket sends, others receive; every frame must arrive with exactly the
 * content sent: classic frames (standard and extended identifiers, DLC 0..8,
 * remote requests), CAN FD frames (every FD length up to 64, with and without
 * bit rate switch), receive filters (mask, range, inverted, several, joined,
 * none), local loopback and own-message reception, interface isolation, and
 * the frames and options the kernel must refuse.
 *
 * "Not received" is shown without waiting on a clock: a witness socket with
 * no filter sees every frame; once it has the last frame sent, any frame the
 * socket under test were to get is already queued there (the kernel hands a
 * frame to all its receivers in one pass, and the process stays on one CPU so
 * frames are handled in the order sent).
 *
 * Each check is counted; the last line is "N passed, N failed" and the exit
 * status is non-zero when a check failed.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <net/if.h>
#include <poll.h>
#include <sched.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <sys/uio.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/raw.h>

/* A frame that must arrive comes within this time even under qemu's TCG. */
#define WAIT_MS 3000

static int n_pass;
static int n_fail;

static void check(bool ok, const char *file, int line, const char *fmt, ...)
	__attribute__((format(printf, 4, 5)));

static void check(bool ok, const char *file, int line, const char *fmt, ...)
{
	va_list ap;

	if (ok) {
		n_pass++;
		return;
	}
	n_fail++;
	printf("FAIL %s:%d: ", file, line);
	va_start(ap, fmt);
	vprintf(fmt, ap);
	va_end(ap);
	printf("\n");
}

#define CHECK(cond, ...) check((cond), __FILE__, __LINE__, __VA_ARGS__)

/* Why a check is about to fail (printed, not counted). */
static void note(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

static void note(const char *fmt, ...)
{
	va_list ap;

	printf("  ");
	va_start(ap, fmt);
	vprintf(fmt, ap);
	va_end(ap);
	printf("\n");
}

/* Setup failures end the suite: nothing after them would mean anything. */
static void fatal(const char *what)
{
	printf("FAIL setup: %s: %s\n", what, strerror(errno));
	printf("test_vcan needs vcan0 and vcan1 (up, mtu 72): run it as "
	       "tests/vcan/run.sh build/tests/test_vcan\n");
	printf("%d passed, %d failed\n", n_pass, n_fail + 1);
	exit(1);
}

static int ifindex_of(const char *name)
{
	unsigned int idx = if_nametoindex(name);

	if (idx == 0)
		fatal(name);
	return (int)idx;
}

static int ifidx_vcan0;
static int ifidx_vcan1;

/* A raw socket bound to ifindex (0: every interface). */
static int open_raw(int ifindex, bool fd_frames)
{
	struct sockaddr_can addr;
	int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
	int on = 1;
	int rcvbuf = 1 << 20;

	if (s < 0)
		fatal("socket(PF_CAN, SOCK_RAW, CAN_RAW)");
	if (fd_frames && setsockopt(s, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof(on)) != 0)
		fatal("setsockopt CAN_RAW_FD_FRAMES");
	/* Bursts must not overflow the receive queue; drops are counted. */
	if (setsockopt(s, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof(rcvbuf)) != 0)
		fatal("setsockopt SO_RCVBUF");
	if (setsockopt(s, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof(on)) != 0)
		fatal("setsockopt SO_RXQ_OVFL");
	memset(&addr, 0, sizeof(addr));
	addr.can_family = AF_CAN;
	addr.can_ifindex = ifindex;
	if (bind(s, (struct sockaddr *)&addr, sizeof(addr)) != 0)
		fatal("bind");
	return s;
}

static void set_int_opt(int s, int opt, int value, const char *name)
{
	if (setsockopt(s, SOL_CAN_RAW, opt, &value, sizeof(value)) != 0)
		fatal(name);
}

static void set_filters(int s, const struct can_filter *f, size_t n)
{
	if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_FILTER, n ? f : NULL,
		       (socklen_t)(n * sizeof(*f))) != 0)
		fatal("setsockopt CAN_RAW_FILTER");
}

/* Writes one frame of size bytes (CAN_MTU or CANFD_MTU); 0 or errno. */
static int send_frame(int s, const struct canfd_frame *f, size_t size)
{
	ssize_t n = write(s, f, size);

	if (n < 0)
		return errno;
	return (size_t)n == size ? 0 : EMSGSIZE;
}

struct rx;
static bool same_frame(const struct canfd_frame *want, size_t want_size, const struct rx *got);
static void describe(char *buf, size_t len, const struct canfd_frame *f, bool fd);

struct rx {
	struct canfd_frame f;
	size_t size;   /* bytes read: CAN_MTU or CANFD_MTU */
	int msg_flags; /* MSG_DONTROUTE: sent by this host; MSG_CONFIRM: by this socket */
	int ifindex;
	uint32_t drops; /* SO_RXQ_OVFL counter */
};

/* 1 when a frame came within timeout_ms (0: only if one is queued), 0 if none. */
static int recv_frame(int s, int timeout_ms, struct rx *r)
{
	struct pollfd p = { .fd = s, .events = POLLIN };
	struct sockaddr_can addr;
	char ctrl[CMSG_SPACE(sizeof(uint32_t))];
	struct iovec iov = { .iov_base = &r->f, .iov_len = sizeof(r->f) };
	struct msghdr msg;
	struct cmsghdr *c;
	ssize_t n;
	int rc = poll(&p, 1, timeout_ms);

	if (rc < 0)
		fatal("poll");
	if (rc == 0)
		return 0;
	memset(r, 0, sizeof(*r));
	memset(&msg, 0, sizeof(msg));
	msg.msg_name = &addr;
	msg.msg_namelen = sizeof(addr);
	msg.msg_iov = &iov;
	msg.msg_iovlen = 1;
	msg.msg_control = ctrl;
	msg.msg_controllen = sizeof(ctrl);
	n = recvmsg(s, &msg, MSG_DONTWAIT);
	if (n < 0)
		fatal("recvmsg");
	r->size = (size_t)n;
	r->msg_flags = msg.msg_flags;
	r->ifindex = addr.can_ifindex;
	for (c = CMSG_FIRSTHDR(&msg); c != NULL; c = CMSG_NXTHDR(&msg, c)) {
		if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL)
			memcpy(&r->drops, CMSG_DATA(c), sizeof(r->drops));
	}
	return 1;
}

/*
 * Receives one frame within timeout_ms and compares it with want; on a
 * mismatch says what came instead. The result is for a CHECK.
 */
static bool got_frame(int s, int timeout_ms, const struct canfd_frame *want, size_t want_size,
		      struct rx *r)
{
	char a[256];

	memset(r, 0, sizeof(*r));
	if (recv_frame(s, timeout_ms, r) != 1) {
		note("no frame came");
		return false;
	}
	if (!same_frame(want, want_size, r)) {
		describe(a, sizeof(a), &r->f, r->size == CANFD_MTU);
		note("received %s (%zu bytes) instead", a, r->size);
		return false;
	}
	return true;
}

/* Reads and drops whatever is queued. */
static void drain(int s)
{
	struct rx r;

	while (recv_frame(s, 0, &r) == 1) {
	}
}

static bool queue_empty(int s)
{
	struct rx r;

	return recv_frame(s, 0, &r) == 0;
}

static void describe(char *buf, size_t len, const struct canfd_frame *f, bool fd)
{
	int off = snprintf(buf, len, "%s%X%s len %u%s [", (f->can_id & CAN_EFF_FLAG) ? "ext " : "",
			   f->can_id & ((f->can_id & CAN_EFF_FLAG) ? CAN_EFF_MASK : CAN_SFF_MASK),
			   (f->can_id & CAN_RTR_FLAG) ? " RTR" : "", f->len,
			   fd ? ((f->flags & CANFD_BRS) ? " FD BRS" : " FD") : "");

	for (unsigned int i = 0; i < f->len && i < CANFD_MAX_DLEN && off > 0 && (size_t)off < len; i++)
		off += snprintf(buf + off, len - (size_t)off, i ? " %02X" : "%02X", f->data[i]);
	if (off > 0 && (size_t)off < len)
		snprintf(buf + off, len - (size_t)off, "]");
}

/*
 * Same frame? Identifier with its flags, length, the payload bytes (none for
 * a remote request) and, for CAN FD, the BRS and ESI flags. The kernel may
 * add CANFD_FDF to a received FD frame: that bit only marks the format.
 */
static bool same_frame(const struct canfd_frame *want, size_t want_size, const struct rx *got)
{
	if (got->size != want_size || got->f.can_id != want->can_id || got->f.len != want->len)
		return false;
	if (want_size == CANFD_MTU &&
	    (got->f.flags & (CANFD_BRS | CANFD_ESI)) != (want->flags & (CANFD_BRS | CANFD_ESI)))
		return false;
	if (want->can_id & CAN_RTR_FLAG)
		return true;
	return memcmp(got->f.data, want->data, want->len) == 0;
}

/* Payload: a pattern that differs per frame and per byte. */
static void fill(struct canfd_frame *f, canid_t id, uint8_t len, unsigned int seed)
{
	memset(f, 0, sizeof(*f));
	f->can_id = id;
	f->len = len;
	for (unsigned int i = 0; i < len; i++)
		f->data[i] = (uint8_t)(seed * 37u + i * 11u + 0x5Au);
}

/*
 * Sends frames[0..n) from tx, then checks that rx receives exactly the frames
 * marked in want[] (all when want is NULL), in order, and nothing else. The
 * witness (no filter, same interface) proves the last frame has passed.
 */
static bool exchange(const char *what, int tx, int rx, int witness, const struct canfd_frame *frames,
		     size_t n, size_t size, const bool *want)
{
	struct rx r;
	char a[256];
	char b[256];
	size_t next = 0;

	for (size_t i = 0; i < n; i++) {
		int err = send_frame(tx, &frames[i], size);

		if (err != 0) {
			describe(a, sizeof(a), &frames[i], size == CANFD_MTU);
			note("%s: send %s: %s", what, a, strerror(err));
			return false;
		}
	}
	if (witness >= 0) {
		size_t seen = 0;

		while (seen < n) {
			if (recv_frame(witness, WAIT_MS, &r) != 1) {
				note("%s: the witness saw %zu of %zu frames", what, seen, n);
				return false;
			}
			seen++;
		}
	}
	for (size_t i = 0; i < n; i++) {
		if (want != NULL && !want[i])
			continue;
		describe(a, sizeof(a), &frames[i], size == CANFD_MTU);
		if (recv_frame(rx, witness >= 0 ? 0 : WAIT_MS, &r) != 1) {
			note("%s: %s not received (%zu frames came before)", what, a, next);
			return false;
		}
		if (!same_frame(&frames[i], size, &r)) {
			describe(b, sizeof(b), &r.f, r.size == CANFD_MTU);
			note("%s: sent %s, received %s (%zu bytes)", what, a, b, r.size);
			return false;
		}
		if (r.drops != 0) {
			note("%s: %u frames dropped by the receive queue", what, r.drops);
			return false;
		}
		next++;
	}
	if (recv_frame(rx, 0, &r) == 1) {
		describe(b, sizeof(b), &r.f, r.size == CANFD_MTU);
		note("%s: received %s, which it must not", what, b);
		return false;
	}
	return true;
}

/* ---- the bus itself ------------------------------------------------------- */

static void test_interfaces(void)
{
	const char *names[] = { "vcan0", "vcan1" };
	int s = socket(AF_INET, SOCK_DGRAM, 0);

	if (s < 0)
		fatal("socket(AF_INET)");
	for (size_t i = 0; i < 2; i++) {
		struct ifreq ifr;

		memset(&ifr, 0, sizeof(ifr));
		snprintf(ifr.ifr_name, sizeof(ifr.ifr_name), "%s", names[i]);
		bool up = ioctl(s, SIOCGIFFLAGS, &ifr) == 0 && (ifr.ifr_flags & IFF_UP);
		int mtu = ioctl(s, SIOCGIFMTU, &ifr) == 0 ? ifr.ifr_mtu : -1;

		CHECK(up, "%s is up", names[i]);
		CHECK(mtu == (int)CANFD_MTU, "%s has mtu %d (CANFD_MTU), not %d", names[i],
		      (int)CANFD_MTU, mtu);
	}
	close(s);
}

/* ---- classic frames -------------------------------------------------------- */

static void test_classic(canid_t flag, const canid_t *ids, size_t n_ids, const char *what)
{
	struct canfd_frame frames[4 * 9];
	size_t n = 0;
	int tx = open_raw(ifidx_vcan0, false);
	int rx = open_raw(ifidx_vcan0, false);

	for (size_t i = 0; i < n_ids && i < 4; i++) {
		for (uint8_t len = 0; len <= CAN_MAX_DLEN; len++) {
			fill(&frames[n], ids[i] | flag, len, (unsigned int)n);
			n++;
		}
	}
	CHECK(exchange(what, tx, rx, -1, frames, n, CAN_MTU, NULL), "%s: %zu frames received exactly",
	      what, n);
	/* recv_own_msgs is off by default: the sender gets nothing back. */
	CHECK(queue_empty(tx), "%s: the sender received its own frames (recv_own_msgs is off)", what);
	close(tx);
	close(rx);
}

static void test_classic_std(void)
{
	const canid_t ids[] = { 0x000, 0x001, 0x123, CAN_SFF_MASK };

	test_classic(0, ids, 4, "classic, standard ids");
}

static void test_classic_ext(void)
{
	const canid_t ids[] = { 0x00000000, 0x00000800, 0x12345678, CAN_EFF_MASK };

	test_classic(CAN_EFF_FLAG, ids, 4, "classic, extended ids");
}

static void test_rtr(void)
{
	struct canfd_frame frames[18];
	size_t n = 0;
	int tx = open_raw(ifidx_vcan0, false);
	int rx = open_raw(ifidx_vcan0, false);

	for (uint8_t len = 0; len <= CAN_MAX_DLEN; len++) {
		fill(&frames[n], 0x7A5 | CAN_RTR_FLAG, len, 0);
		memset(frames[n].data, 0, sizeof(frames[n].data));
		n++;
		fill(&frames[n], 0x1ABCDE0 | CAN_EFF_FLAG | CAN_RTR_FLAG, len, 0);
		memset(frames[n].data, 0, sizeof(frames[n].data));
		n++;
	}
	CHECK(exchange("remote requests", tx, rx, -1, frames, n, CAN_MTU, NULL),
	      "remote requests (standard and extended, DLC 0..8) received exactly");
	close(tx);
	close(rx);
}

/* A burst: none lost, none reordered, no drop counted by SO_RXQ_OVFL. */
static void test_burst(void)
{
	enum { N = 500 };
	static struct canfd_frame frames[N];
	int tx = open_raw(ifidx_vcan0, false);
	int rx = open_raw(ifidx_vcan0, false);

	for (unsigned int i = 0; i < N; i++)
		fill(&frames[i], (canid_t)(0x100 + (i % 0x600)), (uint8_t)(i % 9), i);
	CHECK(exchange("burst", tx, rx, -1, frames, N, CAN_MTU, NULL),
	      "a burst of %d frames arrives complete and in order", N);
	close(tx);
	close(rx);
}

/* ---- CAN FD ---------------------------------------------------------------- */

static const uint8_t fd_lens[] = { 0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64 };

static void test_fd(void)
{
	struct canfd_frame frames[4 * sizeof(fd_lens)];
	size_t n = 0;
	int tx = open_raw(ifidx_vcan1, true);
	int rx = open_raw(ifidx_vcan1, true);

	for (size_t i = 0; i < sizeof(fd_lens); i++) {
		fill(&frames[n], 0x321, fd_lens[i], (unsigned int)n);
		n++;
		fill(&frames[n], 0x321, fd_lens[i], (unsigned int)n);
		frames[n].flags = CANFD_BRS;
		n++;
		fill(&frames[n], 0x1F000001 | CAN_EFF_FLAG, fd_lens[i], (unsigned int)n);
		n++;
		fill(&frames[n], 0x1F000001 | CAN_EFF_FLAG, fd_lens[i], (unsigned int)n);
		frames[n].flags = CANFD_BRS;
		n++;
	}
	CHECK(exchange("CAN FD on vcan1", tx, rx, -1, frames, n, CANFD_MTU, NULL),
	      "CAN FD: %zu frames (lengths 0..64, with and without BRS) received exactly", n);
	close(tx);
	close(rx);
}

/* An FD socket reads classic frames as CAN_MTU bytes; a classic socket never sees FD frames. */
static void test_fd_mixed(void)
{
	struct canfd_frame classic;
	struct canfd_frame fd;
	struct rx r;
	int tx = open_raw(ifidx_vcan1, true);
	int rx_fd = open_raw(ifidx_vcan1, true);
	int rx_classic = open_raw(ifidx_vcan1, false);

	fill(&classic, 0x42, 8, 1);
	fill(&fd, 0x43, 64, 2);
	fd.flags = CANFD_BRS;
	CHECK(send_frame(tx, &fd, CANFD_MTU) == 0, "send an FD frame on vcan1");
	CHECK(send_frame(tx, &classic, CAN_MTU) == 0, "send a classic frame from an FD socket");
	CHECK(got_frame(rx_fd, WAIT_MS, &fd, CANFD_MTU, &r),
	      "the FD socket receives the FD frame (CANFD_MTU bytes)");
	CHECK(got_frame(rx_fd, WAIT_MS, &classic, CAN_MTU, &r),
	      "the FD socket reads the classic frame as CAN_MTU bytes");
	/* rx_fd had both: rx_classic had its turn at both too. */
	CHECK(got_frame(rx_classic, 0, &classic, CAN_MTU, &r),
	      "the classic socket receives the classic frame first, not the FD one");
	CHECK(queue_empty(rx_classic), "the classic socket receives no FD frame");
	close(tx);
	close(rx_fd);
	close(rx_classic);
}

/* ---- what the kernel refuses ------------------------------------------------ */

static void test_rejected(void)
{
	struct canfd_frame f;
	int classic = open_raw(ifidx_vcan0, false);
	int fd = open_raw(ifidx_vcan1, true);
	int witness = open_raw(0, true);
	struct can_filter half[2] = { { 0x1, CAN_SFF_MASK }, { 0x2, CAN_SFF_MASK } };
	struct sockaddr_can addr;
	int s;
	int rc;

	fill(&f, 0x55, 12, 0);
	CHECK(send_frame(classic, &f, CANFD_MTU) == EINVAL,
	      "an FD frame (72 bytes) on a socket without CAN_RAW_FD_FRAMES: EINVAL");
	fill(&f, 0x55, 9, 0);
	CHECK(send_frame(classic, &f, CAN_MTU) == EINVAL,
	      "a classic frame with 9 data bytes: EINVAL (too long for classic CAN)");
	CHECK(send_frame(fd, &f, CAN_MTU) == EINVAL,
	      "a classic frame with 9 data bytes from an FD socket: EINVAL");
	fill(&f, 0x55, 64, 0);
	f.len = CANFD_MAX_DLEN + 1;
	CHECK(send_frame(fd, &f, CANFD_MTU) == EINVAL, "an FD frame with 65 data bytes: EINVAL");
	fill(&f, 0x55, 8, 0);
	CHECK(send_frame(classic, &f, 10) == EINVAL, "a write of 10 bytes (no frame size): EINVAL");
	CHECK(send_frame(fd, &f, CANFD_MTU + 1) == EINVAL, "a write of 73 bytes: EINVAL");
	/* Nothing of the above reached the bus: the witness's first frame is this one. */
	fill(&f, 0x56, 1, 0);
	CHECK(send_frame(classic, &f, CAN_MTU) == 0, "send a valid frame after the refused ones");
	{
		struct rx r;

		CHECK(got_frame(witness, WAIT_MS, &f, CAN_MTU, &r), "no refused frame reached the bus");
	}
	errno = 0;
	rc = setsockopt(classic, SOL_CAN_RAW, CAN_RAW_FILTER, half, sizeof(half[0]) + 3);
	CHECK(rc != 0 && errno == EINVAL,
	      "a filter list of a size that is no multiple of struct can_filter: EINVAL (got %d, %s)",
	      rc, strerror(errno));
	s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
	if (s < 0)
		fatal("socket");
	memset(&addr, 0, sizeof(addr));
	addr.can_family = AF_CAN;
	addr.can_ifindex = 0x7FFF0000;
	errno = 0;
	rc = bind(s, (struct sockaddr *)&addr, sizeof(addr));
	CHECK(rc != 0 && errno == ENODEV, "bind to an interface that does not exist: ENODEV (got %d, %s)",
	      rc, strerror(errno));
	close(s);
	close(classic);
	close(fd);
	close(witness);
}

/* ---- receive filters ---------------------------------------------------------- */

struct filter_case {
	const char *what;
	struct can_filter filters[2];
	size_t n_filters;
	bool join;
	canid_t ids[6];
	bool want[6];
};

static void test_filters(void)
{
	const struct filter_case cases[] = {
		{ "exact standard id (EFF and RTR bits in the mask)",
		  { { 0x123, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG } },
		  1,
		  false,
		  { 0x123, 0x124, 0x122, 0x123 | CAN_EFF_FLAG, 0x123 | CAN_RTR_FLAG, 0x123 },
		  { true, false, false, false, false, true } },
		{ "standard id without the EFF bit in the mask also matches the extended id",
		  { { 0x123, CAN_SFF_MASK } },
		  1,
		  false,
		  { 0x123, 0x123 | CAN_EFF_FLAG, 0x0123 | CAN_EFF_FLAG | 0x1000, 0x223, 0x124, 0x123 },
		  { true, true, true, false, false, true } },
		{ "a range 0x120..0x12F (mask 0x7F0)",
		  { { 0x120, 0x7F0 | CAN_EFF_FLAG } },
		  1,
		  false,
		  { 0x11F, 0x120, 0x12F, 0x130, 0x125 | CAN_EFF_FLAG, 0x12A },
		  { false, true, true, false, false, true } },
		{ "inverted: everything but 0x123",
		  { { 0x123 | CAN_INV_FILTER, CAN_SFF_MASK | CAN_EFF_FLAG } },
		  1,
		  false,
		  { 0x123, 0x124, 0x000, 0x123 | CAN_EFF_FLAG, 0x123, 0x7FF },
		  { false, true, true, true, false, true } },
		{ "two filters: either one lets a frame in",
		  { { 0x100, CAN_SFF_MASK | CAN_EFF_FLAG }, { 0x200, CAN_SFF_MASK | CAN_EFF_FLAG } },
		  2,
		  false,
		  { 0x100, 0x200, 0x300, 0x101, 0x200, 0x100 },
		  { true, true, false, false, true, true } },
		{ "two joined filters (CAN_RAW_JOIN_FILTERS): both must match",
		  { { 0x100, 0x700 | CAN_EFF_FLAG }, { 0x010, 0x0F0 | CAN_EFF_FLAG } },
		  2,
		  true,
		  { 0x110, 0x120, 0x210, 0x11F, 0x010, 0x110 },
		  { true, false, false, true, false, true } },
		{ "extended ids: J1939-style PGN mask",
		  { { 0x18FF0000 | CAN_EFF_FLAG, 0x1FFF0000 | CAN_EFF_FLAG } },
		  1,
		  false,
		  { 0x18FF1234 | CAN_EFF_FLAG, 0x18FE1234 | CAN_EFF_FLAG, 0x18FF0000, 0x18FFFFFF | CAN_EFF_FLAG,
		    0x08FF1234 | CAN_EFF_FLAG, 0x18FF0001 | CAN_EFF_FLAG },
		  { true, false, false, true, false, true } },
		{ "no filter at all: nothing comes in", { { 0, 0 } }, 0, false,
		  { 0x000, 0x123, 0x7FF, 0x1 | CAN_EFF_FLAG, 0x123 | CAN_RTR_FLAG, 0x7FF },
		  { false, false, false, false, false, false } },
	};
	int tx = open_raw(ifidx_vcan0, false);
	int witness = open_raw(ifidx_vcan0, false);

	for (size_t c = 0; c < sizeof(cases) / sizeof(cases[0]); c++) {
		const struct filter_case *fc = &cases[c];
		struct canfd_frame frames[6];
		int rx = open_raw(ifidx_vcan0, false);

		set_filters(rx, fc->filters, fc->n_filters);
		if (fc->join)
			set_int_opt(rx, CAN_RAW_JOIN_FILTERS, 1, "setsockopt CAN_RAW_JOIN_FILTERS");
		for (size_t i = 0; i < 6; i++) {
			canid_t id = fc->ids[i];

			/* An extended id written without EFF would be cut to 11 bits by the kernel. */
			if (!(id & CAN_EFF_FLAG))
				id &= CAN_SFF_MASK | CAN_RTR_FLAG;
			fill(&frames[i], id, (id & CAN_RTR_FLAG) ? 0 : (uint8_t)(i + 1), (unsigned int)i);
		}
		CHECK(exchange(fc->what, tx, rx, witness, frames, 6, CAN_MTU, fc->want),
		      "filter: %s", fc->what);
		close(rx);
		drain(witness);
	}
	close(tx);
	close(witness);
}

/* ---- loopback and own messages --------------------------------------------------- */

static void test_loopback(void)
{
	struct canfd_frame f;
	struct canfd_frame g;
	struct rx r;
	int a = open_raw(ifidx_vcan0, false);
	int b = open_raw(ifidx_vcan0, false);
	int c = open_raw(ifidx_vcan0, false);

	/* Default: loopback on, own messages off. */
	fill(&f, 0x301, 3, 1);
	CHECK(send_frame(a, &f, CAN_MTU) == 0, "send with the default options");
	CHECK(got_frame(b, WAIT_MS, &f, CAN_MTU, &r),
	      "default loopback: another local socket receives the frame");
	CHECK((r.msg_flags & MSG_DONTROUTE) && !(r.msg_flags & MSG_CONFIRM),
	      "another socket's frame is marked local (MSG_DONTROUTE), not own (MSG_CONFIRM): flags 0x%x",
	      (unsigned int)r.msg_flags);
	CHECK(queue_empty(a), "default recv_own_msgs off: the sender does not receive its frame");
	drain(c);

	/* recv_own_msgs on: the sender gets its own frame back, marked MSG_CONFIRM. */
	set_int_opt(a, CAN_RAW_RECV_OWN_MSGS, 1, "setsockopt CAN_RAW_RECV_OWN_MSGS");
	fill(&f, 0x302, 8, 2);
	CHECK(send_frame(a, &f, CAN_MTU) == 0, "send with recv_own_msgs on");
	CHECK(got_frame(a, WAIT_MS, &f, CAN_MTU, &r), "recv_own_msgs: the sender receives its own frame");
	CHECK((r.msg_flags & MSG_CONFIRM) && (r.msg_flags & MSG_DONTROUTE),
	      "the own frame is marked MSG_CONFIRM and MSG_DONTROUTE: flags 0x%x",
	      (unsigned int)r.msg_flags);
	CHECK(got_frame(b, WAIT_MS, &f, CAN_MTU, &r),
	      "recv_own_msgs: another local socket still receives the frame");
	drain(c);

	/* Loopback off: no local socket receives it, not even the sender. */
	set_int_opt(a, CAN_RAW_LOOPBACK, 0, "setsockopt CAN_RAW_LOOPBACK");
	fill(&f, 0x303, 4, 3);
	fill(&g, 0x304, 4, 4);
	CHECK(send_frame(a, &f, CAN_MTU) == 0, "send with loopback off");
	CHECK(send_frame(c, &g, CAN_MTU) == 0, "send a marker from a third socket");
	CHECK(got_frame(b, WAIT_MS, &g, CAN_MTU, &r),
	      "loopback off: another socket gets the marker, not the frame sent before it");
	CHECK(got_frame(a, 0, &g, CAN_MTU, &r) && queue_empty(a),
	      "loopback off: the sender (recv_own_msgs on) gets only the marker");
	close(a);
	close(b);
	close(c);
}

/* ---- the two interfaces ---------------------------------------------------------- */

static void test_isolation(void)
{
	struct canfd_frame f0;
	struct canfd_frame f1;
	struct rx r;
	int tx0 = open_raw(ifidx_vcan0, true);
	int tx1 = open_raw(ifidx_vcan1, true);
	int rx0 = open_raw(ifidx_vcan0, true);
	int rx1 = open_raw(ifidx_vcan1, true);
	int any = open_raw(0, true);
	bool ok;

	fill(&f0, 0x500, 2, 1);
	fill(&f1, 0x501, 2, 2);
	CHECK(send_frame(tx0, &f0, CAN_MTU) == 0 && send_frame(tx1, &f1, CAN_MTU) == 0,
	      "send one frame on each interface");
	ok = got_frame(any, WAIT_MS, &f0, CAN_MTU, &r);
	CHECK(ok && r.ifindex == ifidx_vcan0,
	      "a socket on every interface gets vcan0's frame, from vcan0 (ifindex %d, got %d)",
	      ifidx_vcan0, r.ifindex);
	ok = got_frame(any, WAIT_MS, &f1, CAN_MTU, &r);
	CHECK(ok && r.ifindex == ifidx_vcan1,
	      "a socket on every interface gets vcan1's frame, from vcan1 (ifindex %d, got %d)",
	      ifidx_vcan1, r.ifindex);
	CHECK(got_frame(rx0, 0, &f0, CAN_MTU, &r) && queue_empty(rx0),
	      "vcan0's socket gets vcan0's frame only");
	CHECK(got_frame(rx1, 0, &f1, CAN_MTU, &r) && queue_empty(rx1),
	      "vcan1's socket gets vcan1's frame only");
	close(tx0);
	close(tx1);
	close(rx0);
	close(rx1);
	close(any);
}

int main(void)
{
	cpu_set_t one;
	int cpu = sched_getcpu();

	setvbuf(stdout, NULL, _IOLBF, 0);
	/* Frames are handled on the CPU that sent them: one CPU keeps them in order. */
	CPU_ZERO(&one);
	CPU_SET((size_t)(cpu >= 0 ? cpu : 0), &one);
	if (sched_setaffinity(0, sizeof(one), &one) != 0)
		fatal("sched_setaffinity");
	ifidx_vcan0 = ifindex_of("vcan0");
	ifidx_vcan1 = ifindex_of("vcan1");

	test_interfaces();
	test_classic_std();
	test_classic_ext();
	test_rtr();
	test_burst();
	test_fd();
	test_fd_mixed();
	test_rejected();
	test_filters();
	test_loopback();
	test_isolation();

	printf("test_vcan: %d passed, %d failed\n", n_pass, n_fail);
	return n_fail == 0 ? 0 : 1;
}
