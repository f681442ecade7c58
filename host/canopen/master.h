/*
 * master.h -- the CANopen master of the JACO2 arm (CiA 301 + CiA 402).
 *
 * One Master drives up to kMaxNodes nodes on one Bus: NMT master, boot-up
 * detection, SDO client (sdo_client.h), heartbeat consumer per node and
 * heartbeat producer (node ID 0x7F, watched by the nodes' 0x1016), EMCY
 * consumer, SYNC producer, PDO configuration over SDO, RPDO encoding and TPDO
 * decoding per the mapping the master configured itself (master_pdo_set()),
 * the CiA 402 state machine of every drive, and the reactions of the safety
 * table (docs/host.md, "Reactions and events"): a lost, rebooted or faulted
 * node, a stalled cycle or a second master cancels the move and HOLDS every
 * other drive (quick stop -> QUICK STOP ACTIVE, powered, 0x605A = 6), reported
 * as an Event; so does a drive that stopped and holds on its own (an EMCY of
 * class comm, or quick stop active it was not asked for), except where the
 * stop needs nothing of the arm (Master::on_self_stop()); limit EMCYs and
 * unknown codes are reported, never a stop. recover() takes the arm back to
 * operation enabled.
 *
 * Threading: single-threaded. Everything happens inside pump*() (and the SDO
 * calls, which pump while they wait): frames are dispatched, timers run (SYNC
 * cycle, heartbeat producer, heartbeat consumers). Time comes from the Clock.
 *
 * Memory: the Master holds fixed-size arrays only; nothing is allocated after
 * construction, and nothing in the SYNC cycle allocates.
 */
#ifndef JACO2_CANOPEN_MASTER_H
#define JACO2_CANOPEN_MASTER_H

#include "bus.h"
#include "latency.h"
#include "protocol.h"
#include "sdo_client.h"

#include "jaco2_pdo_map.hpp"

#include <array>
#include <cstddef>
#include <cstdint>

