/*
 * cli_od.cpp -- the object dictionary on the command line, without I/O:
 * addresses (NODE, INDEX:SUB), the generated entry table
 * (build/gen/jaco2_od_host.hpp, from firmware/od/jaco2_od.py), values shown
 * with their name and unit, and the checks of a write before it goes out.
 */
#include "cli.hpp"

#include "canopen/protocol.h"

#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace jaco2::cli {

namespace {

/* A whole number: decimal, or hex after 0x; nothing trailing. */
bool parse_integer(const char *text, long long &v)
{
    if (text == nullptr || *text == '\0') return false;
    const char *p = text;
    bool neg = false;
    if (*p == '-' || *p == '+') neg = *p++ == '-';
    int base = 10;
    if (p[0] == '0' && (p[1] == 'x' || p[1] == 'X')) {
        base = 16;
        p += 2;
    }
    if (*p == '\0' || *p == '-' || *p == '+' || *p == ' ') return false;
    errno = 0;
    char *end = nullptr;
    const unsigned long long u = std::strtoull(p, &end, base);
    if (errno != 0 || *end != '\0' || u > 0x7FFFFFFFFFFFFFFFULL) return false;
    v = neg ? -static_cast<long long>(u) : static_cast<long long>(u);
    return true;
}

uint64_t le_value(const uint8_t *buf, std::size_t len)
{
    uint64_t v = 0;
    for (std::size_t i = len; i-- > 0;) v = (v << 8) | buf[i];
    return v;
}

bool is_signed(od::OdType t)
{
    return t == od::OdType::integer8 || t == od::OdType::integer16 || t == od::OdType::integer32;
}

std::string unit_suffix(const od::OdEntry &e)
{
    return e.unit[0] != '\0' ? std::string(" ") + e.unit : std::string();
}

/* "0 (off) .. 60000 ms" style range of e for kind. */
std::string range_text(const od::OdEntry &e, int kind)
{
    const std::size_t k = static_cast<std::size_t>(kind < 0 ? 0 : kind);
    return std::to_string(e.low[k]) + ".." + std::to_string(e.high[k]) + unit_suffix(e);
}

std::string abort_named(uint32_t code)
{
    char b[32];
    std::snprintf(b, sizeof b, "0x%08" PRIX32 " ", code);
    return b + std::string(canopen::sdo_abort_text(code));
}

} // namespace

const od::OdEntry *od_find(uint16_t index, uint8_t sub)
{
    for (const od::OdEntry &e : od::kOdEntries)
        if (e.index == index && e.sub == sub) return &e;
    return nullptr;
}

bool od_object_exists(uint16_t index)
{
    for (const od::OdEntry &e : od::kOdEntries)
        if (e.index == index) return true;
    return false;
}

bool parse_node_id(const char *text, uint8_t &node, std::string &error)
{
    long long v = 0;
    if (!parse_integer(text, v) || v < 1 || v > canopen::kMaxNodeId) {
        error = std::string("node ID '") + (text ? text : "") + "': expected 1..127 (the arm: 1..9)";
        return false;
    }
    node = static_cast<uint8_t>(v);
    return true;
}

bool parse_od_address(const char *text, uint16_t &index, uint8_t &sub, std::string &error)
{
    const std::string s = text ? text : "";
    const std::size_t colon = s.find(':');
    const std::string is = s.substr(0, colon);
    const std::string ss = colon == std::string::npos ? "0" : s.substr(colon + 1);
    /* The index is hex as CANopen writes it (0x6064 or 6064); the
     * sub-index decimal, or hex after 0x. */
    const std::string ihex = is.rfind("0x", 0) == 0 || is.rfind("0X", 0) == 0 ? is : "0x" + is;
    long long i = -1, k = -1;
    if (!parse_integer(ihex.c_str(), i) || i < 0 || i > 0xFFFF || is.empty() || is[0] == '-' ||
        !parse_integer(ss.c_str(), k) || k < 0 || k > 0xFF) {
        error = "object '" + s +
                "': expected INDEX:SUB, the index in hex and the sub-index in decimal "
                "(0x6064:0, 1018:2, 0x1018:0x02)";
        return false;
    }
    index = static_cast<uint16_t>(i);
    sub = static_cast<uint8_t>(k);
    return true;
}

std::string od_label(uint16_t index, uint8_t sub)
{
    char b[16];
    std::snprintf(b, sizeof b, "0x%04X:%02X", index, sub);
    const od::OdEntry *e = od_find(index, sub);
    if (e == nullptr) return std::string(b) + " (not in the JACO2 object dictionary)";
    if (std::strcmp(e->object, e->name) == 0) return std::string(b) + " " + e->name;
    return std::string(b) + " " + e->object + ": " + e->name;
}

std::string od_raw_text(const uint8_t *buf, std::size_t len)
{
    std::string s;
    char b[4];
    for (std::size_t i = 0; i < len; i++) {
        std::snprintf(b, sizeof b, "%s%02X", i ? " " : "", buf[i]);
        s += b;
    }
    return "[" + std::to_string(len) + " byte" + (len == 1 ? "" : "s") + (len ? ": " : "") + s + "]";
}

