"""The fault campaign's scenarios and their expected outcome: the one place
where what each event must do is written down (docs/safety.md, the reaction
table, says why). tests/faults/campaign.py runs them.

Every scenario starts jaco2-sim (nine node processes with the arm's physics)
at POSE, where gravity loads joints 2, 3 and 5, brings the arm up with the
host daemon, injects its event at EVENT_S (bus time, seconds), watches,
recovers by the documented command (LCM KIND_FAULT_RESET, or a new daemon
where the old one is gone), and issues one more move, which must be
accepted and carried out.

Fields of a scenario:
  name       the event (the table's first column)
  clock      "lockstep" (jaco2-sim -c lockstep -H 1, the daemon and the
             command line with --clock lockstep: deterministic per seed up to
             the campaign's own commands) or "real" (real time)
  sim_args   extra jaco2-sim options; "{T}" is replaced by EVENT_S
  node_processes  True: a process per node (the scenario kills one); else in
             lockstep the nine nodes run in one process with the bus
  bus_args   if given, the campaign starts jaco2-bus itself with these options
             (jaco2-sim uses the bus it finds)
  action     what campaign.py does at EVENT_S (see Run.act_* there)
  let_go     joints (1-6) the table lets go: exempt from the hold and limit
             checks after the event; nodes (1-9) exempt from "every drive
             back" after the recovery when `gone` says so
  gone       nodes that cannot come back (killed, or a permanent sensor
             fault): not required to be enabled after the recovery
  emcy       (node, EMCY name) EMCY frames that must be on the bus after the
             event; node 0 = every node 1-9; the name is one of
             firmware/od/jaco2_od.py's EMCY list (the one source of the codes)
  lcm        (kind name, node or None[, EMCY name]) events that must be on
             JACO2_EVENT after the event (kind names of jaco2.event_t)
  enabled    "always": every drive must stay operation enabled throughout
             (a normal state, not a fault)
  next_move  the move after the recovery: {joint: delta_deg from POSE}
  err_behaviour  (txerr) written to the failing node's 0x1029 sub 1 before the event
  event_after_s  a fault jaco2-sim injects ("{T}") this long after EVENT_S,
             while the action (move_then_wait: MID_MOVE) is under way
  nmt_after  (txerr) the NMT state (heartbeat byte) the failing node tells once
             the fault is gone, before the recovery command
  suite      False: only in `make faults` (run.sh --all), not in make test
"""

# joint 2 at 230, joint 3 at 120, joint 5 at 120: gravity loads 2, 3 and 5
POSE = (180.0, 230.0, 120.0, 180.0, 120.0, 180.0)
EVENT_S = 5.0          # bring-up and the move to the pose: done by about 2-3 s; the campaign
                       # is no lockstep participant, so a loaded machine delays its pose move
STOP_S = 1.5           # the controlled stop ends this long after the event
HOLD_DEG = 1.0         # no joint moves more than this after the stop ends
LIMIT_DEG = 0.5        # no joint past its software limit by more than this
OBSERVE_S = 3.0        # watched after the event before the recovery
TXERR_NODE = 5         # the node whose transmitter fails (joint 5: loaded by gravity at POSE)
TXERR_SOME_PCT = 20    # a failing share above 1 in 9: the counter creeps to bus-off
STUCK_NODE = 3         # the node whose transceiver is stuck dominant
BABBLE_NODE = 9        # the node that babbles
BABBLE_ID = 0x001      # ... with this identifier (CiA 301 reserved: no node takes it)
FINGER_CAP_MARGIN = 1.01  # finger current <= 1.01 x rated (sim_scenarios' margin)
MID_MOVE_S = 0.8       # a fault during a move: this long after the move is sent
MID_MOVE = {2: -40.0, 4: 90.0}   # ... the move (deg from POSE): about 1.2 and 1.9 s at the caps
MOVING_DEG = 0.5       # ... a joint of it moved at least this in the 0.2 s before the fault

ALL = 0
NMT_AFTER_S = 0.5      # txerr with nmt_after: watched this long after the fault ends
                       # (the node's heartbeat: 0x1017, 100 ms) before the recovery command