namespace jaco2::canopen {

constexpr size_t kMaxNodes = 9;
constexpr size_t kPdoMaxEntries = od::kPdoMaxEntries;
constexpr size_t kEventQueue = 64;
constexpr size_t kTextLen = 200;
/* 0x6080 is in rpm of the output: 1 rpm = 360 deg / 60 s, in mdeg/s. */
constexpr int64_t kMdegPerSecPerRpm = 360 * 1000 / 60;

enum class NodeKind : uint8_t { big_joint, small_joint, finger };
/* The seed's assignment: nodes 1-3 big joints, 4-6 small joints, 7-9 fingers. */
NodeKind node_kind(uint8_t node_id);
const char *node_kind_text(NodeKind k);

/* The master's PDO maps are generated from firmware/od/jaco2_pdo.py
 * (build/gen/jaco2_pdo_map.hpp; docs/protocol.md, "PDO map the master
 * configures"): an entry's size and byte offset, a PDO's length and
 * transmission type, for what the master writes, decodes and budgets. */
using PdoEntry = od::PdoMapEntry;
using PdoDef = od::PdoMapDef;
using PdoSet = od::PdoMap;
/* What the master maps on every node: od::kPdoMapDefault. */
const PdoSet &master_pdo_set();
struct MasterConfig;
/* The map the master configures for cfg: cfg.pdo_map if set, else the
 * default when its frame budget
 * fits at cfg's SYNC rate and bitrate, else the first other map of
 * od::kPdoMaps that fits; when none fits, the one with the highest rate
 * within kMaxLoadPercent (frame_budget_ok() then refuses the rate). */
const PdoSet &master_pdo_set(const MasterConfig &cfg);

enum class EventType : uint8_t {
    bootup,          /* a node sent its boot-up message */
    node_lost,       /* heartbeat consumer timeout */
    node_back,       /* a heartbeat after a loss */
    emcy,            /* an EMCY message (code, error register) */
    fault,           /* a drive went to fault */
    quick_stop,      /* a requested stop: every drive quick-stopped and holding */
    drive_enabled,   /* a drive reached operation enabled */
    bringup_ok,
    bringup_failed,
    refused,         /* a request the master would not carry out */
    info,            /* progress of a procedure (torque zero, ...) */
    hold,            /* an event stopped the arm: the other drives hold, powered */
};
const char *event_type_text(EventType t);

struct Event {
    int64_t time_us;
    EventType type;
    uint8_t node;            /* 0 when the event concerns no single node */
    uint16_t code;           /* EMCY / error code, 0 if none */
    uint8_t error_register;
    char text[kTextLen];     /* one line, human-readable, says which node and why */
};

/* What the master knows of one node. Positions in 0.001 deg, velocities in
 * 0.001 deg/s, currents per mille of 0x6075, torque per mille of 0x6076,
 * temperature 0.1 degC, accelerations mm/s^2 (issue 4 units). */
struct NodeState {
    uint8_t id = 0;
    NodeKind kind = NodeKind::big_joint;
    /* CiA 301 */
    bool present = false;          /* boot-up, heartbeat or SDO answer seen */
    bool lost = false;
    bool booted = false;           /* boot-up message seen since last reset */
    NmtState nmt = NmtState::unknown;
    int64_t last_heartbeat_us = 0;
    uint32_t device_type = 0, vendor_id = 0, product_code = 0, revision = 0, serial = 0;
    bool pdo_configured = false;
    Emcy last_emcy{};
    uint32_t emcy_count = 0;
    /* limits read from the node (0x607D, 0x6080) */
    int32_t limit_min_mdeg = 0, limit_max_mdeg = 0;
    uint32_t max_speed_rpm = 0;
    bool limits_read = false;
    /* state from the TPDOs */
    bool have_state = false;       /* a TPDO carrying the statusword arrived */
    uint16_t statusword = 0;
    int8_t mode_display = 0;
    int32_t position_mdeg = 0;
    int32_t velocity_mdeg_s = 0;
    int16_t current_permille = 0;
    int16_t torque_permille = 0;
    int16_t temperature_dC = 0;
    uint16_t derated_cap_permille = 0;
    uint16_t error_code = 0;
    uint8_t error_register = 0;
    std::array<int16_t, 3> accel_mm_s2{};
    uint32_t tpdo_count = 0;
    int64_t last_tpdo_us = 0;
    int64_t last_position_us = 0;  /* when 0x6064 was last taken from a TPDO */
    DriveState drive = DriveState::not_ready;
    /* command */
    uint16_t controlword = 0;
    int32_t target_mdeg = 0;
    bool want_enabled = false;
    bool quick_stopped = false;    /* held: controlword quick stop (QUICK STOP ACTIVE) */
    uint8_t fault_resets = 0;
    /* A TPDO carrying the statusword whose drive state differs from the one
     * believed is held here until the next one agrees (a frame corrupted on the
     * wire must not change the master's view of a drive, nor its target). */
    bool tpdo_pending = false;
    DriveState pending_drive = DriveState::not_ready;
    NmtState nmt_candidate = NmtState::unknown;   /* a first heartbeat leaving operational */
};

struct MasterConfig {
    std::array<uint8_t, kMaxNodes> ids{{1, 2, 3, 4, 5, 6, 7, 8, 9}};
    size_t count = 9;
    int64_t sync_period_us = 10000;         /* 100 Hz */
    uint16_t node_heartbeat_ms = 100;       /* written to each node's 0x1017 */
    int64_t heartbeat_timeout_us = 350000;  /* node lost after this much silence */
    uint16_t host_heartbeat_ms = 100;       /* the master's own heartbeat (0x77F) */
    uint16_t node_watch_host_ms = 500;      /* written to each node's 0x1016 sub 1 */
    int64_t sdo_timeout_us = 200000;
    int64_t bootup_timeout_us = 2000000;    /* wait for boot-ups at bring-up */
    int64_t enable_timeout_us = 2000000;    /* CiA 402 state machine to operation enabled */
    bool probe_with_reset_comm = true;      /* NMT reset communication first */
    uint32_t expected_device_type = kDeviceTypeServo402;
    bool check_identity = true;
    uint32_t expected_vendor_id = 0x00000000;
    std::array<uint32_t, 3> expected_product{{1, 2, 3}};  /* per NodeKind */
    uint8_t max_fault_resets = 3;
    /* A timed-out or garbled SDO transfer at bring-up is tried this many
     * times more (a bring-up is ~400 transfers: at 5 % frame loss a try fails
     * ~10 %, so 3 retries lose ~3.6 % of bring-ups and 5 retries 0.04 %);
     * NMT commands (unconfirmed) are repeated every nmt_repeat_us until the
     * node's heartbeat confirms them. */
    uint8_t sdo_retries = 5;
    int64_t nmt_repeat_us = 100000;
    /* Written to every node's 0x2040 (ms, 0 = off); -1: 5 SYNC periods, at
     * least 50 ms. */
    int32_t cmd_timeout_ms = -1;
    /* Bus bitrate for the frame budget and the load figure. */
    uint32_t bitrate_bps = 1000000;
    /* The bus carries CAN FD (Bus::fd_capable(), set by who opens the bus):
     * the maps for FD (od::PdoMap::fd) are taken first, every PDO is an FD
     * frame with BRS, its data phase at data_bitrate_bps (docs/host.md,
     * "Frame budget"). On a classic bus an FD map is never taken. */
    bool fd = false;
    uint32_t data_bitrate_bps = 5000000;
    /* The PDO map to configure (one of od::kPdoMaps); nullptr: picked by the
     * SYNC rate (master_pdo_set()). */
    const od::PdoMap *pdo_map = nullptr;
    /* Listen this many host-heartbeat periods (x10) for another master before
     * bring-up; 0 = do not listen. */
    uint16_t listen_tenths = 25;
};

/* 0x2040 as bring-up writes it for cfg (ms). */
uint16_t master_cmd_timeout_ms(const MasterConfig &cfg);

/* The bus time of the SYNC cycle the master configures (docs/host.md, "Frame
 * budget"): every RPDO and TPDO of master_pdo_set(cfg) at its transmission type
 * for cfg.count nodes, the SYNC, and the heartbeats (nodes' and the master's)
 * that fall into one cycle, averaged over the PDOs' common period. Frames whose
 * every bit is known (SYNC, heartbeats in operational) count with their exact
 * stuffed length (firmware/can/canbits.h); PDOs, whose data varies, with the
 * worst-case stuffed length of their size (canbits_worst_bits(): 55 + 10 n
 * bits). */
struct FrameBudget {
    double bits_per_cycle = 0;      /* at cfg's SYNC rate */
    /* the PDOs and SYNC of the heaviest cycle (no heartbeats): the PDOs of
     * type n > 1 at their nodes' phases (the SYNC counter, 0x1019) */
    double heaviest_cycle_bits = 0;
    double load_percent = 0;        /* bits_per_cycle * rate / bitrate */
    double rate_hz = 0;
    uint32_t max_rate_hz = 0;       /* the highest whole rate within kMaxLoadPercent */
    const PdoSet *map = nullptr;    /* the map counted */
};
constexpr double kMaxLoadPercent = 90.0;
FrameBudget frame_budget(const MasterConfig &cfg);
/* The same for a given map. */
FrameBudget frame_budget(const MasterConfig &cfg, const PdoSet &map);
/* False, with "the cycle needs N bits = X % of 1 Mbit/s at R Hz; the highest
 * rate within 90 % is M Hz" in err, when the budget exceeds 90 %. */
bool frame_budget_ok(const MasterConfig &cfg, char *err, size_t cap);
/* The fastest CAN FD data phase the budget counts on before the bus names its
 * own (Bus::data_bitrate_bps()): 8 Mbit/s, which CAN FD transceivers rated for
 * it and the STM32G4's FDCAN run (docs/decisions.md, "CAN FD"). */
constexpr uint32_t kFdFastDataBitrate = 8000000;
/* Before the bus is open (whether it carries CAN FD is not known yet): true
 * when the rate fits on a classic bus or on a CAN FD one, its data phase at
 * cfg.data_bitrate_bps or kFdFastDataBitrate; false with the classic bus's
 * reason (and the FD bus's figures) in err. The rate is checked again,
 * frame_budget_ok(), once cfg.fd and the data bitrate are the bus's. */
bool frame_budget_ok_either(const MasterConfig &cfg, char *err, size_t cap);
/* The mapping entries (index << 16 | sub << 8 | bits) of slot `slot` of a
 * shared RPDO d over `slots` nodes into out (at most cap): CiA 301 dummy entries
 * over the slots before (UNSIGNED32 0x0007, then UNSIGNED16 0x0006, UNSIGNED8
 * 0x0005: gen_od.py's dummy_entries() is the same rule), d's entries, dummies
 * over the slots after. Returns how many (possibly more than cap). */
size_t shared_rpdo_mapping(const PdoDef &d, size_t slot, size_t slots, uint32_t *out, size_t cap);
/* The shortest CAN FD length (a DLC length) that holds n bytes (n <= 64). */
uint8_t fd_frame_len(size_t n);
/* The exact on-wire bits of one classic frame (canbits_frame()). */
uint32_t frame_wire_bits(const can_frame &f);
/* The exact time on the wire of one CAN FD frame (BRS: the data phase at
 * cfg.data_bitrate_bps), ns. */
int64_t frame_wire_ns_fd(const MasterConfig &cfg, const canfd_frame &f);

struct MasterStats {
    uint32_t frames_rx = 0, frames_tx = 0, tx_errors = 0, rx_errors = 0;
    uint32_t unknown_frames = 0;     /* a COB-ID the master does not handle */
    uint32_t pdo_short = 0;          /* a TPDO shorter than its mapping */
    uint32_t pdo_unconfigured = 0;   /* a TPDO from a node the master did not map */
    uint32_t sync_sent = 0;
    /* SYNC cycles whose every-SYNC TPDOs (transmission type 1) all came in
     * from every node expected to answer, and those where the next SYNC
     * came first (a node late or silent) */
    uint32_t cycles_complete = 0;
    uint32_t cycles_incomplete = 0;
    uint32_t cycles_late = 0;        /* a SYNC more than one period late */
    int64_t max_sync_lateness_us = 0;
    uint64_t bits_tx = 0, bits_rx = 0;  /* estimated on-wire bits (bus load) */
    uint32_t events_dropped = 0;
    uint32_t sdo_retries = 0;        /* bring-up transfers tried again after a timeout */
    uint32_t sdo_stale = 0;          /* late answers to timed-out requests, dropped */
    uint32_t host_stalls = 0;        /* the master itself ran late by > half the hb timeout */
    int64_t longest_stall_us = 0;
    uint32_t hb_invalid = 0;         /* heartbeats with an invalid state byte, ignored */
    uint32_t hb_unconfirmed = 0;     /* a single heartbeat leaving operational, not believed */
    uint32_t tpdo_unconfirmed = 0;   /* a single TPDO changing a drive's state, not believed */
    uint32_t tpdo_implausible = 0;   /* a TPDO position farther than the node can move, dropped */
    uint32_t nmt_repeats = 0;        /* NMT commands sent again (unconfirmed service) */
    uint32_t foreign_master = 0;     /* frames of another master (0x000, 0x080, 0x77F) */
    /* Wire time: every frame with its exact stuffed length, laid end to end
     * on a timeline that never overlaps, over the last second (updated every
     * 100 ms): <= 100 %. */
    double bus_load_percent = 0;
};

class Master;

/* on_cycle: called once per SYNC cycle, before the RPDOs for the next SYNC go
 * out: the place to set targets. That is right after on_cycle_data when the
 * cycle's data is complete, else just before the next SYNC. on_cycle_data:
 * called once per cycle, as soon as the every-SYNC TPDOs answering the last
 * SYNC are all in (the cycle's data is complete: the place to publish it);
 * not called for a cycle the next SYNC overtook.
 * Neither may call SDO services or pump (they run inside pump). */
class CycleHook {
public:
    virtual ~CycleHook() = default;
    virtual void on_cycle(Master &m, int64_t now_us) = 0;
    virtual void on_cycle_data(Master &m, int64_t now_us)
    {
        (void)m;
        (void)now_us;
    }
};

class Master final : public SdoTransport {
public:
    Master(Bus &bus, Clock &clock, const MasterConfig &cfg = MasterConfig{});

