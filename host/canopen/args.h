/*
 * args.h -- the command-line options of every host command (`jaco2 ...`,
 * `jaco2-master-demo`): one parser, on CLI11 (libcli11-dev), so that every
 * command takes its options the same way:
 *
 *   --opt VALUE, --opt=VALUE, -x VALUE, -xVALUE; flags -x, --flag (a flag
 *   given a value, --flag=1, is refused); options before, between or after
 *   the operands; a negative number is an operand or a value, never an
 *   option; `--` ends the options; -h/--help asks for the command's help.
 *
 * A problem is named, with what to do: "unknown option '--fast'", "--hold
 * needs a value: --hold VALUE or --hold=VALUE", "--hold '1e15': expected
 * 0..1000000 s", "--hb-timeout is now --heartbeat-timeout (the same value)".
 * CLI11 is included by args.cpp alone (one translation unit compiles it).
 */
#ifndef JACO2_CANOPEN_ARGS_H
#define JACO2_CANOPEN_ARGS_H

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace jaco2::args {

/* A number option's range, and the words of its refusal:
 * "NAME 'TEXT': expected [a whole number ][0 (off) or ]LO..HI UNIT[ NOTE]"
 * ("(LO, HI]" when lo_open), or "NAME 'TEXT': expected EXPECTED" when
 * expected is given. */
struct Range {
    double lo, hi;
    const char *unit;
    bool lo_open = false;  /* lo itself is outside */
    bool zero_off = false; /* 0 is allowed too: off */
    bool integer = false;  /* whole numbers only */
    const char *note = ""; /* " (the nodes beat every 100 ms)" */
    const char *expected = nullptr;
};

/* text as a number within r: true with v; false with the refusal in err
 * (v untouched). Numbers are canopen/text.h's parse_number(). */
bool check_number(const char *name, const char *text, const Range &r, double &v, std::string &err);

/* Options that were renamed so that one thing has one name in every
 * command (docs/host.md, "Options"): the new long name of an old one
 * ("--hb-timeout" -> "--heartbeat-timeout"), or nullptr. A parser that has
 * the new name refuses the old one, naming the new. */
const char *option_renamed_to(const char *old_name);

enum class Result { go, help, error };

class Parser {
public:
    /* A value's check: true, or false with the refusal in err. */
    using Check = std::function<bool(const std::string &value, std::string &err)>;

    Parser();
    ~Parser();
    Parser(const Parser &) = delete;
    Parser &operator=(const Parser &) = delete;

    /* An option with one value, named "-b,--bus" or "--clock" (the long name
     * is the option's name in messages); the last one given counts. */
    void text(const char *names, std::string &out, Check check = nullptr);
    /* A number option within r. */
    void number(const char *names, double &out, const Range &r);
    /* A flag. */
    void flag(const char *names, bool &out);
    /* An option with every value up to the next option (--deg Q1 .. Q6). */
    void values(const char *names, std::vector<std::string> &out);

    /* Parses argv[1..argc-1] (argv[0] is the command's name): Result::help
     * for -h/--help; Result::error with the problem in error(); else
     * Result::go with the operands in operands(). A parser parses again and
     * again, each parse from nothing (the options' targets are written only
     * for the options given: a caller resets them before). */
    Result parse(int argc, char *const *argv);

    const std::string &error() const;
    const std::vector<std::string> &operands() const;
    /* How often option `name` (its long name, or its only name) was given. */
    int occurrences(const char *name) const;
    bool given(const char *name) const { return occurrences(name) > 0; }

    /* The problem as the commands print it: "PROG: problem (PROG --help)". */
    std::string message(const char *prog) const;

    /* parse(), then the problem on stderr as "PROG: problem (PROG --help)":
     * -1 to go on, 0 after usage() (the help, on stdout), 1 after a problem. */
    int parse_or_help(const char *prog, int argc, char *const *argv,
                      const std::function<void()> &usage);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace jaco2::args

#endif
