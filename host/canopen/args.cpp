/*
 * args.cpp -- the options of every host command on CLI11 (args.h).
 *
 * CLI11 splits the command line: which option each word is, its value
 * (--opt VALUE, --opt=VALUE, -xVALUE, clusters of short flags), negative
 * numbers as operands, `--`, -h/--help. This file adds what CLI11 does not
 * say in the project's words: a pass over the words before "--" notes how
 * each option was spelled and what followed it, so that a missing value, a
 * flag given a value, an old option name or an unknown option is named as
 * the docs show; every value is then checked (range, form) here, before the
 * command touches anything.
 */
#include "args.h"

#include "text.h"

#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>

namespace jaco2::args {

namespace {

const char *const kRenamed[][2] = {
    {"--hb-timeout", "--heartbeat-timeout"},
    {"--watch-host", "--host-watch"},
};

enum class Kind { text, number, flag, values, renamed };

struct Opt {
    Kind kind = Kind::text;
    std::string names;   /* for CLI11: "-b,--bus" */
    std::string name;    /* in messages: the long name, or the only one */
    char letter = 0;     /* the short letter, 0: none */
    std::string *text_out = nullptr;
    double *number_out = nullptr;
    bool *flag_out = nullptr;
    std::vector<std::string> *values_out = nullptr;
    Range range{0, 0, ""};
    Parser::Check check;
    /* what CLI11 fills */
    std::string raw;
    std::vector<std::string> raw_values;
    bool raw_flag = false;
    /* the pass over the words: the last occurrence */
    int occurrences = 0;
    std::string spelled;  /* "-s", "--hold" */
    bool inline_value = false;
    bool has_next = false;
    std::string next;
    /* a flag's first occurrence given a value ("--raw"), whichever came last */
    std::string valued;

    /* What a parse found, forgotten before the next one. */
    void forget()
    {
        raw.clear();
        raw_values.clear();
        raw_flag = false;
        occurrences = 0;
        spelled.clear();
        inline_value = false;
        has_next = false;
        next.clear();
        valued.clear();
    }
};

/* A word that is an option (or "--"), not an operand: a negative number is an operand. */
bool option_like(const std::string &w)
{
    double v = 0;
    return w.size() > 1 && w[0] == '-' && !text::parse_number(w.c_str(), v);
}

/* "-.5" as "-0.5" (the same number), which CLI11 would take for an option '-.'. */
std::string normalised(const std::string &w)
{
    double v = 0;
    if (w.size() > 2 && w[0] == '-' && w[1] == '.' && text::parse_number(w.c_str(), v))
        return "-0" + w.substr(1);
    return w;
}

}  // namespace

const char *option_renamed_to(const char *old_name)
{
    for (const auto &r : kRenamed)
        if (std::strcmp(r[0], old_name) == 0) return r[1];
    return nullptr;
}

bool check_number(const char *name, const char *text, const Range &r, double &v, std::string &err)
{
    if (text == nullptr) text = "";
    double x = 0;
    const bool number = text::parse_number(text, x);
    const bool in = x >= r.lo && x <= r.hi && !(r.lo_open && x <= r.lo);
    if (number && (in || (r.zero_off && x == 0)) && !(r.integer && x != std::floor(x))) {
        v = x;
        return true;
    }
    char buf[320];
    if (r.expected != nullptr) {
        std::snprintf(buf, sizeof buf, "%s '%.160s': expected %s", name, text, r.expected);
    } else {
        char range[80];
        std::snprintf(range, sizeof range, r.lo_open ? "(%.15g, %.15g]" : "%.15g..%.15g", r.lo, r.hi);
        std::snprintf(buf, sizeof buf, "%s '%.160s': expected %s%s%s%s%s%s", name, text,
                      r.integer ? "a whole number " : "", r.zero_off ? "0 (off) or " : "", range,
                      *r.unit != '\0' ? " " : "", r.unit, r.note);
    }
    err = buf;
    return false;
}

struct Parser::Impl {
    std::deque<Opt> opts; /* stable addresses: CLI11 holds pointers into them */
    std::vector<std::string> operands;
    std::string error, hint;
    /* CLI11's parser of opts, made by the first parse (and again when an
     * option came after it): a parser used again does not build it again
     * (making a CLI::App is most of a short command line's time) */
    std::unique_ptr<CLI::App> cli11;
    std::size_t bound = 0; /* how many of opts cli11 knows */