    const MasterConfig &config() const { return cfg_; }
    Clock &clock() { return clock_; }
    SdoClient &sdo() { return sdo_; }
    const MasterStats &stats() const { return stats_; }

    /* ---- nodes ---- */
    size_t node_count() const { return cfg_.count; }
    NodeState &node_at(size_t i) { return nodes_[i]; }
    const NodeState &node_at(size_t i) const { return nodes_[i]; }
    NodeState *find(uint8_t id);
    int index_of(uint8_t id) const;

    /* ---- CiA 301 services ---- */
    BusStatus nmt(NmtCommand cmd, uint8_t node);   /* node 0: all */
    BusStatus send(const can_frame &f);
    /* A PDO: an FD frame with BRS on a CAN FD bus (cfg.fd), else classic. */
    BusStatus send_pdo(const can_frame &f);
    /* An FD PDO (with BRS; a CAN FD bus only). */
    BusStatus send_pdo_fd(canfd_frame f);
    /* Receives and dispatches frames and runs the timers until the clock reaches
     * now + duration_us. */
    void pump(int64_t duration_us);
    void pump_until(int64_t deadline_us);
    void set_heartbeat_producer(bool on) { hb_producer_on_ = on; }

    /* ---- PDO ---- */
    /* Writes pdo_map() into the node over SDO (the node must be in
     * pre-operational). First 0x1019 = 0 (the SYNC counter off: a node refuses
     * a TPDO start value past its counter, and a counter below a start value it
     * holds); then per PDO: COB-ID with bit 31 (disabled), transmission type,
     * (a TPDO) its SYNC start value, mapping count 0, each mapping entry,
     * mapping count, COB-ID without bit 31; last 0x1019 = the map's counter
     * when it has one. Unused PDOs are left disabled. */
    bool configure_pdos(uint8_t node, char *err, size_t cap);
    /* The SDO writes of configure_pdos() for node, in order; returns how many
     * there are and writes at most cap of them (out may be null with cap 0). A shared RPDO (PdoDef::shared_cob) maps the node's slot
     * `slot` of `slots` (its index among the master's nodes) and CiA 301 dummy
     * entries over the others (shared_rpdo_mapping()); every slot gets the same
     * number of writes (unused mapping sub-indices 0), so that bring-up writes
     * every node in step. */
    static size_t pdo_config_ops(uint8_t node, SdoOp *out, size_t cap,
                                 const PdoSet &set = od::kPdoMapDefault, size_t slot = 0,
                                 size_t slots = 1);
    /* The map this master configures (master_pdo_set(cfg)). */
    const PdoSet &pdo_map() const { return *pdo_; }
    /* Runs one expedited transfer on each of n distinct nodes at the same
     * time (one request per node, answers collected together); results[k]
     * gets each outcome. Timeouts and bad answers are aborted as the
     * sequential client does. */
    void sdo_parallel(const uint8_t *nodes, SdoOp *ops, SdoResult *results, size_t n);
    /* Encodes RPDO n (1..4) of node index i from its command; false if unmapped
     * or shared. */
    bool encode_rpdo(size_t i, unsigned n, can_frame &f) const;
    /* Encodes shared RPDO n (1..4, PdoDef::shared_cob): every node's slot, in
     * the order of the master's nodes, from its command; a node that would get
     * no RPDO of its own (lost, not operational, not mapped, its state not
     * known) gets quick stop and its last position. The frame's length is the
     * FD length of the slots. False if RPDO n is not shared or no node takes it
     * (none operational and mapped). */
    bool encode_shared_rpdo(unsigned n, canfd_frame &f) const;

