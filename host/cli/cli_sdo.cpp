/*
 * cli_sdo.cpp -- `jaco2 sdo read|write NODE INDEX:SUB [VALUE]` and
 * `jaco2 scan`: an SDO client of their own on the bus (no master, no NMT
 * command, no SYNC), so that they work on an arm in any state, beside a
 * running master too. The entries' names, types, ranges and units come from
 * the generated table (cli_od.cpp), the abort texts from the generated
 * abort table (canopen/protocol.h).
 */
#include "cli.hpp"

#include "canopen/args.h"
#include "canopen/canbus_bus.h"
#include "canbus.h" // CANBUS_SPEC_FORMS
#include "canopen/protocol.h"
#include "canopen/sdo_client.h"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <string>

namespace jaco2::cli {

namespace {

namespace co = jaco2::canopen;

constexpr const char *kDefaultBus = "socketcan:vcan0";
constexpr double kDefaultSdoTimeoutMs = 500;  /* sdo read/write: one answer */
constexpr double kDefaultProbeTimeoutMs = 300; /* scan: every ID at once */
constexpr std::size_t kMaxValue = 256;        /* the longest value read or written */

/* The SdoTransport of a client alone on the bus: the frames it waits for,
 * and the heartbeats it hears meanwhile (for scan). */
class DirectTransport final : public co::SdoTransport {
public:
    DirectTransport(co::Bus &bus, co::Clock &clock) : bus_(bus), clock_(clock) {}

    co::BusStatus sdo_send(const can_frame &f) override
    {
        /* a full queue drains in a few frame times */
        for (int tries = 0; tries < 200; tries++) {
            const co::BusStatus s = bus_.send(f);
            if (s != co::BusStatus::full) return s;
            listen(1000);
        }
        return co::BusStatus::full;
    }

    bool sdo_wait(uint8_t node, can_frame &out, int64_t timeout_us) override
    {
        const int64_t end = clock_.now_us() + timeout_us;
        for (;;) {
            const int64_t left = end - clock_.now_us();
            if (left <= 0) return false;
            can_frame f{};
            const co::BusStatus s = bus_.receive(f, left);
            if (s == co::BusStatus::timeout) return false;
            if (s != co::BusStatus::ok) return false;
            if (note(f) == co::kCobSdoTx + node) {
                out = f;
                return true;
            }
        }
    }

    /* Receives for us microseconds, noting heartbeats and SDO answers. */
    void listen(int64_t us)
    {
        const int64_t end = clock_.now_us() + us;
        for (int64_t left = us; left > 0; left = end - clock_.now_us()) {
            can_frame f{};
            if (bus_.receive(f, left) != co::BusStatus::ok) return;
            note(f);
        }
    }

