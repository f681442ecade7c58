/*
 * fake_node.h -- a scripted CANopen node for the master's tests.
 *
 * It answers on a FakeBus like one of the arm's nodes would (issue 4
 * contract): NMT slave with boot-up, heartbeat producer (0x1017), SDO server
 * (expedited and segmented, standard abort codes), PDOs from its own mapping
 * objects, SYNC consumer, a CiA 402 drive whose position follows the CSP
 * target, EMCY on a fault. Tests script misbehaviour through the public
 * fields (mute SDO, wrong toggle, malformed answer, wrong device type, a fault
 * that will not reset, a node that dies).
 */
#ifndef TESTS_HOST_FAKE_NODE_H
#define TESTS_HOST_FAKE_NODE_H

#include "canopen/fake_bus.h"
#include "canopen/protocol.h"

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace fake {

using jaco2::canopen::FakeBus;

struct Obj {
    uint16_t index;
    uint8_t sub;
    uint8_t size;        /* bytes; 0 = string/domain (str) */
    bool writable;
    uint32_t value;
    std::string str;
};

struct SdoWrite {
    uint16_t index;
    uint8_t sub;
    uint32_t value;      /* expedited value; 0 for segmented */
    std::string data;    /* the bytes of a segmented download */
};

class FakeNode : public jaco2::canopen::FakePeer {
public:
    explicit FakeNode(uint8_t id, bool boot_now = true);

    void on_frame(FakeBus &bus, const can_frame &f) override;
    /* An FD frame: an RPDO of up to 64 bytes (a shared one too), else as classic. */
    void on_frame_fd(FakeBus &bus, const canfd_frame &f) override;
    void on_time(FakeBus &bus, int64_t now_us) override;
    int64_t next_wake_us() const override;

    Obj *obj(uint16_t index, uint8_t sub);
    uint32_t get(uint16_t index, uint8_t sub);
    void set(uint16_t index, uint8_t sub, uint32_t v);

    /* Drive */
    void force_fault(FakeBus &bus, uint16_t code, uint8_t reg);
    uint16_t statusword() const;

    /* ---- script ---- */
    bool alive = true;            /* false: the node is gone, no frame at all */
    bool mute_sdo = false;        /* no SDO answers */
    int ignore_sdo = 0;           /* ignore the next N SDO requests */
    int late_sdo = 0;             /* answer the next N SDO requests late */
    int64_t late_by_us = 0;
    bool bad_toggle = false;      /* segmented answers carry the wrong toggle */
    bool malformed = false;       /* the initiate answer names another index */
    bool short_answer = false;    /* SDO answers with dlc 4 */
    bool sticky_fault = false;    /* fault reset does not clear the fault */
    bool send_bootup_on_start = true;
    bool announce_size = true;    /* segmented upload: size indicated */

    /* ---- observed ---- */
    uint8_t id;
    jaco2::canopen::NmtState nmt = jaco2::canopen::NmtState::bootup;
    jaco2::canopen::DriveState drive = jaco2::canopen::DriveState::switch_on_disabled;
    std::vector<SdoWrite> writes;
    std::vector<uint16_t> controlwords;  /* every distinct controlword applied */
    size_t rpdos_fd = 0;                 /* RPDOs received as CAN FD frames */
    std::vector<int32_t> targets;        /* every target applied at a SYNC while enabled */
    uint32_t syncs = 0;
    uint32_t tpdo_fd_sent = 0;           /* TPDOs sent as CAN FD frames (an FD FakeBus) */
    uint32_t aborts_received = 0;
    uint32_t last_abort_code = 0;
    int32_t position_mdeg = 0;
    bool still = true;

private:
    void send(FakeBus &bus, const can_frame &f);
    void bootup(FakeBus &bus);
    void sdo(FakeBus &bus, const can_frame &f);
    void sdo_abort(FakeBus &bus, uint16_t index, uint8_t sub, uint32_t code);
    void on_sync(FakeBus &bus, uint8_t counter);
    std::array<bool, 4> tpdo_started_{};    /* a start value's SYNC came */
    std::array<uint32_t, 4> tpdo_count_{};  /* SYNCs since the TPDO last went */
    void on_rpdo(unsigned num, const uint8_t *data, size_t len);
    /* The RPDO (1..4) valid on COB-ID cob, or 0. */
    unsigned rpdo_of(uint32_t cob);
    void apply_controlword(uint16_t cw);

    std::vector<Obj> od_;
    /* Where each object is in od_: row[index] is 0 (no such index) or the
     * row (1..) of index in places, places[row - 1][sub] 0 (no such sub) or
     * the object's place + 1. Two reads a look-up (every PDO sent or
     * received looks up each of its mapped objects, every frame on the bus
     * the RPDOs' COB-IDs). Made by the constructor, never changed (od_
     * neither grows nor shrinks), shared by the node's copies: a copy, or a
     * node reset to one (node = copy), costs no index. */
    struct Index {
        std::vector<uint8_t> row = std::vector<uint8_t>(0x10000, 0);
        std::vector<std::array<uint16_t, 256>> places;
    };
    std::shared_ptr<const Index> where_;
    int64_t now_ = 0;
    std::vector<std::pair<int64_t, can_frame>> late_;
    int64_t next_hb_ = 0;
    bool pending_boot_ = false;
    /* SDO segmented transfer */
    enum { idle, up, down } seg_ = idle;
    uint16_t seg_index_ = 0;
    uint8_t seg_sub_ = 0;
    uint8_t seg_toggle_ = 0;
    std::string seg_buf_;
    size_t seg_off_ = 0;
    uint16_t last_cw_ = 0;
    int32_t target_ = 0;
};

}  // namespace fake

#endif
