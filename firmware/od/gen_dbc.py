"""The DBC files of the bus: one per PDO map of firmware/od/jaco2_pdo.py.

    gen_od.py --dbc DIR      DIR/jaco2_<map>.dbc

One DBC per map, not one for both: the maps put different objects under the
same COB-IDs (TPDO2 is velocity, current and torque in both, TPDO3 is thermal
and error in one, temperature and accelerometer in the other), and a DBC gives
one layout per CAN-ID. Each file holds every frame the arm's bus carries that
a DBC can say: NMT commands, SYNC, every node's EMCY, TPDOs and RPDOs of the
map, SDO requests and responses (command byte, index, sub-index, data) and the
heartbeats (the nodes' and the host's). PDO signals carry the physical units
of firmware/od/jaco2_units.py (factory rated current and torque per actuator
kind; fingers in mm of travel). Written in cp1252, the DBC convention (cantools
reads it so): the units deg C, m/s2 and N.m keep their signs.
Used by gen_od.py only (it passes itself as g).
"""
from fractions import Fraction

ENCODING = "cp1252"


def ident(text):
    """A DBC name from an OD name: letters, digits and '_'."""
    out = "".join(c if c.isalnum() else "_" for c in text)
    while "__" in out:
        out = out.replace("__", "_")
    return out.strip("_")


def num(x):
    """A factor or limit as the shortest text that reads back as the same double."""
    f = float(x)
    if f == int(f) and abs(f) < 1e15:
        return str(int(f))
    return repr(f)


def quote(text):
    return '"' + text.replace('"', "'") + '"'


class Dbc:
    """The text of one DBC file, built message by message."""

    def __init__(self, g):
        self.g, self.od = g, g.od
        self.messages, self.comments, self.values = [], [], []
        self.fd_frames = []   # CAN-IDs of the messages sent as CAN FD frames

    def message(self, cob, name, length, sender, comment, signals):
        """signals: [(name, start bit, bits, signed, factor, unit, receivers, comment)]."""
        L = [f"BO_ {cob} {name}: {length} {sender}"]
        for sname, start, bits, signed, factor, unit, rx, scomment in signals:
            lo, hi = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)
            lo, hi = sorted((Fraction(lo) * factor, Fraction(hi) * factor))
            L.append(f" SG_ {sname} : {start}|{bits}@1{'-' if signed else '+'} "
                     f"({num(factor)},0) [{num(lo)}|{num(hi)}] {quote(unit)} {','.join(rx)}")
            if scomment:
                self.comments.append(f"CM_ SG_ {cob} {sname} {quote(scomment)};")
        self.messages.append("\n".join(L))
        self.comments.append(f"CM_ BO_ {cob} {quote(comment)};")

    def value_table(self, cob, signal, pairs):
        self.values.append(f"VAL_ {cob} {signal} " +
                           " ".join(f"{v} {quote(t)}" for v, t in pairs) + " ;")

    def text(self, nodes, node_comments, db_comment):
        ns = ["\tCM_", "\tVAL_"] + (["\tBA_DEF_", "\tBA_DEF_DEF_", "\tBA_"] if self.fd_frames else [])
        head = ["VERSION \"\"", "", "NS_ :"] + ns + ["", "BS_:", "",
                                                   "BU_: " + " ".join(nodes), "", ""]
        tail = [f"CM_ {quote(db_comment)};"]
        tail += [f"CM_ BU_ {n} {quote(c)};" for n, c in node_comments]
        return "\n".join(head + ["\n\n".join(self.messages), ""] + tail + self.comments
                         + self.attributes() + self.values) + "\n"

    def attributes(self):
        """A bus with CAN FD frames: the frame format of each message as
        cantools and the usual tools read it (VFrameFormat, 14 = StandardCAN_FD;
        the rest StandardCAN, the default)."""
        if not self.fd_frames:
            return []
        formats = ["StandardCAN", "ExtendedCAN", "reserved", "J1939PG"] + ["reserved"] * 10 \
            + ["StandardCAN_FD", "ExtendedCAN_FD"]
        L = ['BA_DEF_  "BusType" STRING ;',
             'BA_DEF_ BO_  "VFrameFormat" ENUM  ' + ",".join(quote(f) for f in formats) + ";",
             'BA_DEF_DEF_  "BusType" "CAN FD";', 'BA_DEF_DEF_  "VFrameFormat" "StandardCAN";',
             'BA_ "BusType" "CAN FD";']
        fd = formats.index("StandardCAN_FD")
        return L + [f'BA_ "VFrameFormat" BO_ {cob} {fd};' for cob in self.fd_frames]


