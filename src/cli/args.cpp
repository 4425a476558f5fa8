#include "cli/args.hpp"

#include <cstdio>
#include <sstream>

namespace ratbody::cli {

Args& Args::option(const std::string& name, const std::string& default_value, const std::string& help) {
  order_.push_back(name);
  specs_[name] = {default_value, help, false};
  values_[name] = default_value;
  return *this;
}

Args& Args::flag(const std::string& name, const std::string& help) {
  order_.push_back(name);
  specs_[name] = {"", help, true};
  values_[name] = "";
  return *this;
}

bool Args::parse(const std::vector<std::string>& args) {
  for (size_t i = 0; i < args.size(); ++i) {
    std::string a = args[i];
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
    auto it = specs_.find(name);
    if (it == specs_.end()) throw BadInput(command_ + ": unknown option --" + name + " (see --help)");
    if (it->second.is_flag) {
      if (inline_value) throw BadInput(command_ + ": --" + name + " takes no value");
      value = "1";
    } else if (!inline_value) {
      if (i + 1 >= args.size()) throw BadInput(command_ + ": --" + name + " needs a value");
      value = args[++i];
    }
    values_[name] = value;
    given_[name] = true;
  }
  return true;
}

const std::string& Args::str(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) throw std::logic_error("Args: undeclared option --" + name);
  return it->second;
}

bool Args::given(const std::string& name) const { return given_.count(name) > 0; }
bool Args::on(const std::string& name) const { return !str(name).empty(); }

long Args::integer(const std::string& name) const {
  const std::string& s = str(name);
  size_t pos = 0;
  long v = 0;
  try {
    v = std::stol(s, &pos);
  } catch (...) {
    pos = std::string::npos;
  }
  if (pos != s.size()) throw BadInput(command_ + ": --" + name + " expects an integer, got '" + s + "'");
  return v;
}

double Args::number(const std::string& name) const {
  const std::string& s = str(name);
  size_t pos = 0;
  double v = 0;
  try {
    v = std::stod(s, &pos);
  } catch (...) {
    pos = std::string::npos;
  }
  if (pos != s.size()) throw BadInput(command_ + ": --" + name + " expects a number, got '" + s + "'");
  return v;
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
    std::string left = "  --" + name + (s.is_flag ? "" : " VALUE");
    os << left << std::string(left.size() < 28 ? 28 - left.size() : 1, ' ') << s.help;
    if (!s.is_flag && !s.default_value.empty()) os << " (default: " + s.default_value + ")";
    os << "\n";
  }
  os << "  --help                    print this help\n";
  return os.str();
}

}  // namespace ratbody::cli
