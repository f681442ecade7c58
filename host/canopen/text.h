/*
 * text.h -- the host's one number parser and one JSON string writer: the
 * command lines (jaco2, jaco2-master-demo), the daemon's event lines and
 * the client's JSON all use these, so a number or a text means the same
 * everywhere.
 */
#ifndef JACO2_TEXT_H
#define JACO2_TEXT_H

#include <string>

namespace jaco2::text {

/* One finite number in strtod's syntax, nothing trailing; false (value
 * untouched) if `text` is null or empty, has trailing characters, is not
 * finite or is out of double's range (1e999, 1e-999). */
bool parse_number(const char *text, double &value);

/* s as a JSON string, quotes included: '"' and '\' escaped, every control
 * character (below 0x20, and 0x7F) as \u00XX. */
std::string json_string(const std::string &s);

}  // namespace jaco2::text

#endif
