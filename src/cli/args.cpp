#include "cli/args.hpp"

#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>

namespace ratbody::cli {
namespace {

// The words a yes/no option reads; 1 or 0 for a word, -1 for anything else.
int boolean_word(const std::string& w) {
  if (w == "1" || w == "yes" || w == "true" || w == "on") return 1;
  if (w == "0" || w == "no" || w == "false" || w == "off") return 0;
  return -1;
}

// A bound as a reader writes it: 1e6 rather than 1e+06 or 1000000.
std::string bound_text(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  std::string s = b;
  for (const char* from : {"e+0", "e+", "e-0"}) {
    const auto at = s.find(from);
    if (at != std::string::npos) {
      s.replace(at, std::string(from).size(), std::string(from) == "e-0" ? "e-" : "e");
      break;
    }
  }
  return s;
}

std::string range_text(double lo, double hi, Ends ends) {
  const bool low_open = ends == Ends::open_low, high_open = ends == Ends::open_high;
  if (std::isinf(hi)) return std::string(low_open ? "> " : ">= ") + bound_text(lo);
  return std::string(low_open ? "(" : "[") + bound_text(lo) + ", " + bound_text(hi) + (high_open ? ")" : "]");
}

// The whole of `s` read by `convert` (std::stol, std::stod), or nothing when it does not read all of it, reads
// nothing or is out of the type's range: the one parse behind integer()/integer_in() and number()/number_in().
template <class T, class Convert>
std::optional<T> parse_whole(const std::string& s, Convert convert) {
  size_t pos = 0;
  T v{};
  try {
    v = convert(s, &pos);
  } catch (...) {
    return std::nullopt;
  }
  if (pos != s.size()) return std::nullopt;
  return v;
}

std::optional<long> parse_integer(const std::string& s) {
  return parse_whole<long>(s, [](const std::string& t, size_t* pos) { return std::stol(t, pos); });
}

std::optional<double> parse_number(const std::string& s) {
  return parse_whole<double>(s, [](const std::string& t, size_t* pos) { return std::stod(t, pos); });
}

}  // namespace

Args& Args::declare(const std::string& name, Spec spec) {
  if (specs_.count(name) || aliases_.count(name)) throw std::logic_error("Args: --" + name + " declared twice");
  order_.push_back(name);
  values_[name] = spec.default_value;
  specs_[name] = std::move(spec);
  return *this;
}

Args& Args::option(const std::string& name, const std::string& default_value, const std::string& help) {
  return declare(name, {default_value, help, Kind::option, false, {}});
}

Args& Args::required_option(const std::string& name, const std::string& help) {
  return declare(name, {"", help, Kind::option, true, {}});
}

Args& Args::flag(const std::string& name, const std::string& help) { return declare(name, {"", help, Kind::flag, false, {}}); }

Args& Args::boolean(const std::string& name, bool default_value, const std::string& help) {
  return declare(name, {default_value ? "1" : "0", help, Kind::boolean, false, {}});
}

Args& Args::alias(const std::string& old_name, const std::string& name) {
  auto it = specs_.find(name);
  if (it == specs_.end()) throw std::logic_error("Args: alias --" + old_name + " of undeclared --" + name);
  if (specs_.count(old_name) || aliases_.count(old_name)) throw std::logic_error("Args: --" + old_name + " declared twice");
  aliases_[old_name] = name;
  it->second.old_names.push_back(old_name);
  return *this;
}

bool Args::parse(const std::vector<std::string>& args) {
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::fputs(help().c_str(), stdout);
      return false;
    }
    if (a.rfind("--", 0) != 0) throw BadInput(command_ + ": unexpected argument '" + a + "' (see --help)");
    std::string name = a.substr(2), value;
    bool inline_value = false;
    if (auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      inline_value = true;
    }
    const std::string as_written = "--" + name;
    bool negated = false;
    if (!specs_.count(name) && !aliases_.count(name) && name.rfind("no-", 0) == 0) {
      const std::string rest = name.substr(3);
      const std::string target = aliases_.count(rest) ? aliases_.at(rest) : rest;
      if (specs_.count(target) && specs_.at(target).kind == Kind::boolean) name = rest, negated = true;
    }
    // A yes/no option's old name was a 0/1 option: by it, a value always follows, as it did.
    bool old_name = false;
    if (auto al = aliases_.find(name); al != aliases_.end()) name = al->second, old_name = !negated;
    auto it = specs_.find(name);
    if (it == specs_.end()) throw BadInput(command_ + ": unknown option " + as_written + " (see --help)");
    switch (it->second.kind) {
      case Kind::flag:
        if (inline_value) throw BadInput(command_ + ": " + as_written + " takes no value");
        value = "1";
        break;
      case Kind::boolean: {
        if (negated && inline_value) throw BadInput(command_ + ": " + as_written + " takes no value");
        int v = 1;
        if (inline_value) {
          v = boolean_word(value);
        } else if (old_name) {
          if (i + 1 >= args.size()) throw BadInput(command_ + ": " + as_written + " needs a value");
          value = args[++i];
          v = boolean_word(value);
        } else if (i + 1 < args.size() && boolean_word(args[i + 1]) >= 0) {
          v = boolean_word(args[++i]);
        }
        if (v < 0) throw BadInput(command_ + ": " + as_written + " expects yes or no (1 or 0), got '" + value + "'");
        value = (v == 1) != negated ? "1" : "0";
        break;
      }
      case Kind::option:
        if (!inline_value) {
          if (i + 1 >= args.size()) throw BadInput(command_ + ": " + as_written + " needs a value");
          value = args[++i];
        }
        break;
    }
    values_[name] = value;
    given_[name] = true;
    spelled_[name] = as_written;
  }
  for (const auto& name : order_)
    if (specs_.at(name).required && str(name).empty())
      throw BadInput(command_ + ": --" + name + " is required (see --help)");
  return true;
}