    /* ---- SYNC cycle ---- */
    void start_cycle();
    void stop_cycle() { cycling_ = false; }
    bool cycling() const { return cycling_; }
    void set_cycle_hook(CycleHook *h) { hook_ = h; }
    /* When the last SYNC went out (the clock's us), and the time from a SYNC to
     * the last every-SYNC TPDO answering it, per complete cycle. */
    int64_t last_sync_us() const { return cycle_sync_us_; }
    const LatencyHistogram &cycle_latency() const { return cycle_latency_; }

    /* ---- drives ---- */
    /* Sets the CSP target of node index i (0.001 deg). Only honoured while the
     * drive is operation enabled and the arm is not halted. */
    void set_target(size_t i, int32_t target_mdeg);
    bool all_enabled() const;
    /* A requested stop (operator, host exiting): every drive quick stop ->
     * QUICK STOP ACTIVE, holding powered; the move is cancelled, moves are
     * refused until recover(). EventType::quick_stop. */
    void quick_stop_all(uint8_t cause_node, const char *why);
    /* The reaction to an event: the move is cancelled, every drive but
     * cause_node holds (as above); cause_node is left to its own reaction.
     * EventType::hold names the cause, its code (an EMCY code, 0 if none)
     * and the nodes held. */
    void hold_all(uint8_t cause_node, const char *why, uint16_t code = 0);
    /* Clears the halt, fault-resets drives in fault, re-enables every drive
     * (QUICK STOP ACTIVE -> enable operation, transition 16; switch on
     * disabled -> shutdown, switch on, enable) with the target set to the
     * actual position first. Nodes that rebooted or left operational get a
     * whole bring_up(). True when every drive is operation enabled; false with
     * the reason (the node that stays in fault named) in err. */
    bool recover(char *err, size_t cap);
    bool halted() const { return halted_; }
    const char *halt_reason() const { return halt_reason_; }
    /* Monitor lost nodes and faults (set by bring_up when the arm runs). */
    bool armed() const { return armed_; }

