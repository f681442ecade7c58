/*
 * fuzz_text.cpp -- the host's text parsers and writers (host/canopen):
 * the one number parser (text::parse_number), the one JSON string writer
 * (text::json_string) and the master's option values (master_option_value,
 * every option letter), on any text.
 *
 * Checks, beside the sanitizers (fz_fail otherwise):
 *   - a number parse_number accepts is finite, and a refused text leaves the
 *     value untouched;
 *   - json_string's output is one JSON string (quotes at both ends, no raw
 *     control character, escapes only of the kinds JSON has) that decodes
 *     back to its input byte for byte;
 *   - an option value master_option_value accepts is finite; a refusal says
 *     why in a terminated text.
 */
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include "canopen/master_cli.h"
#include "canopen/text.h"

extern "C" {
#include "fuzz_input.h"
}

namespace {

int hex(char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* Decodes a JSON string the writer made; fz_fail on anything JSON refuses. */
std::string json_decode(const std::string &j)
{
    if (j.size() < 2 || j.front() != '"' || j.back() != '"') fz_fail("json_string: no quotes");
    std::string out;
    for (size_t i = 1; i + 1 < j.size(); i++) {
        const unsigned char c = static_cast<unsigned char>(j[i]);
        if (c < 0x20u || c == 0x7Fu) fz_fail("json_string: a raw control character");
        if (c == '"') fz_fail("json_string: an unescaped quote");
        if (c != '\\') {
            out += static_cast<char>(c);
            continue;
        }
        if (++i + 1 >= j.size() + 1) fz_fail("json_string: a lone backslash");
        const char e = j[i];
        if (e == '"' || e == '\\' || e == '/') {
            out += e;
        } else if (e == 'u') {
            if (i + 4 >= j.size()) fz_fail("json_string: a short \\u escape");
            int v = 0;
            for (int k = 1; k <= 4; k++) {
                const int h = hex(j[i + static_cast<size_t>(k)]);
                if (h < 0) fz_fail("json_string: a bad \\u escape");
                v = v * 16 + h;
            }
            if (v > 0x7F) fz_fail("json_string: an escape of more than a byte");
            out += static_cast<char>(v);
            i += 4;
        } else {
            static const char from[] = "bfnrt", to[] = "\b\f\n\r\t";
            const char *p = std::strchr(from, e);
            if (p == nullptr || e == '\0') fz_fail("json_string: an escape JSON does not have");
            out += to[p - from];
        }
    }
    return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const std::string raw(reinterpret_cast<const char *>(data), size);
    if (json_decode(jaco2::text::json_string(raw)) != raw)
        fz_fail("json_string does not decode back to its input");

    /* the rest as text: a letter, then the value */
    fz_in_t in = {data, size};
    static const char letters[] = "rnHsTSWCKx";
    const int letter = letters[fz_pick(&in, sizeof letters - 1u)];
    const std::string text(reinterpret_cast<const char *>(in.p), in.n);
    const char *t = text.c_str(); /* up to its first NUL, as argv would be */
    double v = 12345.0;
    if (jaco2::text::parse_number(t, v)) {
        if (!std::isfinite(v)) fz_fail("parse_number accepted a number that is not finite");
    } else if (v != 12345.0) {
        fz_fail("parse_number refused and changed the value");
    }
    char err[160];
    std::memset(err, 'x', sizeof err);
    double o = 0.0;
    if (jaco2::canopen::master_option_value(letter, t, o, err, sizeof err)) {
        if (!std::isfinite(o)) fz_fail("master_option_value accepted a value that is not finite");
    } else if (std::memchr(err, '\0', sizeof err) == nullptr) {
        fz_fail("master_option_value's refusal not terminated");
    }
    return 0;
}
