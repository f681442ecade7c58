"""LCM smoke test: one message each way between the Python module and the C
library, kept on the machine (ttl=0, on lo, in the caller's network namespace).

Run by tests/lcm/run.sh inside its own network namespace."""
import os
import subprocess
import sys
import time

import lcm
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "telemetry"))
from telem_support import project_lcm_url  # noqa: E402  (the URL's one source: telemetry.hpp)
import lcm_listen  # noqa: E402

URL = os.environ.get("JACO2_LCM_URL") or project_lcm_url()
ECHO = os.path.join(os.path.dirname(__file__), "..", "..", "build", "tests", "lcm_echo")


def _wait_for(lc, channel, timeout_s):
    got = []
    sub = lc.subscribe(channel, lambda ch, data: got.append((ch, data)))
    try:
        deadline = time.monotonic() + timeout_s
        while not got and time.monotonic() < deadline:
            lc.handle_timeout(100)
    finally:
        lc.unsubscribe(sub)
    return got


def test_url_keeps_traffic_on_the_machine():
    assert "ttl=0" in URL


def test_python_publishes_and_receives_its_own_message():
    lc = lcm.LCM(URL)
    got = []
    sub = lc.subscribe("JACO2_SMOKE_SELF", lambda ch, data: got.append(data))
    lc.publish("JACO2_SMOKE_SELF", b"\x01\x02\x03")
    deadline = time.monotonic() + 3
    while not got and time.monotonic() < deadline:
        lc.handle_timeout(100)
    lc.unsubscribe(sub)
    assert got == [b"\x01\x02\x03"]


def test_c_library_answers_python():
    echo = subprocess.Popen([ECHO, URL, "JACO2_SMOKE_REQ", "JACO2_SMOKE_REP", "1"],
                            stdout=subprocess.PIPE, text=True)
    try:
        assert echo.stdout.readline().strip() == "ready"
        lc = lcm.LCM(URL)
        got = []
        sub = lc.subscribe("JACO2_SMOKE_REP", lambda ch, data: got.append(data))
        payload = bytes(range(64))
        deadline = time.monotonic() + 5
        while not got and time.monotonic() < deadline:
            lc.publish("JACO2_SMOKE_REQ", payload)
            lc.handle_timeout(200)
        lc.unsubscribe(sub)
        assert got and got[0] == payload[::-1]
        assert echo.wait(timeout=5) == 0
    finally:
        if echo.poll() is None:
            echo.kill()


def test_bad_url_is_refused():
    with pytest.raises(Exception):
        lcm.LCM("nosuchprovider://nowhere")


def _burst_behind_a_stalled_handler(listen):
    """500 messages of 400 bytes published at once while the handler sleeps
    0.3 s on the first: how many the listener gets (listen: True for
    lcm_listen's queue and receive buffer, False for LCM's defaults)."""
    rx = lcm.LCM(lcm_listen.with_recv_buf(URL) if listen else URL)
    got = []

    def handler(_ch, data):
        if not got:
            time.sleep(0.3)
        got.append(data)
    if listen:
        sub = lcm_listen.subscribe(rx, "JACO2_SMOKE_BURST", handler)
    else:
        sub = rx.subscribe("JACO2_SMOKE_BURST", handler)
    tx = lcm.LCM(URL)
    for k in range(500):
        tx.publish("JACO2_SMOKE_BURST", k.to_bytes(4, "little") + bytes(396))
    deadline = time.monotonic() + 5
    while len(got) < 500 and time.monotonic() < deadline:
        rx.handle_timeout(100)
    rx.unsubscribe(sub)
    return [int.from_bytes(d[:4], "little") for d in got]


def test_lcm_defaults_drop_a_burst_behind_a_slow_handler():
    # why the suites listen through lcm_listen: with LCM's queue of 30 a
    # handler that stalls loses messages silently
    got = _burst_behind_a_stalled_handler(listen=False)
    assert len(got) < 500


def test_a_listener_of_lcm_listen_keeps_the_whole_burst():
    # the suites' Recorder and the benches listen so: every message, in order
    assert _burst_behind_a_stalled_handler(listen=True) == list(range(500))