    /* ---- bring-up (docs/host.md) ---- */
    /* Boot-up or probe, device type and identity checks, heartbeat and PDO
     * configuration, NMT start, SYNC cycle, every drive to operation enabled in
     * CSP with its target set to its actual position first. On failure returns
     * false with the reason in err, and leaves no drive enabled. */
    bool bring_up(char *err, size_t cap);
    /* Takes every drive to operation enabled (the cycle must run). */
    bool enable_drives(int64_t timeout_us, char *err, size_t cap);

    /* ---- events ---- */
    bool pop_event(Event &e);
    size_t events_pending() const { return ev_len_; }
    void set_event_sink(void (*fn)(const Event &, void *), void *user)
    {
        sink_ = fn;
        sink_user_ = user;
    }
    void post(EventType t, uint8_t node, uint16_t code, uint8_t reg, const char *fmt, ...)
        __attribute__((format(printf, 6, 7)));

    /* ---- SdoTransport ---- */
    BusStatus sdo_send(const can_frame &f) override;
    bool sdo_wait(uint8_t node, can_frame &out, int64_t timeout_us) override;

private:
    void dispatch(const can_frame &f, int64_t now);
    /* A CAN FD frame: a TPDO, or counted as unknown (the rest is classic). */
    void dispatch_fd(const canfd_frame &f, int64_t now);
    /* One received frame of either kind. */
    void take(const canfd_frame &f, bool is_fd, int64_t now);
    void on_heartbeat(NodeState &n, uint8_t state, int64_t now);
    void on_emcy(NodeState &n, const Emcy &e);
    /* A drive stopped and holds on its own: an EMCY of class comm (code), or
     * a TPDO showing quick stop active the master did not ask for (code: its
     * 0x603F). Holds the arm (docs/host.md, "Drives that stop on their
     * own"), except: a command or RPDO timeout (the next target resumes it
     * within its caps; a longer gap is the master's stall), and a heartbeat
     * loss (or the quick stop it causes) at rest when the master itself was
     * silent (it takes the drive back at its actual position, transition
     * 16). */
    void on_self_stop(NodeState &n, uint16_t code, int64_t now);
    /* A move is under way: a target changed within the last 3 SYNC periods. */
    bool moving(int64_t now) const;
    /* The master itself was silent long enough for the nodes to notice: its
     * timers are late now, or it stalled within the nodes' host watch time. */
    bool own_silence(int64_t now) const;
    void on_tpdo(NodeState &n, unsigned num, const uint8_t *data, uint8_t len, int64_t now);
    bool tpdo_plausible(NodeState &n, const PdoDef &d, const uint8_t *data, int64_t now);
    void send_shared_rpdos(bool by_type);
    void on_drive_change(NodeState &n, DriveState before, int64_t now);
    void store(NodeState &n, uint16_t index, uint8_t sub, uint32_t raw);
    void run_timers(int64_t now);
    void do_cycle(int64_t now);
    void send_cycle_rpdos(int64_t now);
    bool rpdo_due(const PdoDef &d, uint8_t id) const;
    void send_sync();
    void open_cycle(int64_t now);
    void note_cycle_tpdo(size_t i, unsigned num, int64_t now);
    void step_drive(NodeState &n);
    void pump_core(int64_t deadline_us, const bool *stop);
    bool probe_nodes(char *err, size_t cap);
    bool listen_for_master(char *err, size_t cap);
    bool nmt_confirmed(NmtCommand cmd, NmtState want, char *err, size_t cap);
    bool nmt_confirmed_some(NmtCommand cmd, NmtState want, const bool *which, char *err,
                            size_t cap);
    void on_foreign(uint32_t id, const can_frame &f);
    void note_wire(uint32_t frame_bits, int64_t now);
    void note_wire_ns(int64_t d_ns, int64_t now);
    void check_stall(int64_t now);
    int64_t next_due() const;
    void stop_all(uint8_t cause, const char *why, EventType t, uint16_t code);
    /* Step k of every node's list at once (all lists of one length). */
    bool parallel_step(std::array<SdoOp, kMaxNodes> &ops, char *err, size_t cap);
    bool check_nodes(char *err, size_t cap);
    bool configure_nodes(char *err, size_t cap);
    bool sdo_check(const SdoResult &r, uint8_t node, uint16_t index, uint8_t sub, bool upload,
                   char *err, size_t cap);

