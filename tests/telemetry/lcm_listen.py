"""How the suites and benches listen to LCM without losing a message to
their own slowness: LCM keeps up to 30 messages for a slow handler and drops
the next silently (lcm_subscription_t's queue; 30 ms at 1 kHz), and the
kernel's receive buffer is net.core.rmem_default (208 kB, about 90 statuses)
unless the URL asks more. A listener here asks for a queue of 60 s at 1 kHz
and a 4 MiB buffer (recv_buf_size, within net.core.rmem_max), so that a
status missing from what it recorded is the daemon's, not the listener's.
Imported by telem_support.py (the suites' Recorder) and
tests/bench/lcm_statuses.py."""

QUEUE = 60000            # messages LCM may hold for one handler
RECV_BUF = 4 * 1024 * 1024


def with_recv_buf(url):
    """url with recv_buf_size=RECV_BUF, unless it asks a size of its own."""
    if "recv_buf_size=" in url:
        return url
    return url + ("&" if "?" in url else "?") + "recv_buf_size=%d" % RECV_BUF


def subscribe(lc, channel, handler):
    """lc.subscribe with a queue of QUEUE messages."""
    sub = lc.subscribe(channel, handler)
    sub.set_queue_capacity(QUEUE)
    return sub