std::string od_value_text(const od::OdEntry *e, const uint8_t *buf, std::size_t len)
{
    if (e == nullptr || (e->size != 0 && len != e->size)) return od_raw_text(buf, len);
    if (e->type == od::OdType::visible_string)
        return text::json_string(std::string(reinterpret_cast<const char *>(buf), len));
    const uint64_t u = le_value(buf, len);
    if (is_signed(e->type)) {
        const unsigned bits = 8U * e->size;
        const int64_t v = (u & (1ULL << (bits - 1))) != 0 ? static_cast<int64_t>(u) - (1LL << bits)
                                                            : static_cast<int64_t>(u);
        return std::to_string(v) + unit_suffix(*e);
    }
    char hex[24];
    std::snprintf(hex, sizeof hex, " (0x%0*" PRIX64 ")", 2 * e->size, u);
    return std::to_string(u) + unit_suffix(*e) + hex;
}

int od_kind_of_product(uint32_t product_code)
{
    for (std::size_t k = 0; k < od::kNKinds; k++)
        if (od::kKindProductCodes[k] == product_code) return static_cast<int>(k);
    return -1;
}

bool od_range_depends_on_kind(const od::OdEntry &e)
{
    for (std::size_t k = 1; k < od::kNKinds; k++)
        if (e.low[k] != e.low[0] || e.high[k] != e.high[0]) return true;
    return false;
}

std::string od_read_refusal(uint16_t index, uint8_t sub)
{
    const od::OdEntry *e = od_find(index, sub);
    if (e == nullptr || std::strcmp(e->access, "wo") != 0) return "";
    return od_label(index, sub) + " is write-only: the node refuses a read (" +
           abort_named(od::abort::write_only) + "); nothing sent (--raw sends it anyway)";
}

bool od_encode(const od::OdEntry &e, int kind, const char *value, uint8_t *buf, std::size_t cap,
               std::size_t &len, std::string &error)
{
    const std::string label = od_label(e.index, e.sub);
    const std::string tail = "; nothing sent (--raw HEX sends bytes unchecked)";
    if (std::strcmp(e.access, "ro") == 0 || std::strcmp(e.access, "const") == 0) {
        error = label + " is read-only (" + e.access + "): the node refuses a write (" +
                abort_named(od::abort::read_only) + ")" + tail;
        return false;
    }
    if (e.type == od::OdType::visible_string) {
        len = std::strlen(value);
        if (len > cap) {
            error = label + ": a string of at most " + std::to_string(cap) + " bytes" + tail;
            return false;
        }
        std::memcpy(buf, value, len);
        return true;
    }
    long long v = 0;
    if (!parse_integer(value, v)) {
        error = label + ": '" + value + "' is not a whole number (decimal, or hex after 0x) of " +
                e.type_name + (e.unit[0] ? std::string(" in ") + e.unit : "") + tail;
        return false;
    }
    const std::size_t k = static_cast<std::size_t>(kind < 0 ? 0 : kind);
    if (v < e.low[k] || v > e.high[k]) {
        const bool high = v > e.high[k];
        error = label + ": " + value + " is " + (high ? "above" : "below") + " its range " +
                range_text(e, kind) +
                (kind >= 0 && od_range_depends_on_kind(e)
                     ? std::string(" (") + od::kKindNames[k] + " actuator)"
                     : "") +
                ": the node refuses it (" +
                abort_named(high ? od::abort::value_high : od::abort::value_low) + ")" + tail;
        return false;
    }
    len = e.size;
    const uint64_t u = static_cast<uint64_t>(v);
    for (std::size_t i = 0; i < len && i < cap; i++) buf[i] = static_cast<uint8_t>(u >> (8 * i));
    return true;
}

bool od_parse_raw(const char *text, uint8_t *buf, std::size_t cap, std::size_t &len,
                  std::string &error)
{
    len = 0;
    std::string digits;
    for (const char *p = text; *p; p++) {
        if (*p == ' ' || *p == ':' || *p == '-' || *p == '_') continue;
        if (std::strchr("0123456789abcdefABCDEF", *p) == nullptr) {
            digits.clear();
            len = 1; /* marks the error below */
            break;
        }
        digits += *p;
    }
    if (len != 0 || digits.empty() || digits.size() % 2 != 0 || digits.size() / 2 > cap) {
        error = std::string("--raw '") + text + "': expected 1.." + std::to_string(cap) +
                " bytes in hex, least significant first (e.g. 'C8 00' for 200 as UNSIGNED16)";
        len = 0;
        return false;
    }
    for (std::size_t i = 0; i < digits.size(); i += 2)
        buf[len++] = static_cast<uint8_t>(std::strtoul(digits.substr(i, 2).c_str(), nullptr, 16));
    return true;
}

} // namespace jaco2::cli