def node_of(n):
    return f"Node{n}"


def node_kind(od, n):
    return next(k for k, ns in od.KIND_NODES.items() if n in ns)


def pdo_signal(g, kind, i, sub, bits, off, o, s, rx):
    """One mapped object as a signal in physical units (when it has one)."""
    signed = g.TYPES[s["type"]][3]
    phys = g.phys_unit(s, kind)
    unit, factor = phys if phys else ("", Fraction(1))
    raw = f"; raw {s['unit']}" if s["unit"] else ""
    comment = f"0x{i:04X}:{sub} {g.doc_name(o, s)}{raw}"
    return (ident(g.doc_name(o, s)), 8 * off, bits, signed, factor, unit, rx, comment)


def emcy_pairs(od):
    return [(code, name.lower()) for name, code, *_ in od.EMCY]


def add_pdos(db, g, name, m, n, host):
    od = g.od
    kind = node_kind(od, n)
    for dirn, defaults in (("tpdo", od.TPDO_DEFAULT), ("rpdo", od.RPDO_DEFAULT)):
        for k, p in enumerate(m[dirn]):
            if p is None or p["shared"]:
                continue
            cob = defaults[k]["cob"] + n
            sender, rx = (node_of(n), [host]) if dirn == "tpdo" else (host, [node_of(n)])
            start = f" from counter {p['phase'][n] + 1}" \
                if p["ttype"] > 1 and m["sync_overflow"] else ""
            when = "every SYNC" if p["ttype"] == 1 else f"every {g.ordinal(p['ttype'])} SYNC{start}"
            if dirn == "rpdo":
                when = f"sent before {when}, applied at it"
            mname = f"{dirn.upper()}{k + 1}_node{n}"
            sigs = [pdo_signal(g, kind, *e, rx) for e in p["entries"]]
            fd = ", a CAN FD frame (BRS)" if m["fd"] else ""
            db.message(cob, mname, g.fd_frame_len(p["bytes"]) if m["fd"] else p["bytes"], sender,
                       f"{dirn.upper()}{k + 1} of node {n} ({kind}), map {name}: {when}{fd}", sigs)
            if m["fd"]:
                db.fd_frames.append(cob)
            for i, sub, *_rest in p["entries"]:
                if (i, sub) == (0x603F, 0):
                    db.value_table(cob, ident(g.doc_name(*_rest[2:])), emcy_pairs(od))


def add_shared_rpdos(db, g, name, m, host):
    """A shared RPDO (jaco2_pdo.py): one message with every node's slot, its
    signals named for the node (Controlword_node3)."""
    od = g.od
    for k, p in enumerate(m["rpdo"]):
        if p is None or not p["shared"]:
            continue
        sigs = []
        for slot, n in enumerate(od.arm.NODES):
            for e in p["entries"]:
                i, sub, bits, off, o, s = e
                sg = pdo_signal(g, node_kind(od, n), i, sub, bits, p["bytes"] * slot + off, o, s,
                                [node_of(n)])
                sigs.append((f"{sg[0]}_node{n}",) + sg[1:7] + (f"node {n}: {sg[7]}",))
        cob = g.pdo_src.SHARED_RPDO_COB
        slots = len(od.arm.NODES)
        db.message(cob, f"RPDO{k + 1}_shared", g.fd_frame_len(p["bytes"] * slots), host,
                   f"RPDO{k + 1} of every node in one frame, map {name}: node N's slot at byte "
                   f"{p['bytes']} (N - 1), the other slots dummy entries in its mapping; sent "
                   f"every {g.ordinal(p['ttype'])} SYNC, applied at the next, a CAN FD frame (BRS)",
                   sigs)
        db.fd_frames.append(cob)


def cob_of(g, index, sub=0):
    """The CAN-ID base of a COB-ID object of the OD (its default, node ID 0)."""
    s = next(s for o, s in g.entries() if (o["index"], s["sub"]) == (index, sub))
    v = s["default"]
    return v.offset if isinstance(v, g.od.NodeId) else v & 0x7FF


def restricted_base(od, what):
    """The first CAN-ID of a range of the OD's restricted list, minus one for
    the node-ID ranges (0x701..: 0x700 + node ID)."""
    a, _b, _w = next(r for r in od.RESTRICTED_CAN_IDS if r[2].startswith(what))
    return a - 1 if a & 1 else a