const std::string& Args::str(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) throw std::logic_error("Args: undeclared option --" + name);
  return it->second;
}

bool Args::given(const std::string& name) const { return given_.count(name) > 0; }

bool Args::on(const std::string& name) const {
  const std::string& v = str(name);
  return specs_.at(name).kind == Kind::boolean ? v == "1" : !v.empty();
}

std::string Args::spelled(const std::string& name) const {
  auto it = spelled_.find(name);
  return it != spelled_.end() ? it->second : "--" + name;
}

long Args::integer(const std::string& name) const {
  const std::string& s = str(name);
  const auto v = parse_integer(s);
  if (!v) throw BadInput(command_ + ": " + spelled(name) + " expects an integer, got '" + s + "'");
  return *v;
}

double Args::number(const std::string& name) const {
  const std::string& s = str(name);
  const auto v = parse_number(s);
  if (!v) throw BadInput(command_ + ": " + spelled(name) + " expects a number, got '" + s + "'");
  return *v;
}

long Args::integer_in(const std::string& name, long lo, long hi) const {
  const std::string& s = str(name);
  const auto v = parse_integer(s);
  if (!v || *v < lo || *v > hi)
    throw BadInput(command_ + ": " + spelled(name) + " must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                   "], got '" + s + "'");
  return *v;
}

double Args::number_in(const std::string& name, double lo, double hi, Ends ends) const {
  const std::string& s = str(name);
  const auto v = parse_number(s);
  const bool above = v && (ends == Ends::open_low ? *v > lo : *v >= lo),
             below = v && (ends == Ends::open_high ? *v < hi : *v <= hi);
  if (!v || !std::isfinite(*v) || !above || !below)
    throw BadInput(command_ + ": " + spelled(name) + " must be a number " + (std::isinf(hi) ? "" : "in ") + range_text(lo, hi, ends) +
                   ", got '" + s + "'");
  return *v;
}

std::string Args::required(const std::string& name) const {
  if (str(name).empty()) throw BadInput(command_ + ": --" + name + " is required (see --help)");
  return str(name);
}

std::string Args::help() const {
  std::ostringstream os;
  os << "usage: ratbody " << command_ << " [options]\n" << summary_ << "\n\noptions:\n";
  for (const auto& name : order_) {
    const Spec& s = specs_.at(name);
    std::string left = "  --" + name;
    if (s.kind == Kind::option) left += " VALUE";
    os << left << std::string(left.size() < 28 ? 28 - left.size() : 1, ' ') << (s.required ? "(required) " : "") << s.help;
    if (s.kind == Kind::option && !s.default_value.empty()) os << " (default: " + s.default_value + ")";
    if (s.kind == Kind::boolean) os << (s.default_value == "1" ? " (default: on; off with --no-" + name + ")" : " (default: off)");
    for (const auto& old : s.old_names) os << " (old name: --" << old << ", kept until the next release)";
    os << "\n";
  }
  os << "  --help                    print this help\n";
  return os.str();
}

}  // namespace ratbody::cli