    Bus &bus_;
    Clock &clock_;
    MasterConfig cfg_;
    const PdoSet *pdo_;
    SdoClient sdo_;
    std::array<NodeState, kMaxNodes> nodes_{};
    MasterStats stats_{};

    bool hb_producer_on_ = true;
    int64_t next_hb_us_ = 0;
    bool cycling_ = false;
    int64_t next_sync_us_ = 0;
    CycleHook *hook_ = nullptr;
    /* the cycle under way: when its SYNC went out, whether its data is still
     * awaited, the TPDOs the map sends at every SYNC (bit n-1: TPDO n; set
     * once, by the constructor), those seen per node since the SYNC */
    int64_t cycle_sync_us_ = 0;
    bool cycle_open_ = false;
    uint8_t cycle_want_ = 0;
    std::array<uint8_t, kMaxNodes> cycle_seen_{};
    LatencyHistogram cycle_latency_;
    /* the SYNC (its number, stats_.sync_sent) whose RPDOs went out last */
    uint32_t rpdos_for_sync_ = UINT32_MAX;
    uint8_t sync_counter_ = 0;   /* the last SYNC's counter (0: none sent yet) */

    bool armed_ = false;
    bool halted_ = false;
    char halt_reason_[kTextLen] = {};
    /* another master seen: what (one line), and while listening */
    bool foreign_seen_ = false;
    char foreign_what_[kTextLen] = {};
    /* host stall watch: when the timers were next due; the last target change
     * (a move under way) */
    int64_t due_us_ = 0;
    int64_t last_target_change_us_ = INT64_MIN / 2;
    int64_t last_stall_us_ = INT64_MIN / 2;   /* when the last stall was seen */
    /* wire time (stats_.bus_load_percent) */
    int64_t wire_free_us_ = 0;      /* the end of the last frame on the timeline */
    int64_t wire_busy_us_ = 0;      /* total busy time up to wire_free_us_ */
    /* samples (time us, busy ns) every 100 ms: the window is the last second */
    std::array<int64_t, 11> load_t_{};
    std::array<int64_t, 11> load_busy_{};
    size_t load_head_ = 0, load_len_ = 0;

    /* the SDO answer being waited for */
    uint8_t sdo_node_ = 0;
    bool sdo_got_ = false;
    can_frame sdo_frame_{};
    /* parallel SDO: per node index */
    std::array<bool, kMaxNodes> par_wait_{};
    std::array<bool, kMaxNodes> par_have_{};
    std::array<can_frame, kMaxNodes> par_rx_{};
    size_t par_pending_ = 0;
    bool par_done_ = false;
    /* the multiplexer (bit 31 | index << 8 | sub) of each node's last SDO
     * initiate request, and of one that timed out: its late answer is dropped */
    std::array<uint32_t, kMaxNodes> sdo_last_mux_{};
    std::array<uint32_t, kMaxNodes> sdo_stale_mux_{};
    void note_sdo_request(const can_frame &f);
    void note_sdo_timeout(uint8_t node);

    std::array<Event, kEventQueue> ev_{};
    size_t ev_head_ = 0, ev_len_ = 0;
    void (*sink_)(const Event &, void *) = nullptr;
    void *sink_user_ = nullptr;
};

}  // namespace jaco2::canopen

#endif