def gen_dbc_map(g, name, m):
    od = g.od
    host = "Host"
    nodes = [node_of(n) for n in od.arm.NODES]
    db = Dbc(g)
    everyone = nodes
    nmt = restricted_base(od, "NMT")
    db.message(nmt, "NMT_command", 2, host, "NMT node control (CiA 301), from the host",
               [("Command_specifier", 0, 8, False, 1, "", everyone, ""),
                ("Node_ID", 8, 8, False, 1, "", everyone, "0: every node")])
    sync = cob_of(g, 0x1005)
    c = m["sync_overflow"]
    if c:
        db.message(sync, "SYNC", 1, host, "SYNC from the host's master; the TPDOs answer it",
                   [("Counter", 0, 8, False, 1, "", everyone,
                     f"1..{c} (0x1019): a PDO of type n goes at the SYNCs whose counter - 1 "
                     "is its node's phase mod n")])
    else:
        db.message(sync, "SYNC", 0, host, "SYNC from the host's master; the TPDOs answer it", [])
    hb = restricted_base(od, "NMT error control")
    sdo_rx, sdo_tx = cob_of(g, 0x1200, 1), cob_of(g, 0x1200, 2)
    emcy = cob_of(g, 0x1014)
    for n in od.arm.NODES:
        kind = node_kind(od, n)
        me = node_of(n)
        db.message(emcy + n, f"EMCY_node{n}", 8, me, f"EMCY of node {n} ({kind}); codes: "
                   "docs/protocol.md",
                   [("Error_code", 0, 16, False, 1, "", [host], "EMCY error code"),
                    ("Error_register", 16, 8, False, 1, "", [host], "0x1001 Error register"),
                    ("Manufacturer_specific", 24, 40, False, 1, "", [host], "")])
        db.value_table(emcy + n, "Error_code", emcy_pairs(od))
        add_pdos(db, g, name, m, n, host)
        sdo = [("Command_specifier", 0, 8, False, 1, "", None, ""),
               ("Index", 8, 16, False, 1, "", None, ""),
               ("Subindex", 24, 8, False, 1, "", None, ""),
               ("Data", 32, 32, False, 1, "", None, "expedited data or abort code")]
        db.message(sdo_tx + n, f"SDO_response_node{n}", 8, me, f"SDO server to client, node {n}",
                   [s[:6] + ([host], s[7]) for s in sdo])
        db.message(sdo_rx + n, f"SDO_request_node{n}", 8, host, f"SDO client to server, node {n}",
                   [s[:6] + ([me], s[7]) for s in sdo])
        db.message(hb + n, f"Heartbeat_node{n}", 1, me, f"Heartbeat (and boot-up) of node {n}",
                   [("NMT_state", 0, 7, False, 1, "", [host], "CiA 301 NMT state")])
    add_shared_rpdos(db, g, name, m, host)
    db.message(hb + od.HOST_NODE_ID, "Heartbeat_host", 1, host,
               f"Heartbeat of the host's master (node ID {od.HOST_NODE_ID})",
               [("NMT_state", 0, 7, False, 1, "", everyone, "CiA 301 NMT state")])
    roles = {n: (f"joint {n}" if n <= 6 else f"finger {n - 6}") for n in od.arm.NODES}
    node_comments = [(host, "the host's CANopen master (jaco2 telemetry, jaco2 joint ...)")]
    node_comments += [(node_of(n), f"{roles[n]}: {od.KIND_TITLES[node_kind(od, n)]}")
                      for n in od.arm.NODES]
    dflt = ", the default" if name == od.MASTER_PDO_DEFAULT else ""
    return db.text([host] + nodes, node_comments,
                   f"{g.BANNER}. JACO2 arm bus, PDO map {name}{dflt} (firmware/od/jaco2_pdo.py): "
                   f"{m['title']}. Physical units: firmware/od/jaco2_units.py; current and "
                   "torque from the factory rated values (0x6075, 0x6076).")


def gen_dbc(g, outdir):
    import os
    os.makedirs(outdir, exist_ok=True)
    for name, m in g.master_maps().items():
        path = os.path.join(outdir, f"jaco2_{name}.dbc")
        tmp = path + ".tmp"
        with open(tmp, "w", encoding=ENCODING, newline="\n") as f:
            f.write(gen_dbc_map(g, name, m))
        os.replace(tmp, path)