    bool heard(uint8_t id) const { return hb_heard_[id]; }
    uint8_t nmt(uint8_t id) const { return hb_state_[id]; }
    bool answered(uint8_t id) const { return sdo_heard_[id]; }
    const can_frame &answer(uint8_t id) const { return sdo_answer_[id]; }

private:
    /* Records f; its identifier (11 bits). */
    uint32_t note(const can_frame &f)
    {
        const uint32_t id = f.can_id & CAN_SFF_MASK;
        if ((f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0) return 0;
        if (id > co::kCobHeartbeat && id <= co::kCobHeartbeat + co::kMaxNodeId && f.can_dlc >= 1) {
            hb_heard_[id - co::kCobHeartbeat] = true;
            hb_state_[id - co::kCobHeartbeat] = f.data[0] & 0x7F;
        }
        if (id > co::kCobSdoTx && id <= co::kCobSdoTx + co::kMaxNodeId) {
            sdo_heard_[id - co::kCobSdoTx] = true;
            sdo_answer_[id - co::kCobSdoTx] = f;
        }
        return id;
    }

    co::Bus &bus_;
    co::Clock &clock_;
    bool hb_heard_[co::kMaxNodeId + 1] = {};
    uint8_t hb_state_[co::kMaxNodeId + 1] = {};
    bool sdo_heard_[co::kMaxNodeId + 1] = {};
    can_frame sdo_answer_[co::kMaxNodeId + 1] = {};
};

/* The SDO answer's timeout of sdo and scan, ms. */
const args::Range kSdoTimeoutRange{10, 60000, "ms"};

bool open_bus(const char *prog, const std::string &spec, co::CanbusBus &bus)
{
    char err[512] = {};
    if (bus.open(spec.c_str(), "jaco2-sdo", err, sizeof err)) return true;
    std::fprintf(stderr, "%s: %s\n", prog, err);
    return false;
}

void sdo_usage(std::FILE *out)
{
    std::fprintf(out,
                 "Usage: jaco2 sdo read NODE INDEX:SUB [--raw] [--bus SPEC] [--sdo-timeout MS]\n"
                 "       jaco2 sdo write NODE INDEX:SUB VALUE [--raw] [--bus SPEC] [--sdo-timeout MS]\n"
                 "\n"
                 "Reads or writes one entry of a node's object dictionary by SDO (CiA 301,\n"
                 "expedited or segmented), as an SDO client of its own: no bring-up, no NMT\n"
                 "command; the node may be in any NMT state but stopped.\n"
                 "\n"
                 "  NODE        the node ID, 1..127 (the arm: joints 1-6, fingers 7-9)\n"
                 "  INDEX:SUB   the index in hex, the sub-index in decimal (0x6064:0, 1018:2);\n"
                 "              INDEX alone is sub-index 0\n"
                 "  VALUE       a whole number in the entry's unit (decimal, or hex after 0x),\n"
                 "              or the text of a string entry\n"
                 "\n"
                 "The value read is printed with the entry's name, unit and type (from\n"
                 "firmware/od/jaco2_od.py); an entry the dictionary does not hold is shown as\n"
                 "its bytes. A write is checked before it goes out: a read-only entry or a\n"
                 "value outside the entry's range is refused with the abort code the node\n"
                 "would answer (exit 1, nothing sent). A node's abort is printed with its\n"
                 "CiA 301 meaning (exit 2).\n"
                 "\n"
                 "Options:\n"
                 "  -b, --bus SPEC        " CANBUS_SPEC_FORMS "\n"
                 "                        (default %s)\n"
                 "  -S, --sdo-timeout MS  wait for each answer this long (default %g)\n"
                 "      --raw             read: print the bytes only; write: VALUE is the bytes\n"
                 "                        in hex, least significant first ('C8 00'), sent\n"
                 "                        unchecked (any entry, known or not)\n"
                 "  -h, --help            this text\n"
                 "\n"
                 "Exit status: 0 done, 1 bad arguments or a write refused before it went out,\n"
                 "2 the bus could not be opened, the node aborted or did not answer.\n"
                 "\n"
                 "Examples:\n"
                 "  jaco2 sdo read 1 0x1008:0 --bus sim:/tmp/jaco2-bus.sock\n"
                 "  jaco2 sdo read 2 0x607D:1 --bus sim:/tmp/jaco2-bus.sock\n"
                 "  jaco2 sdo write 1 0x1017:0 200 --bus sim:/tmp/jaco2-bus.sock\n"
                 "  jaco2 sdo write 1 0x2040:0 --raw 'F4 01' --bus sim:/tmp/jaco2-bus.sock\n",
                 kDefaultBus, kDefaultSdoTimeoutMs);
}

/* The client's failure on stderr; a node that did not answer is told how to
 * look for the nodes. */
void print_failure(const char *prog, const co::SdoResult &r, uint8_t node, uint16_t index,
                   uint8_t sub, bool upload)
{
    char why[256];
    co::sdo_result_text(r, node, index, sub, upload, why, sizeof why);
    std::fprintf(stderr, "%s: %s%s\n", prog, why,
                 r.error == co::SdoError::timeout
                     ? " (is there a node with this ID on this bus? `jaco2 scan --bus SPEC` lists "
                       "them; a slow bus: a longer --sdo-timeout)"
                     : "");
}

/* The node's kind from its product code (0x1018:2); -1 with the problem
 * printed. */
int read_kind(const char *prog, co::SdoClient &c, uint8_t node)
{
    uint32_t product = 0;
    const co::SdoResult r = c.read_u32(node, 0x1018, 2, product);
    if (!r.ok()) {
        std::fprintf(stderr, "%s: the range depends on the actuator; its product code:\n", prog);
        print_failure(prog, r, node, 0x1018, 2, true);
        return -1;
    }
    const int k = od_kind_of_product(product);
    if (k < 0)
        std::fprintf(stderr, "%s: node %u: product code %" PRIu32 " is no JACO2 actuator's\n", prog,
                     node, product);
    return k;
}

int sdo_read(const char *prog, co::SdoClient &c, uint8_t node, uint16_t index, uint8_t sub,
             bool raw)
{
    uint8_t buf[kMaxValue];
    std::size_t len = 0;
    const co::SdoResult r = c.upload(node, index, sub, buf, sizeof buf, len);
    if (!r.ok()) {
        print_failure(prog, r, node, index, sub, true);
        return kExitFailure;
    }
    const od::OdEntry *e = od_find(index, sub);
    std::printf("node %u %s = %s", node, od_label(index, sub).c_str(),
                raw ? od_raw_text(buf, len).c_str() : od_value_text(e, buf, len).c_str());
    if (e != nullptr) std::printf("  (%s, %s)", e->type_name, e->access);
    std::printf("\n");
    return kExitOk;
}

int sdo_write(const char *prog, co::SdoClient &c, uint8_t node, uint16_t index, uint8_t sub,
              const char *value, bool raw)
{
    uint8_t buf[kMaxValue];
    std::size_t len = 0;
    std::string why;
    const od::OdEntry *e = od_find(index, sub);
    if (raw) {
        if (!od_parse_raw(value, buf, sizeof buf, len, why)) {
            std::fprintf(stderr, "%s: %s\n", prog, why.c_str());
            return kExitUsage;
        }
    } else {
        if (e == nullptr) {
            std::fprintf(stderr,
                         "%s: %s: its type is unknown here; give the bytes with --raw HEX "
                         "(least significant first) to send them anyway\n",
                         prog, od_label(index, sub).c_str());
            return kExitUsage;
        }
        int kind = -1;
        if (od_range_depends_on_kind(*e) && (kind = read_kind(prog, c, node)) < 0) return kExitFailure;
        if (!od_encode(*e, kind, value, buf, sizeof buf, len, why)) {
            std::fprintf(stderr, "%s: %s\n", prog, why.c_str());
            return kExitUsage;
        }
    }
    const co::SdoResult r = c.download(node, index, sub, buf, len);
    if (!r.ok()) {
        print_failure(prog, r, node, index, sub, false);
        return kExitFailure;
    }
    std::printf("node %u %s := %s  written\n", node, od_label(index, sub).c_str(),
                raw ? od_raw_text(buf, len).c_str() : od_value_text(e, buf, len).c_str());
    return kExitOk;
}

} // namespace

int cmd_sdo(int argc, char **argv)
{
    const char *prog = "jaco2 sdo";
    std::string err, spec = kDefaultBus;
    double timeout_ms = kDefaultSdoTimeoutMs;
    bool raw = false;
    args::Parser p;
    p.text("-b,--bus", spec);
    p.number("-S,--sdo-timeout", timeout_ms, kSdoTimeoutRange);
    p.flag("--raw", raw);
    const int rc = p.parse_or_help(prog, argc, argv, [] { sdo_usage(stdout); });
    if (rc >= 0) return rc;
    const std::vector<std::string> &op = p.operands();
    const bool read = !op.empty() && op[0] == "read", write = !op.empty() && op[0] == "write";
    if (!read && !write) {
        std::fprintf(stderr, "%s: expected read or write%s%s%s (%s --help)\n", prog,
                     op.empty() ? "" : ", got '", op.empty() ? "" : op[0].c_str(),
                     op.empty() ? "" : "'", prog);
        return kExitUsage;
    }
    const std::size_t want = read ? 3 : 4;
    if (op.size() != want) {
        std::fprintf(stderr, "%s: %s takes %s, got %zu argument%s (%s --help)\n", prog, op[0].c_str(),
                     read ? "NODE INDEX:SUB" : "NODE INDEX:SUB VALUE", op.size() - 1,
                     op.size() == 2 ? "" : "s", prog);
        return kExitUsage;
    }
    uint8_t node = 0, sub = 0;
    uint16_t index = 0;
    if (!parse_node_id(op[1].c_str(), node, err) || !parse_od_address(op[2].c_str(), index, sub, err)) {
        std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
        return kExitUsage;
    }
    if (read && !raw && !od_read_refusal(index, sub).empty()) {
        std::fprintf(stderr, "%s: %s\n", prog, od_read_refusal(index, sub).c_str());
        return kExitUsage;
    }
    co::CanbusBus bus;
    if (!open_bus(prog, spec, bus)) return kExitFailure;
    co::SteadyClock clock;
    DirectTransport t(bus, clock);
    co::SdoClient c(t, static_cast<int64_t>(timeout_ms * 1000.0));
    return read ? sdo_read(prog, c, node, index, sub, raw)
                : sdo_write(prog, c, node, index, sub, op[3].c_str(), raw);
}

/* ---- jaco2 scan ----------------------------------------------------------- */

namespace {

void scan_usage(std::FILE *out)
{
    std::fprintf(out,
                 "Usage: jaco2 scan [--bus SPEC] [--ids A-B] [--sdo-timeout MS] [--listen MS]\n"
                 "\n"
                 "Finds the nodes on the bus: listens for heartbeats (the NMT state), asks\n"
                 "every ID of the range for its device type (0x1000) at once, then reads the\n"
                 "identity (0x1018) and the device name (0x1008) of each node that answered.\n"
                 "Sends SDO requests only: no NMT command, no SYNC.\n"
                 "\n"
                 "Options:\n"
                 "  -b, --bus SPEC        " CANBUS_SPEC_FORMS "\n"
                 "                        (default %s)\n"
                 "      --ids A-B         the node IDs to ask (default 1-127)\n"
                 "  -S, --sdo-timeout MS  how long every ID has to answer (default %g)\n"
                 "      --listen MS       how long to listen for heartbeats first (default 300)\n"
                 "  -h, --help            this text\n"
                 "\n"
                 "Prints one line per node (ID, NMT state from its heartbeat, device type,\n"
                 "vendor, product, revision, serial, device name) and a closing count.\n"
                 "Exit status: 0 at least one node answered, 1 bad arguments, 2 no node\n"
                 "answered or the bus could not be opened.\n"
                 "\n"
                 "Examples:\n"
                 "  jaco2 scan --bus sim:/tmp/jaco2-bus.sock\n"
                 "  jaco2 scan --bus socketcan:vcan0 --ids 1-9 --sdo-timeout 100\n",
                 kDefaultBus, kDefaultProbeTimeoutMs);
}

bool parse_ids(const std::string &t, uint8_t &lo, uint8_t &hi)
{
    const std::size_t dash = t.find('-');
    std::string e;
    if (dash == std::string::npos) return parse_node_id(t.c_str(), lo, e) && (hi = lo, true);
    return parse_node_id(t.substr(0, dash).c_str(), lo, e) &&
           parse_node_id(t.substr(dash + 1).c_str(), hi, e) && lo <= hi;
}

/* One node's line. */
void scan_line(co::SdoClient &c, const DirectTransport &t, uint8_t id, bool sdo_ok, uint32_t type)
{
    std::printf("%3u  %-16s", id, t.heard(id) ? co::nmt_state_text(static_cast<co::NmtState>(t.nmt(id)))
                                                : "(no heartbeat)");
    if (!sdo_ok) {
        std::printf("  (no SDO answer)\n");
        return;
    }
    /* each read tried twice: a late machine loses one answer now and then */
    uint32_t ident[4] = {};
    bool have[4] = {};
    for (uint8_t s = 1; s <= 4; s++)
        have[s - 1] = c.read_u32(id, 0x1018, s, ident[s - 1]).ok() ||
                      c.read_u32(id, 0x1018, s, ident[s - 1]).ok();
    std::printf("  0x%08" PRIX32, type);
    for (int i = 0; i < 4; i++) {
        if (have[i]) std::printf("  0x%08" PRIX32, ident[i]);
        else std::printf("  %-10s", "-");
    }
    uint8_t name[kMaxValue];
    std::size_t len = 0;
    const bool named = c.upload(id, 0x1008, 0, name, sizeof name - 1, len).ok() ||
                       c.upload(id, 0x1008, 0, name, sizeof name - 1, len).ok();
    std::printf("  %s\n", named ? std::string(reinterpret_cast<char *>(name), len).c_str() : "-");
}

} // namespace

int cmd_scan(int argc, char **argv)
{
    const char *prog = "jaco2 scan";
    std::string spec = kDefaultBus, ids;
    double probe_ms = kDefaultProbeTimeoutMs, listen_ms = 300;
    uint8_t lo = 1, hi = co::kMaxNodeId;
    args::Parser p;
    p.text("-b,--bus", spec);
    p.text("--ids", ids, [&lo, &hi](const std::string &t, std::string &why) {
        if (parse_ids(t, lo, hi)) return true;
        why = "--ids '" + t + "': expected A-B with 1 <= A <= B <= 127, or one ID";
        return false;
    });
    p.number("-S,--sdo-timeout", probe_ms, kSdoTimeoutRange);
    p.number("--listen", listen_ms, args::Range{0, 60000, "ms"});
    const int rc = p.parse_or_help(prog, argc, argv, [] { scan_usage(stdout); });
    if (rc >= 0) return rc;
    if (!p.operands().empty()) {
        std::fprintf(stderr, "%s: unexpected argument '%s' (%s --help)\n", prog,
                     p.operands()[0].c_str(), prog);
        return kExitUsage;
    }
    co::CanbusBus bus;
    if (!open_bus(prog, spec, bus)) return kExitFailure;
    co::SteadyClock clock;
    DirectTransport t(bus, clock);
    t.listen(static_cast<int64_t>(listen_ms * 1000.0));
    /* every ID at once: one expedited upload of 0x1000 each */
    co::SdoOp probe[co::kMaxNodeId + 1];
    for (unsigned id = lo; id <= hi; id++) {
        probe[id].index = 0x1000;
        probe[id].upload = true;
        if (t.sdo_send(co::sdo_expedited_request(static_cast<uint8_t>(id), probe[id])) !=
            co::BusStatus::ok) {
            std::fprintf(stderr, "%s: the bus %s refused a frame\n", prog, spec.c_str());
            return kExitFailure;
        }
    }
    t.listen(static_cast<int64_t>(probe_ms * 1000.0));
    co::SdoClient c(t, static_cast<int64_t>(std::max(probe_ms, kDefaultSdoTimeoutMs) * 1000.0));
    std::printf("%3s  %-16s  %-10s  %-10s  %-10s  %-10s  %-10s  %s\n", "ID", "NMT", "DEVICE TYPE",
                "VENDOR", "PRODUCT", "REVISION", "SERIAL", "NAME");
    unsigned found = 0;
    std::string heard_only;  /* heartbeats but no SDO answer (the host's own: a master) */
    for (unsigned u = lo; u <= hi; u++) {
        const uint8_t id = static_cast<uint8_t>(u);
        can_frame f = t.answer(id);
        const bool sdo_ok = t.answered(id) && co::sdo_expedited_answer(f, probe[id]).ok();
        if (!sdo_ok && !t.heard(id)) continue;
        if (sdo_ok) {
            found++;
        } else {
            heard_only += (heard_only.empty() ? "" : ", ") + std::to_string(u) +
                          (id == co::kHostNodeId ? " (the host's ID: a master's heartbeat)" : "");
        }
        scan_line(c, t, id, sdo_ok, probe[id].value);
    }
    std::printf("%u node%s answered on %s (IDs %u-%u)%s%s\n", found, found == 1 ? "" : "s",
                spec.c_str(), lo, hi, heard_only.empty() ? "" : "; heartbeat only: ",
                heard_only.c_str());
    if (found == 0 && heard_only.empty()) {
        std::fprintf(stderr,
                     "%s: no node answered on %s (IDs %u-%u): is the arm on this bus and powered? "
                     "A simulated arm: `build/bin/jaco2-sim --bus sim:PATH`, then "
                     "`jaco2 scan --bus sim:PATH`\n",
                     prog, spec.c_str(), lo, hi);
        return kExitFailure;
    }
    return kExitOk;
}

} // namespace jaco2::cli
