"""jaco2-node (the minimal board) keeps one clock for its control and its
plant: a node process that is held up (here SIGSTOP/SIGCONT, on a loaded
machine or under qemu the scheduler) catches up with ticks microseconds apart,
and the plant still moves one period in each. A control that took the wall
clock then read a period of motion over a few microseconds: velocity
estimates far above the cap, current bursts at the cap while holding, 0.2 deg
of chatter (what once failed e2e_master under qemu). Driven by the host master
(build/bin/jaco2-master-demo), observed with python-can and the DBC.
"""
from __future__ import annotations

import signal
import subprocess
import threading
import time

import can
import cantools

from conftest import BIN, ROOT, Bus

import jaco2_arm

DBC = ROOT / "firmware" / "od" / "dbc" / "jaco2_standard.dbc"


def test_a_held_up_node_never_reads_a_speed_past_its_cap() -> None:
    bus = Bus()
    nodes = {i: subprocess.Popen([str(BIN / "jaco2-node"), "--bus", f"sim:{bus.path}", "--id", str(i)],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
             for i in range(1, 10)}
    db = cantools.database.load_file(str(DBC))
    tpdo1, tpdo2 = db.get_message_by_name("TPDO1_node2"), db.get_message_by_name("TPDO2_node2")
    seen = {"v": [], "pos": None}
    done = threading.Event()
    watcher = can.Bus(interface="jaco2sim", channel=bus.path)

    def watch() -> None:
        while not done.is_set():
            m = watcher.recv(0.2)
            if m is None:
                continue
            if m.arbitration_id == tpdo2.frame_id:
                seen["v"].append(tpdo2.decode(m.data)["Velocity_actual_value"])
            elif m.arbitration_id == tpdo1.frame_id:
                seen["pos"] = tpdo1.decode(m.data)["Position_actual_value"]

    thread = threading.Thread(target=watch)
    thread.start()
    log = bus.dir / "master.out"
    try:
        time.sleep(0.5)
        # timeouts for a loaded machine: the node held up is not lost (3 s)
        master = subprocess.Popen([str(BIN / "jaco2-master-demo"), "--bus", f"sim:{bus.path}",
                                   "--heartbeat-timeout", "3000", "--host-watch", "4000",
                                   "--sdo-timeout", "1000", "--speed", "0.5", "--hold", "1",
                                   "joint", "2", "250"],
                                  stdout=open(log, "w"), stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 60
        while '"bringup_ok"' not in log.read_text():
            assert master.poll() is None and time.monotonic() < deadline, log.read_text()
            time.sleep(0.05)
        time.sleep(0.5)                      # joint 2 under way: 70 deg at half its cap
        for _ in range(20):                  # held up 30 ms, twenty times
            nodes[2].send_signal(signal.SIGSTOP)
            time.sleep(0.03)
            nodes[2].send_signal(signal.SIGCONT)
            time.sleep(0.1)
        assert master.wait(timeout=60) == 0, log.read_text()
        time.sleep(0.2)
    finally:
        done.set()
        thread.join()
        watcher.shutdown()
        for p in nodes.values():
            p.send_signal(signal.SIGCONT)
            p.send_signal(signal.SIGTERM)
        for p in nodes.values():
            p.wait(timeout=10)
        bus.stop()
    cap = jaco2_arm.SPEED_CAP_MDEG_S["big"] / 1000.0
    assert len(seen["v"]) > 100, f"only {len(seen['v'])} velocities of node 2 seen"
    fastest = max(abs(v) for v in seen["v"])
    assert fastest <= cap, f"node 2 read {fastest:.1f} deg/s, its cap is {cap:.1f} deg/s"
    assert seen["pos"] is not None and abs(seen["pos"] - 250.0) < 1.0, f"joint 2 ended at {seen['pos']}"