SCENARIOS = [
    dict(name="finger on object", clock="lockstep", sim_args=["-o", "1:10"],
         action="close_fingers", let_go=(), gone=(),
         emcy=[(7, "STALL")], lcm=[("KIND_EMCY", 7, "STALL")], enabled="always",
         next_move={1: 5.0}),
    dict(name="host cut 1 s", clock="lockstep", sim_args=[],
         action="cut_host", let_go=(), gone=(),
         emcy=[(ALL, "HB_LOSS")], lcm=[("KIND_NODE_LOST", None)],
         next_move={1: 5.0}),
    # real time (SIGSTOP of a lockstep participant would stop the bus's time),
    # hence only in `make faults`: the sanitized nodes on a loaded machine fall
    # behind real time and moving joints can trip their accelerometer check
    # (EMCY 0x7300, byte 3 = 6), which is not the event under test
    dict(name="host frozen 1 s (real time)", clock="real", sim_args=[], suite=False,
         action="freeze_host", let_go=(), gone=(),
         emcy=[(ALL, "HB_LOSS")], lcm=[], next_move={1: 5.0}),
    dict(name="host killed", clock="lockstep", sim_args=[],
         action="kill_host", let_go=(), gone=(),
         emcy=[(ALL, "HB_LOSS")], lcm=[], next_move={1: 5.0}),
    dict(name="host SIGTERM", clock="lockstep", sim_args=[],
         action="term_host", let_go=(), gone=(),
         emcy=[], lcm=[], next_move={1: 5.0}),
    dict(name="one-shot command exits", clock="lockstep", sim_args=[],
         action="one_shot", let_go=(), gone=(),
         emcy=[], lcm=[], next_move={1: 5.0}),
    dict(name="sensor fault joint 2 encoder", clock="lockstep",
         sim_args=["-f", "sensor:2:encoder@{T}"], action="wait",
         let_go=(2,), gone=(2,),
         emcy=[(2, "SENSOR")], lcm=[("KIND_EMCY", 2, "SENSOR"), ("KIND_FAULT", 2)], next_move={1: 5.0}),
    # the same while joints 2 and 4 move (event_after_s: the fault that long
    # after EVENT_S, when action move_then_wait sends MID_MOVE): joint 2's
    # output off mid-move, joint 4 brought to a controlled stop within the
    # caps, and it and the rest hold
    dict(name="sensor fault joint 2 encoder mid-move", clock="lockstep",
         sim_args=["-f", "sensor:2:encoder@{T}"], event_after_s=MID_MOVE_S,
         action="move_then_wait", let_go=(2,), gone=(2,),
         emcy=[(2, "SENSOR")], lcm=[("KIND_EMCY", 2, "SENSOR"), ("KIND_FAULT", 2)], next_move={1: 5.0}),
    dict(name="sensor fault joint 3 temperature", clock="lockstep",
         sim_args=["-f", "sensor:3:temp@{T}"], action="wait",
         let_go=(3,), gone=(3,),
         emcy=[(3, "SENSOR")], lcm=[("KIND_EMCY", 3, "SENSOR"), ("KIND_FAULT", 3)], next_move={1: 5.0}),
    dict(name="node killed mid-move", clock="lockstep", sim_args=[], node_processes=True,
         action="kill_node_mid_move", let_go=(1,), gone=(1,),
         emcy=[], lcm=[("KIND_NODE_LOST", 1)], next_move={4: 5.0}),
    dict(name="frame loss 5 %", clock="lockstep", sim_args=["-f", "drop:5"],
         action="wait", let_go=(), gone=(), emcy=[], lcm=[], next_move={1: 5.0}),
    # bit errors in 2 % of the attempts from the start, bring-up included: each
    # is destroyed by an error frame and sent again (docs/simbus.md, "Errors"),
    # so nothing is lost but wire time; the transmitters' error counters stay
    # low (8 up per error, 1 down per frame)
    dict(name="bit errors 2 %", clock="lockstep", sim_args=["-f", "corrupt:2"],
         action="wait", let_go=(), gone=(), emcy=[], lcm=[], next_move={1: 5.0}),
    # node 5's transmitter fails (every attempt a bit error): error passive,
    # bus-off, recovery, bus-off again; the master hears nothing of it, calls
    # it lost and holds the others; node 5 itself holds (it hears the master
    # between its bus-offs); when the fault is gone the recovery brings it back
    dict(name="node 5 transmitter fails (bus-off)", clock="lockstep", sim_args=[],
         action="txerr", let_go=(), gone=(), emcy=[(5, "BUS_OFF_RECOVERED")],
         lcm=[("KIND_NODE_LOST", 5)], nmt_after=0x7F, next_move={1: 5.0}),
    # the same with node 5's 0x1029 sub 1 (its NMT state on a communication
    # error) written before the event: 1 no change (it stays operational, its
    # TPDOs say it holds powered as soon as its frames get through), 2 stopped
    # (no PDO, no SDO, no EMCY: the hold is judged on the position after the recovery).
    # nmt_after: the state its heartbeat tells between the end of the fault
    # and the recovery command (0 above, the default: pre-operational)
    dict(name="node 5 bus-off, 0x1029 = 1 (no change)", clock="lockstep", sim_args=[],
         action="txerr", err_behaviour=1, nmt_after=0x05, let_go=(), gone=(),
         emcy=[(5, "BUS_OFF_RECOVERED")], lcm=[("KIND_NODE_LOST", 5)], next_move={1: 5.0}),
    # stopped: no EMCY either (CiA 301), so no 0x8140 after the recovery; the
    # master hears the state in the heartbeat (node 5 left operational)
    dict(name="node 5 bus-off, 0x1029 = 2 (stopped)", clock="lockstep", sim_args=[],
         action="txerr", err_behaviour=2, nmt_after=0x04, let_go=(), gone=(),
         emcy=[], lcm=[("KIND_NODE_LOST", 5)], next_move={1: 5.0}),
    # node 5's transmitter fails one attempt in TXERR_SOME_PCT: its transmit
    # counter creeps up (8 up per error, 1 down per frame) past 128 -- error
    # passive, told by EMCY 0x8120 (a limit: no stop) -- and past 255: bus-off;
    # the node stops and holds by itself, recovers, says 0x8140, and the
    # master holds the others; the cycle repeats until the fault is gone
    dict(name="node 5 bit errors 20 % (passive, bus-off, recovery)", clock="lockstep",
         sim_args=[], action="txerr", txerr_pct=TXERR_SOME_PCT, let_go=(), gone=(),
         emcy=[(5, "CAN_PASSIVE"), (5, "BUS_OFF_RECOVERED")],
         lcm=[("KIND_EMCY", 5, "CAN_PASSIVE"), ("KIND_EMCY", 5, "BUS_OFF_RECOVERED"),
              ("KIND_QUICK_STOP", None)], next_move={1: 5.0}),
    # node 3's transceiver stuck dominant: no frame gets through, every node
    # (and the host) with something to send goes bus-off, every drive stops
    # and holds by itself; released, every node recovers and says 0x8140
    dict(name="node 3 transceiver stuck dominant", clock="lockstep", sim_args=[],
         action="stuck", let_go=(), gone=(), emcy=[(ALL, "BUS_OFF_RECOVERED")],
         lcm=[("KIND_NODE_LOST", None)], next_move={1: 5.0}),
    # node 9 babbles 0x001 back to back: it wins every arbitration, the other
    # nodes' frames and the host's starve: the nodes lose the host heartbeat
    # and hold (0x8130, sent once the babbling stops), the master loses them
    dict(name="node 9 babbles 0x001", clock="lockstep", sim_args=[],
         action="babble", let_go=(), gone=(), emcy=[(ALL, "HB_LOSS")],
         lcm=[("KIND_NODE_LOST", None)], next_move={1: 5.0}),
    dict(name="command past a limit", clock="lockstep", sim_args=[],
         action="move_past_limit", let_go=(), gone=(),
         emcy=[], lcm=[("KIND_REFUSED", 0)], enabled="always", next_move={1: 5.0}),
]

