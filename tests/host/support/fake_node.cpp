/* fake_node.cpp -- a scripted CANopen node for the master's tests. */
#include "fake_node.h"

#include <climits>
#include <cstring>

#include "jaco2_arm.h"
#include "jaco2_pdo_map.hpp"

using namespace jaco2::canopen;

namespace fake {

namespace {
Obj V(uint16_t i, uint8_t s, uint8_t size, bool w, uint32_t v) { return Obj{i, s, size, w, v, {}}; }
Obj S(uint16_t i, uint8_t s, bool w, const std::string &str) { return Obj{i, s, 0, w, 0, str}; }
}  // namespace

FakeNode::FakeNode(uint8_t node_id, bool boot_now) : id(node_id)
{
    const uint32_t product = id >= 7 ? 3 : id >= 4 ? 2 : 1;
    /* the factory values of a real node of this ID (jaco2_arm.h) */
    static const int32_t kMin[] = JACO2_POS_MIN_MDEG_BY_NODE, kMax[] = JACO2_POS_MAX_MDEG_BY_NODE;
    const int32_t lo = id >= 1 && id <= 9 ? kMin[id - 1] : 0, hi = id >= 1 && id <= 9 ? kMax[id - 1] : 0;
    const uint32_t rpm = id >= 7 ? JACO2_FINGER_SPEED_CAP_RPM : id >= 4 ? JACO2_SMALL_SPEED_CAP_RPM : JACO2_BIG_SPEED_CAP_RPM;
    od_ = {
        V(0x1000, 0, 4, false, kDeviceTypeServo402),
        V(0x1001, 0, 1, false, 0),
        S(0x1008, 0, false, id >= 7 ? "JACO2 finger actuator (fingers 1-3)"
                                    : "JACO2 big actuator (75 mm, joints 1-3)"),
        V(0x1016, 1, 4, true, (0x7Fu << 16) | 500),
        V(0x1017, 0, 2, true, 100),
        V(0x1019, 0, 1, true, 0),   /* SYNC counter overflow value */
        V(0x1018, 1, 4, false, 0), V(0x1018, 2, 4, false, product),
        V(0x1018, 3, 4, false, 0x00010000), V(0x1018, 4, 4, false, id),
        S(0x2100, 0, true, ""),   /* a test-only writable string */
        V(0x2010, 0, 2, false, 253), V(0x2011, 0, 2, false, 1000),
        V(0x2020, 1, 2, false, 10), V(0x2020, 2, 2, false, static_cast<uint32_t>(-20)),
        V(0x2020, 3, 2, false, 9810),
        V(0x2030, 0, 1, true, 0),
        V(0x2040, 0, 2, true, 0),   /* command timeout, ms (0 = off) */
        V(0x605A, 0, 2, true, 6),   /* quick stop option: stop, stay in QUICK STOP ACTIVE */
        V(0x603F, 0, 2, false, 0),
        V(0x6040, 0, 2, true, 0), V(0x6041, 0, 2, false, 0),
        V(0x6060, 0, 1, true, 8), V(0x6061, 0, 1, false, 8),
        V(0x6064, 0, 4, false, 0), V(0x606C, 0, 4, false, 0),
        V(0x6077, 0, 2, false, 5), V(0x6078, 0, 2, false, 100),
        V(0x607A, 0, 4, true, 0),
        V(0x607D, 1, 4, true, static_cast<uint32_t>(lo)), V(0x607D, 2, 4, true, static_cast<uint32_t>(hi)),
        V(0x6080, 0, 4, true, rpm),
    };
    for (uint16_t k = 0; k < 4; k++) {
        od_.push_back(V(static_cast<uint16_t>(0x1400 + k), 1, 4, true, 0x80000000u | (0x200u + 0x100u * k + id)));
        od_.push_back(V(static_cast<uint16_t>(0x1400 + k), 2, 1, true, 255));
        od_.push_back(V(static_cast<uint16_t>(0x1600 + k), 0, 1, true, 0));
        od_.push_back(V(static_cast<uint16_t>(0x1800 + k), 1, 4, true, 0xC0000000u | (0x180u + 0x100u * k + id)));
        od_.push_back(V(static_cast<uint16_t>(0x1800 + k), 2, 1, true, 255));
        od_.push_back(V(static_cast<uint16_t>(0x1800 + k), 6, 1, true, 0));   /* SYNC start value */
        od_.push_back(V(static_cast<uint16_t>(0x1A00 + k), 0, 1, true, 0));
        for (uint8_t s = 1; s <= jaco2::od::kPdoMaxEntries; s++) {
            od_.push_back(V(static_cast<uint16_t>(0x1600 + k), s, 4, true, 0));
            od_.push_back(V(static_cast<uint16_t>(0x1A00 + k), s, 4, true, 0));
        }
    }
    auto where = std::make_shared<Index>();
    for (std::size_t i = 0; i < od_.size(); i++) {
        uint8_t &row = where->row[od_[i].index];
        if (row == 0) {
            where->places.emplace_back();
            where->places.back().fill(0);
            row = static_cast<uint8_t>(where->places.size()); /* (fewer than 256 indexes) */
        }
        uint16_t &at = where->places[row - 1u][od_[i].sub];
        if (at == 0) at = static_cast<uint16_t>(i + 1); /* the first of a pair, as a search would */
    }
    where_ = std::move(where);
    pending_boot_ = boot_now;
    if (!boot_now) {   /* already running when the host starts: heartbeats only */
        nmt = NmtState::preop;
        next_hb_ = 1000;
    }
}

Obj *FakeNode::obj(uint16_t index, uint8_t sub)
{
    /* a lookup per mapped object of every PDO it sends: no linear search */
    const uint8_t row = where_->row[index];
    const uint16_t at = row != 0 ? where_->places[row - 1u][sub] : 0;
    return at != 0 ? &od_[at - 1u] : nullptr;
}

uint32_t FakeNode::get(uint16_t index, uint8_t sub)
{
    if (index == 0x6041 && sub == 0) return statusword();
    if (index == 0x6064 && sub == 0) return static_cast<uint32_t>(position_mdeg);
    Obj *o = obj(index, sub);
    return o ? o->value : 0;
}

void FakeNode::set(uint16_t index, uint8_t sub, uint32_t v)
{
    Obj *o = obj(index, sub);
    if (o) o->value = v;
    if (index == 0x6064) position_mdeg = static_cast<int32_t>(v);
}

uint16_t FakeNode::statusword() const
{
    uint16_t s = 0;
    switch (drive) {
    case DriveState::not_ready: s = 0x0000; break;
    case DriveState::switch_on_disabled: s = 0x0040; break;
    case DriveState::ready_to_switch_on: s = 0x0021; break;
    case DriveState::switched_on: s = 0x0023; break;
    case DriveState::operation_enabled: s = 0x0027; break;
    case DriveState::quick_stop_active: s = 0x0007; break;
    case DriveState::fault_reaction_active: s = 0x000F; break;
    case DriveState::fault: s = 0x0008; break;
    }
    return static_cast<uint16_t>(s | 0x0200);   /* bit 9 remote */
}

void FakeNode::send(FakeBus &bus, const can_frame &f)
{
    if (!alive) return;
    if ((f.can_id & 0x780) == 0x580 && late_sdo > 0) {
        late_sdo--;
        late_.push_back({now_ + late_by_us, f});
        return;
    }
    bus.inject(f);
}

void FakeNode::bootup(FakeBus &bus)
{
    nmt = NmtState::preop;
    seg_ = idle;
    send(bus, heartbeat_frame(id, NmtState::bootup));
    next_hb_ = now_ + static_cast<int64_t>(get(0x1017, 0)) * 1000;
}

int64_t FakeNode::next_wake_us() const
{
    if (!alive) return INT64_MAX;
    if (pending_boot_) return now_;
    int64_t w = next_hb_ > 0 ? next_hb_ : INT64_MAX;
    for (auto &l : late_) w = l.first < w ? l.first : w;
    return w;
}

void FakeNode::on_time(FakeBus &bus, int64_t now)
{
    now_ = now;
    if (!alive) return;
    for (size_t k = 0; k < late_.size();) {
        if (late_[k].first <= now) {
            bus.inject(late_[k].second);
            late_.erase(late_.begin() + static_cast<long>(k));
        } else {
            k++;
        }
    }
    if (pending_boot_) {
        pending_boot_ = false;
        if (send_bootup_on_start) bootup(bus);
        else next_hb_ = now_ + static_cast<int64_t>(get(0x1017, 0)) * 1000;
        return;
    }
    uint32_t period = get(0x1017, 0);
    if (period > 0 && next_hb_ > 0 && now >= next_hb_) {
        send(bus, heartbeat_frame(id, nmt));
        next_hb_ = now + static_cast<int64_t>(period) * 1000;
    }
}

void FakeNode::force_fault(FakeBus &bus, uint16_t code, uint8_t reg)
{
    drive = DriveState::fault;
    set(0x603F, 0, code);
    set(0x1001, 0, reg);
    can_frame f{};
    f.can_id = 0x80u + id;
    f.can_dlc = 8;
    put_le(f.data, code, 2);
    f.data[2] = reg;
    send(bus, f);
}

void FakeNode::apply_controlword(uint16_t cw)
{
    if (controlwords.empty() || controlwords.back() != cw) controlwords.push_back(cw);
    const bool reset_edge = (cw & 0x80) && !(last_cw_ & 0x80);
    last_cw_ = cw;
    if (drive == DriveState::fault) {
        if (reset_edge && !sticky_fault) {
            drive = DriveState::switch_on_disabled;
            set(0x603F, 0, 0);
        }
        return;
    }
    const uint16_t c = cw & 0x8F;
    if ((c & 0x02) == 0) {   /* disable voltage */
        drive = DriveState::switch_on_disabled;
        return;
    }
    if ((c & 0x06) == 0x02) {   /* quick stop */
        if (drive == DriveState::operation_enabled) drive = DriveState::quick_stop_active;
        else if (drive != DriveState::quick_stop_active) drive = DriveState::switch_on_disabled;
        return;
    }
    switch (c & 0x0F) {
    case 0x06:
        if (drive == DriveState::switch_on_disabled || drive == DriveState::switched_on ||
            drive == DriveState::operation_enabled)
            drive = DriveState::ready_to_switch_on;
        break;
    case 0x07:
        if (drive == DriveState::ready_to_switch_on || drive == DriveState::operation_enabled)
            drive = DriveState::switched_on;
        break;
    case 0x0F:
        if (drive == DriveState::switched_on || drive == DriveState::quick_stop_active) {
            drive = DriveState::operation_enabled;   /* 4, or 16 from quick stop active */
            target_ = static_cast<int32_t>(get(0x607A, 0));
        } else if (drive == DriveState::ready_to_switch_on) {
            drive = DriveState::switched_on;
        }
        break;
    default: break;
    }
}

unsigned FakeNode::rpdo_of(uint32_t cob)
{
    for (unsigned k = 0; k < 4; k++) {
        const uint32_t c = get(static_cast<uint16_t>(0x1400 + k), 1);
        if (!(c & 0x80000000u) && (c & 0x7FFu) == cob) return k + 1;
    }
    return 0;
}

/* The mapped values, a CiA 301 dummy entry (index below 0x1000) skipped. */
void FakeNode::on_rpdo(unsigned num, const uint8_t *data, size_t len)
{
    const uint16_t comm = static_cast<uint16_t>(0x1400 + num - 1);
    const uint16_t map = static_cast<uint16_t>(0x1600 + num - 1);
    if (get(comm, 1) & 0x80000000u) return;
    uint32_t n = get(map, 0);
    size_t off = 0;
    for (uint8_t k = 1; k <= n; k++) {
        uint32_t e = get(map, k);
        size_t nb = (e & 0xFF) / 8;
        if (off + nb > len) return;
        uint32_t v = get_le(&data[off], nb);
        uint16_t index = static_cast<uint16_t>(e >> 16);
        uint8_t sub = static_cast<uint8_t>(e >> 8);
        if (index >= 0x1000) set(index, sub, v);
        off += nb;
    }
}

void FakeNode::on_sync(FakeBus &bus, uint8_t counter)
{
    syncs++;
    if (nmt != NmtState::operational) return;
    apply_controlword(static_cast<uint16_t>(get(0x6040, 0)));
    int32_t before = position_mdeg;
    if (drive == DriveState::operation_enabled) {
        target_ = static_cast<int32_t>(get(0x607A, 0));
        targets.push_back(target_);
        position_mdeg = target_;
    } else if (drive == DriveState::quick_stop_active) {
        /* option 6 (default): stopped, holding powered; 1-3: switch on disabled */
        const uint32_t opt = get(0x605A, 0);
        if (opt < 5 || opt > 8) drive = DriveState::switch_on_disabled;
    }
    still = position_mdeg == before;
    set(0x606C, 0, static_cast<uint32_t>((position_mdeg - before) * 100));
    for (unsigned k = 0; k < 4; k++) {
        const uint16_t comm = static_cast<uint16_t>(0x1800 + k);
        const uint16_t map = static_cast<uint16_t>(0x1A00 + k);
        uint32_t cob = get(comm, 1);
        if (cob & 0x80000000u) continue;
        uint32_t tt = get(comm, 2);
        if (tt == 0 || tt > 240) continue;
        /* CiA 301: with a counter and a SYNC start value, first at the SYNC
         * whose counter is the start value, then every tt-th */
        const uint32_t start = get(comm, 6);
        const bool counted = counter != 0 && get(0x1019, 0) >= 2 && start != 0;
        if (counted && !tpdo_started_[k]) {
            if (counter != start) continue;
            tpdo_started_[k] = true;
            tpdo_count_[k] = 0;
        } else if (++tpdo_count_[k] < tt) {
            continue;
        } else {
            tpdo_count_[k] = 0;
        }
        canfd_frame f{};
        f.can_id = cob & 0x7FF;
        size_t off = 0;
        uint32_t n = get(map, 0);
        for (uint8_t e = 1; e <= n && off + 4 <= sizeof f.data; e++) {
            uint32_t m = get(map, e);
            size_t nb = (m & 0xFF) / 8;
            put_le(&f.data[off], get(static_cast<uint16_t>(m >> 16), static_cast<uint8_t>(m >> 8)), nb);
            off += nb;
        }
        if (bus.fd_capable()) {   /* every PDO an FD frame (BRS), an FD length */
            static const uint8_t kFdLens[] = {12, 16, 20, 24, 32, 48, 64};
            size_t len = off;
            for (uint8_t l : kFdLens)
                if (len > 8 && len <= l) {
                    len = l;
                    break;
                }
            f.len = static_cast<uint8_t>(len);
            f.flags = CANFD_BRS;
            if (alive) bus.inject_fd(f);
            tpdo_fd_sent++;
            continue;
        }
        can_frame c{};
        c.can_id = f.can_id;
        c.can_dlc = static_cast<uint8_t>(off <= 8 ? off : 8);
        std::memcpy(c.data, f.data, c.can_dlc);
        send(bus, c);
    }
}

void FakeNode::sdo_abort(FakeBus &bus, uint16_t index, uint8_t sub, uint32_t code)
{
    can_frame a{};
    a.can_id = 0x580u + id;
    a.can_dlc = 8;
    a.data[0] = 0x80;
    put_le(&a.data[1], index, 2);
    a.data[3] = sub;
    put_le(&a.data[4], code, 4);
    seg_ = idle;
    send(bus, a);
}

void FakeNode::sdo(FakeBus &bus, const can_frame &f)
{
    if (mute_sdo) return;
    if (ignore_sdo > 0) {
        ignore_sdo--;
        return;
    }
    const uint8_t ccs = f.data[0] >> 5;
    const uint16_t index = static_cast<uint16_t>(get_le(&f.data[1], 2));
    const uint8_t sub = f.data[3];
    can_frame r{};
    r.can_id = 0x580u + id;
    r.can_dlc = short_answer ? 4 : 8;
    if (ccs == 4) {
        aborts_received++;
        last_abort_code = get_le(&f.data[4], 4);
        seg_ = idle;
        return;
    }
    if (ccs == 2) {   /* upload initiate */
        Obj *o = obj(index, sub);
        if (!o) {
            bool any = false;
            for (auto &x : od_) any = any || x.index == index;
            return sdo_abort(bus, index, sub, any ? abort::no_sub : abort::no_object);
        }
        put_le(&r.data[1], malformed ? index + 1u : index, 2);
        r.data[3] = sub;
        if (o->size > 0) {
            r.data[0] = static_cast<uint8_t>(0x43 | ((4u - o->size) << 2));
            put_le(&r.data[4], get(index, sub), o->size);
        } else {
            seg_ = up;
            seg_buf_ = o->str;
            seg_off_ = 0;
            seg_toggle_ = 0;
            r.data[0] = announce_size ? 0x41 : 0x40;
            if (announce_size) put_le(&r.data[4], static_cast<uint32_t>(o->str.size()), 4);
        }
        return send(bus, r);
    }
    if (ccs == 3) {   /* upload segment */
        if (seg_ != up) return sdo_abort(bus, 0, 0, abort::command);
        uint8_t t = (f.data[0] >> 4) & 1;
        if (t != seg_toggle_) return sdo_abort(bus, seg_index_, seg_sub_, abort::toggle);
        size_t n = seg_buf_.size() - seg_off_;
        if (n > 7) n = 7;
        bool last = seg_off_ + n == seg_buf_.size();
        uint8_t tt = bad_toggle ? static_cast<uint8_t>(t ^ 1u) : t;
        r.data[0] = static_cast<uint8_t>((static_cast<size_t>(tt) << 4) | ((7u - n) << 1) | (last ? 1u : 0u));
        std::memcpy(&r.data[1], seg_buf_.data() + seg_off_, n);
        seg_off_ += n;
        seg_toggle_ ^= 1;
        if (last) seg_ = idle;
        return send(bus, r);
    }
    if (ccs == 1) {   /* download initiate */
        Obj *o = obj(index, sub);
        if (!o) {
            bool any = false;
            for (auto &x : od_) any = any || x.index == index;
            return sdo_abort(bus, index, sub, any ? abort::no_sub : abort::no_object);
        }
        if (!o->writable) return sdo_abort(bus, index, sub, abort::read_only);
        const bool e = f.data[0] & 0x02, s = f.data[0] & 0x01;
        if (e) {
            size_t n = s ? 4u - ((f.data[0] >> 2) & 3u) : 4u;
            if (o->size == 0) {
                o->str.assign(reinterpret_cast<const char *>(&f.data[4]), n);
            } else {
                if (n != o->size) return sdo_abort(bus, index, sub, abort::type_len);
                uint32_t v = get_le(&f.data[4], n);
                if (index == 0x2030 && v == 1 && !still)
                    return sdo_abort(bus, index, sub, abort::device_state);
                o->value = v;
                if (index == 0x607A && drive != DriveState::operation_enabled) target_ = static_cast<int32_t>(v);
                writes.push_back(SdoWrite{index, sub, v, {}});
            }
        } else {
            if (o->size != 0) return sdo_abort(bus, index, sub, abort::type_len);
            seg_ = down;
            seg_index_ = index;
            seg_sub_ = sub;
            seg_toggle_ = 0;
            seg_buf_.clear();
        }
        r.data[0] = 0x60;
        put_le(&r.data[1], malformed ? index + 1u : index, 2);
        r.data[3] = sub;
        return send(bus, r);
    }
    if (ccs == 0) {   /* download segment */
        if (seg_ != down) return sdo_abort(bus, 0, 0, abort::command);
        uint8_t t = (f.data[0] >> 4) & 1;
        if (t != seg_toggle_) return sdo_abort(bus, seg_index_, seg_sub_, abort::toggle);
        size_t n = 7u - ((f.data[0] >> 1) & 7u);
        seg_buf_.append(reinterpret_cast<const char *>(&f.data[1]), n);
        uint8_t tt = bad_toggle ? static_cast<uint8_t>(t ^ 1u) : t;
        r.data[0] = static_cast<uint8_t>(0x20 | (tt << 4));
        seg_toggle_ ^= 1;
        if (f.data[0] & 1) {
            seg_ = idle;
            obj(seg_index_, seg_sub_)->str = seg_buf_;
            writes.push_back(SdoWrite{seg_index_, seg_sub_, 0, seg_buf_});
        }
        return send(bus, r);
    }
    sdo_abort(bus, index, sub, abort::command);
}

void FakeNode::on_frame(FakeBus &bus, const can_frame &f)
{
    if (!alive) return;
    const uint32_t cob = f.can_id & CAN_SFF_MASK;
    if (cob == 0x000 && f.can_dlc == 2 && (f.data[1] == 0 || f.data[1] == id)) {
        switch (f.data[0]) {
        case 0x01:   /* the TPDOs count their SYNCs from here, as a node's do */
            if (nmt != NmtState::operational) {
                tpdo_started_.fill(false);
                tpdo_count_.fill(0);
            }
            nmt = NmtState::operational;
            break;
        case 0x02: nmt = NmtState::stopped; break;
        case 0x80: nmt = NmtState::preop; break;
        case 0x81:
            drive = DriveState::switch_on_disabled;
            bootup(bus);
            break;
        case 0x82: bootup(bus); break;
        default: break;
        }
        return;
    }
    if (cob == 0x080 && f.can_dlc <= 1) return on_sync(bus, f.can_dlc ? f.data[0] : 0);
    if (cob == 0x600u + id && f.can_dlc == 8) {
        if (nmt == NmtState::stopped) return;
        return sdo(bus, f);
    }
    const unsigned k = rpdo_of(cob);
    if (k && nmt == NmtState::operational) on_rpdo(k, f.data, f.can_dlc);
}

void FakeNode::on_frame_fd(FakeBus &bus, const canfd_frame &f)
{
    const unsigned k = rpdo_of(f.can_id & CAN_SFF_MASK);
    if (!k) return FakePeer::on_frame_fd(bus, f);
    if (alive && nmt == NmtState::operational) {
        rpdos_fd++;
        on_rpdo(k, f.data, f.len);
    }
}

}  // namespace fake
