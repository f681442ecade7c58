/*
 * rig.h -- a fake bus, scripted nodes and a master, for the master's suites.
 */
#ifndef TESTS_HOST_RIG_H
#define TESTS_HOST_RIG_H

#include "canopen/fake_bus.h"
#include "canopen/master.h"
#include "fake_node.h"

#include <memory>
#include <string>
#include <vector>

namespace fake {

struct Rig {
    jaco2::canopen::FakeBus bus;
    std::vector<std::unique_ptr<FakeNode>> nodes;
    std::unique_ptr<jaco2::canopen::Master> master;

    /* Nodes with the given IDs (all nine by default), and a master for them. */
    explicit Rig(std::vector<uint8_t> ids = {1, 2, 3, 4, 5, 6, 7, 8, 9}, bool boot_now = true,
                 jaco2::canopen::MasterConfig cfg = jaco2::canopen::MasterConfig{})
    {
        cfg.count = ids.size();
        for (size_t i = 0; i < ids.size(); i++) {
            cfg.ids[i] = ids[i];
            nodes.push_back(std::make_unique<FakeNode>(ids[i], boot_now));
            bus.attach(*nodes.back());
        }
        master = std::make_unique<jaco2::canopen::Master>(bus, bus, cfg);
    }
    FakeNode &node(uint8_t id)
    {
        for (auto &n : nodes)
            if (n->id == id) return *n;
        return *nodes.front();
    }
    jaco2::canopen::Master &m() { return *master; }

    /* Every event text so far, one per line; the queue is emptied. */
    std::string drain_events(std::vector<jaco2::canopen::Event> *out = nullptr)
    {
        std::string all;
        jaco2::canopen::Event e{};
        while (master->pop_event(e)) {
            all += jaco2::canopen::event_type_text(e.type);
            all += ": ";
            all += e.text;
            all += "\n";
            if (out) out->push_back(e);
        }
        return all;
    }
    /* Frames the master sent with this COB-ID. */
    size_t count_sent(uint32_t cob) const
    {
        size_t n = 0;
        for (size_t i = 0; i < bus.sent_count(); i++)
            if ((bus.sent(i).can_id & CAN_SFF_MASK) == cob) n++;
        return n;
    }
};

}  // namespace fake

#endif