    CLI::App &cli()
    {
        if (!cli11 || bound != opts.size()) {
            cli11 = std::make_unique<CLI::App>();
            cli11->allow_extras(true);
            cli11->set_help_flag("-h,--help");
            bind(*cli11);
            bound = opts.size();
        }
        return *cli11;
    }

    Opt &add(Kind kind, const char *names)
    {
        opts.emplace_back();
        Opt &o = opts.back();
        o.kind = kind;
        o.names = names;
        std::string rest = names;
        for (std::size_t p = 0; p <= rest.size();) {
            const std::size_t comma = rest.find(',', p);
            const std::string n = rest.substr(p, comma == std::string::npos ? std::string::npos : comma - p);
            if (n.size() == 2 && n[0] == '-') o.letter = n[1];
            if (n.size() > 2 || o.name.empty()) o.name = n;
            if (comma == std::string::npos) break;
            p = comma + 1;
        }
        return o;
    }

    Opt *find(const std::string &word)
    {
        const bool lng = word.rfind("--", 0) == 0;
        const std::string name = lng ? word.substr(0, word.find('=')) : word.substr(0, 2);
        for (Opt &o : opts) {
            if (lng ? name == o.name : (o.letter != 0 && name[1] == o.letter)) return &o;
        }
        return nullptr;
    }

    /* The pass over the words before "--": how each option was given (the
     * last time), and what followed it. */
    void note(const std::vector<std::string> &w)
    {
        for (std::size_t i = 0; i < w.size(); i++) {
            if (!option_like(w[i])) continue;
            Opt *o = find(w[i]);
            if (o == nullptr) continue;
            const bool lng = w[i].rfind("--", 0) == 0;
            o->occurrences++;
            o->spelled = lng ? w[i].substr(0, w[i].find('=')) : w[i].substr(0, 2);
            o->inline_value = lng ? w[i].find('=') != std::string::npos : w[i].size() > 2;
            o->has_next = i + 1 < w.size();
            o->next = o->has_next ? w[i + 1] : "";
            if (o->kind == Kind::flag && lng && o->inline_value && o->valued.empty()) o->valued = o->spelled;
            const bool takes = o->kind == Kind::text || o->kind == Kind::number || o->kind == Kind::renamed;
            if (takes && !o->inline_value && o->has_next && !option_like(w[i + 1])) i++;
        }
    }

    void bind(CLI::App &app)
    {
        for (Opt &o : opts) {
            switch (o.kind) {
            case Kind::flag: app.add_flag(o.names, o.raw_flag); break;
            case Kind::values:
                app.add_option(o.names, o.raw_values)->expected(0, CLI::detail::expected_max_vector_size);
                break;
            default:
                app.add_option(o.names, o.raw)->expected(0, 1)->multi_option_policy(
                    CLI::MultiOptionPolicy::TakeLast);
                break;
            }
        }
    }

    bool fail(const std::string &problem, const char *why = "")
    {
        error = problem;
        hint = why;
        return false;
    }

    /* What CLI11 left of the words before "--": the operands, or an unknown option. */
    bool sort_remaining(const std::vector<std::string> &rest)
    {
        for (const std::string &w : rest) {
            if (option_like(w)) {
                return fail("unknown option '" +
                            (w.rfind("--", 0) == 0 ? w.substr(0, w.find('=')) : w.substr(0, 2)) + "'");
            } else {
                operands.push_back(w);
            }
        }
        return true;
    }

