#include "fist/cli/args.h"

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "fist/common/error.h"

namespace fist::cli {

Args::Args(std::string usage, std::string summary) : usage_(std::move(usage)), summary_(std::move(summary)) {}

Args& Args::option(const std::string& name, const std::string& def, const std::string& help, const std::string& value) {
  specs_.push_back({name, def, help, false, false, false, value});
  values_[name] = def;
  return *this;
}
Args& Args::required(const std::string& name, const std::string& help) {
  specs_.push_back({name, "", help, false, true});
  return *this;
}
Args& Args::flag(const std::string& name, const std::string& help) {
  specs_.push_back({name, "", help, true});
  values_[name] = "0";
  return *this;
}
Args& Args::positional(const std::string& name, const std::string& help) {
  specs_.push_back({name, "", help, false, true, true});
  return *this;
}

const Args::Spec& Args::spec(const std::string& name) const {
  for (const auto& s : specs_)
    if (s.name == name) return s;
  throw Error("internal: undeclared option '" + name + "'");
}

namespace {

bool contains(const std::string& text, const char* part) { return text.find(part) != std::string::npos; }

bool is_integer_text(const std::string& v) {
  return !v.empty() && v.find_first_not_of("0123456789") == std::string::npos;
}

bool is_number_text(const std::string& v) {
  char* end = nullptr;
  std::strtod(v.c_str(), &end);
  return !v.empty() && *end == '\0';
}

}  // namespace

std::string Args::value_name(const Spec& s) const {
  if (!s.value.empty()) return s.value;
  // As the usage line spells it: "--out DIR", "--skills MODEL".
  const std::string tag = "--" + s.name + " ";
  for (size_t at = usage_.find(tag); at != std::string::npos; at = usage_.find(tag, at + 1)) {
    size_t end = at + tag.size();
    while (end < usage_.size() && usage_[end] != ' ' && usage_[end] != ']' && usage_[end] != ')' && usage_[end] != '|')
      ++end;
    const std::string word = usage_.substr(at + tag.size(), end - at - tag.size());
    if (!word.empty() && std::isupper(static_cast<unsigned char>(word[0]))) return word;
  }
  // Else from the option's name, what its help says the value is, then its default.
  const auto ends_with = [&](const char* suffix) {
    const std::string x = suffix;
    return s.name.size() >= x.size() && s.name.compare(s.name.size() - x.size(), x.size(), x) == 0;
  };
  if (ends_with("dir")) return "DIR";
  if (ends_with("layout")) return "LAYOUT";
  if (ends_with("skills") || ends_with("model")) return s.name == "model" ? "DIR" : "MODEL";
  const std::string& h = s.help;
  if (contains(h, "X,Y")) return "X,Y";
  if (contains(h, "model.pt") || contains(h, "model file")) return "MODEL";
  if (contains(h, "PNG")) return "PNG";
  if (contains(h, "HDF5") || contains(h, "JSON") || contains(h, "CSV") || contains(h, "file")) return "FILE";
  if (contains(h, "folder") || contains(h, "directory")) return "DIR";
  if (contains(h, "comma")) return "LIST";
  // A default the help states, "(default 500)", for an option whose own default is empty.
  std::string stated = s.def;
  if (stated.empty()) {
    const auto at = h.find("(default ");
    if (at != std::string::npos) {
      const auto start = at + 9, end = h.find_first_of(" ,;)", start);
      stated = h.substr(start, end == std::string::npos ? std::string::npos : end - start);
    }
  }
  if (contains(h, "seed") || contains(h, "threads") || contains(h, "epochs") || contains(h, "runs of") ||
      is_integer_text(stated))
    return "N";
  if (contains(h, "rad") || contains(h, "this many skills") || contains(h, "seconds")) return "X";
  if (is_number_text(stated)) return "X";
  if (!s.def.empty() || contains(h, " or ")) return "NAME";
  return "TEXT";
}

std::string Args::help() const {
  std::ostringstream out;
  out << "usage: " << usage_ << "\n\n" << summary_ << "\n";
  bool any_pos = false;
  for (const auto& s : specs_)
    if (s.is_positional) {
      if (!any_pos) out << "\narguments:\n";
      any_pos = true;
      out << "  " << s.name << "\n      " << s.help << "\n";
    }
  out << "\noptions:\n";
  for (const auto& s : specs_) {
    if (s.is_positional) continue;
    out << "  --" << s.name;
    if (!s.is_flag) out << " " << value_name(s);
    if (s.is_required)
      out << "  (required)";
    else if (!s.is_flag && !s.def.empty())
      out << "  (default: " << s.def << ")";
    out << "\n      " << s.help << "\n";
  }
  out << "  --help\n      show this help\n";
  return out.str();
}

bool Args::parse(const std::vector<std::string>& argv) {
  size_t next_positional = 0;
  std::vector<const Spec*> positionals;
  for (const auto& s : specs_)
    if (s.is_positional) positionals.push_back(&s);
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(help().c_str(), stdout);
      return false;
    }
    if (a.rfind("--", 0) == 0) {
      std::string name = a.substr(2), value;
      bool has_value = false;
      const auto eq = name.find('=');
      if (eq != std::string::npos) {
        value = name.substr(eq + 1);
        name = name.substr(0, eq);
        has_value = true;
      }
      const Spec* found = nullptr;
      for (const auto& s : specs_)
        if (s.name == name && !s.is_positional) found = &s;
      if (!found) throw UsageError("unknown option '--" + name + "' (see --help)");
      if (found->is_flag) {
        if (has_value) throw UsageError("option '--" + name + "' takes no value");
        values_[name] = "1";
      } else {
        if (!has_value) {
          // The next word is the value, unless it is another option (a forgotten value would
          // otherwise swallow the next flag silently); --name=--x passes such a value.
          if (i + 1 >= argv.size() || argv[i + 1].rfind("--", 0) == 0)
            throw UsageError("option '--" + name + "' needs a value" +
                        (i + 1 < argv.size() ? " (got the option '" + argv[i + 1] + "')" : std::string()));
          value = argv[++i];
        }
        values_[name] = value;
      }
      given_[name] = true;
    } else {
      if (next_positional >= positionals.size()) throw UsageError("unexpected argument '" + a + "' (see --help)");
      values_[positionals[next_positional]->name] = a;
      given_[positionals[next_positional]->name] = true;
      ++next_positional;
    }
  }
  for (const auto& s : specs_)
    if (s.is_required && !given_.count(s.name))
      throw UsageError(s.is_positional ? "missing argument " + s.name + " (see --help)"
                                  : "missing required option '--" + s.name + "' (see --help)");
  return true;
}