LOWERED_CAP_PERMILLE = 200  # joint 2 at 230 deg needs more: it sags
SCENARIOS.append(
    # the joint cannot hold its load: it may sag (let go), but a sag past its
    # software limit must be told (EMCY POS_SAG and its LCM event); the next
    # move brings it back inside
    dict(name="current cap lowered, joint 2 sags", clock="lockstep", sim_args=[],
         action="lower_current_cap", let_go=(2,), gone=(),
         emcy=[(2, "POS_SAG")], lcm=[("KIND_EMCY", 2, "POS_SAG")], next_move={2: 0.0}))

# ---- two measurements of issue 9's "Done when" beside the events ----------------
# (campaign.py --bringup N, --load N; not in SCENARIOS: they have no event)

# Bring-up at 5 % frame loss: jaco2-sim lockstep with `-f drop:5` from the
# start (every frame, SDO configuration included), a seed per run. Held: the
# daemon's "bring-up done" event and all nine drives operation enabled within
# BRINGUP_S of bus time (the daemon tries again every 2 s after a failed
# bring-up; the first-attempt count is told apart). Time to bring-up: from the
# daemon's start to the last drive's TPDO1 statusword "operation enabled".
BRINGUP = dict(name="bring-up at 5 % loss", mode="bringup", clock="lockstep",
               sim_args=["-f", "drop:5"], gone=())
BRINGUP_S = 30.0
BRINGUP_NEED_PCT = 99  # of the runs (Done when: 99 of 100)

# Fault-free under load: jaco2-sim and the daemon in REAL time (the false
# "node lost" of issue 9 was a 164 ms SYNC gap on a loaded machine), with
# LOAD_BURNERS busy loops at normal priority beside the runs (and the other
# run at the same time). The simulated hardware (jaco2-sim: the bus and the
# nine nodes) runs at nice LOAD_SIM_NICE, as a real arm's does not share the
# host's CPU: at the host's priority a loaded machine starves the simulated
# bus itself, which then delivers no frame for 0.4-1 s (measured), and a
# master that hears nothing for its heartbeat timeout is right to call the
# nodes lost. Each run: bring-up, the move to POSE, LOAD_HOLD_S of
# holding, the next move. Held: no node lost, no hold or quick stop, no fault
# and no EMCY, every drive operation enabled throughout, the move arrives.
# Measured: the SYNC gaps on the bus (0x080 in the candump log) and as the
# host saw them (LCM status utime over sync_count), the host's stalls.
LOAD = dict(name="fault-free under load (real time)", mode="load", clock="real",
            sim_args=[], gone=(), next_move={1: 5.0})
LOAD_HOLD_S = 10.0
LOAD_BURNERS = 2
LOAD_SIM_NICE = -10
