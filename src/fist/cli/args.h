#pragma once
// A small command-line parser for `fist <command> [<subcommand>] --flag value ...`: typed getters,
// defaults shown in --help, and clear errors for unknown flags or malformed values.
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace fist::cli {

class Args {
 public:
  // `usage` is the command line shown in help, `summary` one sentence on what it does.
  Args(std::string usage, std::string summary);

  // Declares flags (before parse). `help` says what the value means; `def` is the default; `value`
  // names the value in --help (default: inferred, see value_name).
  Args& option(const std::string& name, const std::string& def, const std::string& help, const std::string& value = "");
  Args& required(const std::string& name, const std::string& help);
  Args& flag(const std::string& name, const std::string& help);  // boolean, no value
  Args& positional(const std::string& name, const std::string& help);

  // Parses argv; returns false when --help was asked (help already printed). Throws fist::Error
  // on an unknown flag, a missing value or a missing required flag.
  bool parse(const std::vector<std::string>& argv);

  std::string str(const std::string& name) const;
  int64_t integer(const std::string& name) const;
  // A non-negative integer (a negative one is an error, not a wrapped-around huge seed).
  uint64_t seed(const std::string& name) const;
  double number(const std::string& name) const;
  // "X,Y": two numbers separated by a comma.
  std::array<double, 2> point(const std::string& name) const;
  bool is_set(const std::string& name) const;  // boolean flags
  bool given(const std::string& name) const;   // the user passed it explicitly
  std::string help() const;

 private:
  struct Spec {
    std::string name, def, help;
    bool is_flag = false, is_required = false, is_positional = false;
    std::string value;  // the value's name in --help; empty: inferred
  };
  const Spec& spec(const std::string& name) const;
  // What --help shows for the option's value: the usage line's word for it (--out DIR), else one
  // its help text or default implies (FILE, MODEL, N, X, LIST, NAME, ...).
  std::string value_name(const Spec& s) const;
  std::string usage_, summary_;
  std::vector<Spec> specs_;
  std::map<std::string, std::string> values_;
  std::map<std::string, bool> given_;
};

}  // namespace fist::cli