std::string Args::str(const std::string& name) const {
  spec(name);
  auto it = values_.find(name);
  return it == values_.end() ? "" : it->second;
}

int64_t Args::integer(const std::string& name) const {
  const std::string v = str(name);
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0' || errno != 0)
    throw UsageError("option '--" + name + "' expects an integer, got '" + v + "'");
  return x;
}

uint64_t Args::seed(const std::string& name) const {
  const int64_t x = integer(name);
  if (x < 0) throw UsageError("option '--" + name + "' expects a seed (a non-negative integer), got '" + str(name) + "'");
  return static_cast<uint64_t>(x);
}

double Args::number(const std::string& name) const {
  const std::string v = str(name);
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0') throw UsageError("option '--" + name + "' expects a number, got '" + v + "'");
  return x;
}

std::array<double, 2> Args::point(const std::string& name) const {
  const std::string v = str(name);
  const auto comma = v.find(',');
  char* end1 = nullptr;
  char* end2 = nullptr;
  const double x = std::strtod(v.c_str(), &end1);
  const double y = comma == std::string::npos ? 0.0 : std::strtod(v.c_str() + comma + 1, &end2);
  if (comma == std::string::npos || comma == 0 || end1 != v.c_str() + comma || end2 == v.c_str() + comma + 1 ||
      *end2 != '\0')
    throw UsageError("option '--" + name + "' expects X,Y (two numbers), got '" + v + "'");
  return {x, y};
}

bool Args::is_set(const std::string& name) const { return str(name) == "1"; }
bool Args::given(const std::string& name) const { return given_.count(name) > 0; }

}  // namespace fist::cli
