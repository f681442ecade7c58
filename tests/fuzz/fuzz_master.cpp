/*
 * fuzz_master.cpp -- the host's CANopen master (host/canopen) receiving
 * what a bus may carry: TPDOs, EMCYs, heartbeats and SDO answers of its nine
 * nodes, and any other frame, on the in-memory bus with scripted nodes
 * (tests/host/support/rig.h).
 *
 * The input's first byte picks where the frames arrive: during bring-up
 * (they wait in the master's receive queue before the nodes' answers), in
 * the running SYNC cycle after a bring-up, or in an SDO upload the master
 * has asked a node for. Then frames and time: each operation injects a
 * frame (a node's service with any payload, or anything) or lets the master
 * run for a while (its timers: heartbeat loss, SDO timeouts), and at the end
 * it is asked to recover (fault reset and re-enable).
 *
 * Checks, beside the sanitizers (abort() otherwise): every frame the master
 * sends is classic (identifier <= 0x7FF, <= 8 bytes); every event it posts
 * has a NUL-terminated text.
 */
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>
#include <vector>

#include "canopen/fake_bus.h"
#include "canopen/master.h"
#include "rig.h"

extern "C" {
#include "fuzz_input.h"
}

namespace {

using jaco2::canopen::Event;
using jaco2::canopen::Master;

/* Sees every frame the master sends. */
class Checker final : public jaco2::canopen::FakePeer {
public:
    void on_frame(jaco2::canopen::FakeBus &, const can_frame &f) override
    {
        if ((f.can_id & ~CAN_SFF_MASK) != 0u || f.len > CAN_MAX_DLEN)
            fz_fail("the master sent a frame that is not classic");
    }
    void on_time(jaco2::canopen::FakeBus &, int64_t) override {}
    int64_t next_wake_us() const override { return INT64_MAX; }
};

Checker checker;

void drain(fake::Rig &r)
{
    Event e{};
    while (r.m().pop_event(e)) {
        if (memchr(e.text, '\0', sizeof e.text) == nullptr)
            fz_fail("an event text without its NUL");
    }
}

void inject(fake::Rig &r, fz_in_t *in)
{
    static const uint32_t base[] = {0x180, 0x280, 0x380, 0x480, 0x080, 0x700, 0x580, 0x000};
    can_frame f{};
    const unsigned b = fz_pick(in, 8u);
    if (b == 7u) {
        f.can_id = fz_u32(in) & (CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG);
    } else {
        f.can_id = base[b] + 1u + fz_pick(in, 10u); /* nodes 1..9, and one beyond */
    }
    f.len = static_cast<uint8_t>(fz_pick(in, 9u));
    fz_bytes(in, f.data, sizeof f.data);
    r.bus.inject(f);
}

void run_ops(fake::Rig &r, fz_in_t *in)
{
    unsigned ops = 0;
    while (fz_more(in) && ops++ < 128u) {
        if (fz_pick(in, 4u) != 0u) {
            inject(r, in);
        } else {
            r.m().pump(static_cast<int64_t>(fz_u8(in)) * 100); /* up to 25.5 ms */
        }
        drain(r);
    }
}

/* A rig made once and the state every input starts from: copies of its bus,
 * its nodes and its master as they were once made ready (a master that has
 * not brought the arm up, or one brought up: a bring-up costs hundreds of
 * frames). restore() puts the copies back, everything the rig holds (what
 * its nodes observed, their OD, the bus's queue, log and clock, the
 * master's state), so that an input runs the same alone as after any
 * other: a finding replays (replay.c, one process per input) as it failed.
 *
 * The master cannot be assigned (it holds its bus and clock by reference)
 * and its SDO client refers to it: the copy is made of the rig's master
 * (its SDO client refers to the rig's master, not to the copy, which never
 * runs), and restore() makes the rig's master anew in its own place from
 * the copy (the master the SDO client refers to, again). */
class Kept {
public:
    explicit Kept(bool armed)
    {
        if (!rig_.bus.attach(checker)) fz_fail("no room for the checker on the fake bus");
        if (armed) {
            rig_.node(2).position_mdeg = 180000;
            rig_.node(3).position_mdeg = 180000;
            char err[256] = {};
            if (!rig_.m().bring_up(err, sizeof err)) fz_fail("the rig's nodes always come up");
            drain(rig_);
        }
        bus0_ = rig_.bus;
        for (auto &n : rig_.nodes) nodes0_.push_back(*n);
        master0_ = std::make_unique<Master>(rig_.m());
    }
    Kept(const Kept &) = delete;
    Kept &operator=(const Kept &) = delete;

    fake::Rig &restore()
    {
        rig_.bus = bus0_;
        for (size_t i = 0; i < nodes0_.size(); i++) *rig_.nodes[i] = nodes0_[i];
        Master *m = rig_.master.release();
        m->~Master();
        rig_.master.reset(new (m) Master(*master0_));
        return rig_;
    }

private:
    fake::Rig rig_;
    jaco2::canopen::FakeBus bus0_;
    std::vector<fake::FakeNode> nodes0_;
    std::unique_ptr<Master> master0_;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_in_t in = {data, size};
    const unsigned where = fz_pick(&in, 3u);
    if (where == 0u) {
        /* a master that has not brought the arm up: frames from nowhere */
        static Kept *fresh = new Kept(false);
        fake::Rig &r = fresh->restore();
        run_ops(r, &in);
        r.m().pump(2000);
        drain(r);
        return 0;
    }
    static Kept *armed = new Kept(true);
    fake::Rig &r = armed->restore();
    run_ops(r, &in);
    if (where == 2u) {
        /* frames in front of a node's answer to an SDO upload */
        uint32_t v = 0;
        (void)r.m().sdo().read_u32(static_cast<uint8_t>(1u + fz_pick(&in, 9u)), 0x1000, 0, v);
    }
    r.m().pump(2000);
    drain(r);
    if (r.m().halted() || !r.m().all_enabled()) {
        char err[256] = {};
        (void)r.m().recover(err, sizeof err);
        drain(r);
    }
    return 0;
}
