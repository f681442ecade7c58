/* text.cpp -- the host's number parser and JSON string writer (text.h). */
#include "text.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace jaco2::text {

bool parse_number(const char *text, double &value)
{
    if (text == nullptr || *text == '\0') return false;
    errno = 0;
    char *end = nullptr;
    const double v = std::strtod(text, &end);
    if (end == text || *end != '\0' || errno == ERANGE || !std::isfinite(v)) return false;
    value = v;
    return true;
}

std::string json_string(const std::string &s)
{
    std::string out = "\"";
    for (const char ch : s) {
        const auto u = static_cast<unsigned char>(ch);
        if (ch == '"' || ch == '\\') {
            out += '\\';
            out += ch;
        } else if (u < 0x20 || u == 0x7F) {
            char b[8];
            std::snprintf(b, sizeof b, "\\u%04x", u);
            out += b;
        } else {
            out += ch;
        }
    }
    out += '"';
    return out;
}

}  // namespace jaco2::text