    /* One option's value: given the right way, and valid; into its target. */
    bool take(Opt &o)
    {
        if (o.occurrences == 0) return true;
        if (o.kind == Kind::flag) {
            if (!o.valued.empty()) return fail(o.valued + " takes no value"); /* even if given again without */
            *o.flag_out = o.raw_flag;
            return true;
        }
        if (o.kind == Kind::values) {
            *o.values_out = o.raw_values;
            return true;
        }
        if (o.raw.empty()) {
            const bool lng = o.spelled.rfind("--", 0) == 0;
            std::string got;
            if (!o.inline_value && o.has_next && option_like(o.next)) got = " (got '" + o.next + "', an option)";
            return fail(o.spelled + " needs a value" + got + ": " + o.spelled + " VALUE or " + o.spelled +
                        (lng ? "=" : "") + "VALUE");
        }
        std::string why;
        if (o.kind == Kind::number) {
            if (!check_number(o.name.c_str(), o.raw.c_str(), o.range, *o.number_out, why)) return fail(why);
            return true;
        }
        if (o.check && !o.check(o.raw, why)) return fail(why);
        *o.text_out = o.raw;
        return true;
    }
};

Parser::Parser() : impl_(new Impl) {}
Parser::~Parser() = default;

void Parser::text(const char *names, std::string &out, Check check)
{
    Opt &o = impl_->add(Kind::text, names);
    o.text_out = &out;
    o.check = std::move(check);
}

void Parser::number(const char *names, double &out, const Range &r)
{
    Opt &o = impl_->add(Kind::number, names);
    o.number_out = &out;
    o.range = r;
}

void Parser::flag(const char *names, bool &out) { impl_->add(Kind::flag, names).flag_out = &out; }

void Parser::values(const char *names, std::vector<std::string> &out)
{
    impl_->add(Kind::values, names).values_out = &out;
}

Result Parser::parse(int argc, char *const *argv)
{
    Impl &m = *impl_;
    m.operands.clear();
    m.error.clear();
    m.hint.clear();
    for (Opt &o : m.opts) o.forget();
    /* the old names of the options this command has: refused, naming the new */
    for (const auto &r : kRenamed) {
        bool has_new = false, has_old = false;
        for (const Opt &o : m.opts) {
            has_new = has_new || o.name == r[1];
            has_old = has_old || o.name == r[0];
        }
        if (has_new && !has_old) m.add(Kind::renamed, r[0]);
    }
    /* the words before "--" go to CLI11 (which would take a "--" after an
     * option's value for the end of that value), the rest are operands */
    std::vector<std::string> words, tail;
    bool mark = false;
    for (int i = 1; i < argc; i++) {
        if (mark) tail.emplace_back(argv[i]);
        else if (std::strcmp(argv[i], "--") == 0) mark = true;
        else words.emplace_back(normalised(argv[i]));
    }
    m.note(words);
    /* CLI11 reads "[]" and "{}" as an empty list and drops them: a stray one
     * would vanish unnoticed (the fuzzer's find: fk --deg 1 2 1 0 0 0 []) */
    for (const std::string &w : words)
        if (w == "[]" || w == "{}") {
            m.fail("unexpected argument '" + w + "'");
            return Result::error;
        }

    CLI::App &app = m.cli();
    std::vector<std::string> all{argc > 0 ? argv[0] : "jaco2"};
    all.insert(all.end(), words.begin(), words.end());
    std::vector<const char *> av;
    for (const std::string &s : all) av.push_back(s.c_str());
    try {
        app.parse(static_cast<int>(av.size()), av.data());
    } catch (const CLI::CallForHelp &) {
        return Result::help;
    } catch (const CLI::ParseError &e) {
        m.fail(e.what());
        return Result::error;
    }
    for (const Opt &o : m.opts)
        if (o.kind == Kind::renamed && o.occurrences > 0) {
            m.fail(o.spelled + " is now " + option_renamed_to(o.name.c_str()), "the same value");
            return Result::error;
        }
    if (!m.sort_remaining(app.remaining())) return Result::error;
    m.operands.insert(m.operands.end(), tail.begin(), tail.end());
    for (Opt &o : m.opts)
        if (o.kind != Kind::renamed && !m.take(o)) return Result::error;
    return Result::go;
}

const std::string &Parser::error() const { return impl_->error; }
const std::vector<std::string> &Parser::operands() const { return impl_->operands; }

int Parser::occurrences(const char *name) const
{
    for (const Opt &o : impl_->opts)
        if (o.name == name) return o.occurrences;
    return 0;
}

int Parser::parse_or_help(const char *prog, int argc, char *const *argv,
                          const std::function<void()> &usage)
{
    switch (parse(argc, argv)) {
    case Result::go: return -1;
    case Result::help: usage(); return 0;
    case Result::error: break;
    }
    std::fprintf(stderr, "%s\n", message(prog).c_str());
    return 1;
}

std::string Parser::message(const char *prog) const
{
    return std::string(prog) + ": " + impl_->error + " (" + impl_->hint + (impl_->hint.empty() ? "" : "; ") +
           prog + " --help)";
}

}  // namespace jaco2::args
