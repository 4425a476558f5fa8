// Anipose calibration.toml: a strict reader for the subset Anipose writes (tables, key = value, strings,
// numbers, booleans, arrays) and a writer that prints numbers the way Python's toml module does (repr), so
// a file read and written again comes out byte for byte the same.
#include "ratbody/data/calibration.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "ratbody/error.hpp"
#include "ratbody/atomic_file.hpp"

namespace ratbody::data {
namespace {

struct Value {
  enum Kind { Number, String, Bool, Array } kind = Number;
  double number = 0;
  bool integer = false;
  std::string text;  // the source text (numbers, booleans, strings as written)
  std::vector<Value> items;
};

struct ValueParser {
  const std::string& s;
  size_t i = 0;
  std::string where;
  [[noreturn]] void fail(const std::string& what) const { throw InputError(where + ": " + what); }
  void ws() {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\n' || s[i] == '\r')) ++i;
  }
  Value parse() {
    ws();
    if (i >= s.size()) fail("missing value");
    Value v;
    if (s[i] == '[') {
      v.kind = Value::Array;
      ++i;
      for (;;) {
        ws();
        if (i < s.size() && s[i] == ']') { ++i; break; }
        v.items.push_back(parse());
        ws();
        if (i < s.size() && s[i] == ',') { ++i; continue; }
        if (i < s.size() && s[i] == ']') { ++i; break; }
        fail("expected ',' or ']' in array");
      }
      return v;
    }
    if (s[i] == '"') {
      size_t j = s.find('"', i + 1);
      if (j == std::string::npos) fail("unterminated string");
      v.kind = Value::String;
      v.text = s.substr(i + 1, j - i - 1);
      if (v.text.find('\\') != std::string::npos) fail("escapes in strings are not supported");
      i = j + 1;
      return v;
    }
    size_t j = i;
    while (j < s.size() && s[j] != ',' && s[j] != ']' && s[j] != ' ' && s[j] != '\t' && s[j] != '\n') ++j;
    v.text = s.substr(i, j - i);
    i = j;
    if (v.text == "true" || v.text == "false") {
      v.kind = Value::Bool;
      return v;
    }
    const char* b = v.text.data();
    const char* e = b + v.text.size();
    auto r = std::from_chars(b + (*b == '+'), e, v.number);
    if (r.ec != std::errc() || r.ptr != e || !std::isfinite(v.number)) fail("'" + v.text + "' is not a number");
    v.integer = v.text.find_first_of(".eE") == std::string::npos;
    return v;
  }
};

// Python's repr of a float: shortest round-trip digits; fixed notation for 1e-4 <= |x| < 1e16, else d.ddde±XX.
std::string py_float(double x) {
  if (x == 0) return std::signbit(x) ? "-0.0" : "0.0";
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::scientific);
  std::string sci(buf, r.ptr);
  size_t epos = sci.find('e');
  int exp = std::stoi(sci.substr(epos + 1));
  std::string mant = sci.substr(0, epos);
  bool neg = mant[0] == '-';
  if (neg) mant.erase(0, 1);
  std::string digits;
  for (char c : mant)
    if (c != '.') digits += c;
  std::string out;
  if (exp >= -4 && exp < 16) {
    if (exp < 0) {
      out = "0." + std::string(-exp - 1, '0') + digits;
    } else if (static_cast<int>(digits.size()) <= exp + 1) {
      out = digits + std::string(exp + 1 - digits.size(), '0') + ".0";
    } else {
      out = digits.substr(0, exp + 1) + "." + digits.substr(exp + 1);
    }
    return (neg ? "-" : "") + out;
  }
  out = digits.substr(0, 1);
  if (digits.size() > 1) out += "." + digits.substr(1);
  std::snprintf(buf, sizeof buf, "e%c%02d", exp < 0 ? '-' : '+', std::abs(exp));
  return (neg ? "-" : "") + out + buf;
}

std::string fmt_array(const double* x, int n) {
  std::string s = "[";
  for (int k = 0; k < n; ++k) s += " " + py_float(x[k]) + ",";
  return s + "]";
}

}  // namespace

Calibration parse_calibration(const std::string& text, const std::string& source) {
  Calibration c;
  std::istringstream in(text);
  std::string line, table;
  int lineno = 0;
  std::map<std::string, std::map<std::string, std::pair<Value, int>>> tables;
  std::vector<std::string> order;
  while (std::getline(in, line)) {
    ++lineno;
    int start_line = lineno;
    std::string where = source + ":" + std::to_string(start_line);
    auto strip = [](std::string s) {
      size_t hash = s.find('#');
      if (hash != std::string::npos && s.find('"') == std::string::npos) s = s.substr(0, hash);
      size_t a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
      return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
    };
    std::string l = strip(line);
    if (l.empty()) continue;
    if (l.front() == '[') {
      if (l.back() != ']' || l.size() < 3 || l[1] == '[') throw InputError(where + ": malformed table header '" + l + "'");
      table = strip(l.substr(1, l.size() - 2));
      if (tables.count(table)) throw InputError(where + ": table [" + table + "] appears twice");
      tables[table];
      order.push_back(table);
      continue;
    }
    size_t eq = l.find('=');
    if (eq == std::string::npos) throw InputError(where + ": expected 'key = value'");
    if (table.empty()) throw InputError(where + ": key outside a table");
    std::string key = strip(l.substr(0, eq)), value = l.substr(eq + 1);
    // An array may continue over several lines: read on until the brackets balance.
    auto depth = [](const std::string& s) {
      int d = 0;
      bool str = false;
      for (char ch : s) {
        if (ch == '"') str = !str;
        if (!str) d += ch == '[' ? 1 : ch == ']' ? -1 : 0;
      }
      return d;
    };
    while (depth(value) > 0 && std::getline(in, line)) {
      ++lineno;
      value += "\n" + strip(line);
    }
    if (key.empty() || key.find_first_of(" \t\"") != std::string::npos) throw InputError(where + ": bad key '" + key + "'");
    ValueParser p{value, 0, where};
    Value v = p.parse();
    p.ws();
    if (p.i != value.size()) throw InputError(where + ": unexpected text after the value of '" + key + "'");
    if (tables[table].count(key)) throw InputError(where + ": key '" + key + "' appears twice in [" + table + "]");
    tables[table][key] = {v, start_line};
  }
  // cam_0, cam_1, ... consecutive; [metadata] optional; nothing else.
  int ncam = 0;
  for (const auto& t : order) {
    if (t == "metadata") continue;
    if (t != "cam_" + std::to_string(ncam))
      throw InputError(source + ": table [" + t + "] is not [cam_" + std::to_string(ncam) + "] or [metadata]");
    ++ncam;
  }
  if (ncam == 0) throw InputError(source + ": no [cam_N] tables");
  for (int k = 0; k < ncam; ++k) {
    std::string t = "cam_" + std::to_string(k);
    auto& kv = tables[t];
    auto get = [&](const std::string& key) -> std::pair<const Value&, std::string> {
      auto it = kv.find(key);
      if (it == kv.end()) throw InputError(source + ": [" + t + "] has no '" + key + "'");
      return {it->second.first, source + ":" + std::to_string(it->second.second) + ": [" + t + "] " + key};
    };
    auto nums = [&](const std::string& key, size_t n) {
      auto [v, where] = get(key);
      if (v.kind != Value::Array || v.items.size() != n)
        throw InputError(where + ": expected an array of " + std::to_string(n) + " numbers");
      std::vector<double> out;
      for (const auto& x : v.items) {
        if (x.kind != Value::Number) throw InputError(where + ": '" + x.text + "' is not a number");
        out.push_back(x.number);
      }
      return out;
    };
    CameraCalibration cam;
    {
      auto [v, where] = get("name");
      if (v.kind != Value::String) throw InputError(where + ": expected a string");
      cam.name = v.text;
    }
    {
      auto [v, where] = get("size");
      auto s = nums("size", 2);
      if (!v.items[0].integer || !v.items[1].integer || s[0] <= 0 || s[1] <= 0)
        throw InputError(where + ": expected two positive integers");
      cam.width = static_cast<int>(s[0]);
      cam.height = static_cast<int>(s[1]);
    }
    {
      auto [v, where] = get("matrix");
      if (v.kind != Value::Array || v.items.size() != 3) throw InputError(where + ": expected a 3x3 array");
      for (int r = 0; r < 3; ++r) {
        const Value& row = v.items[r];
        if (row.kind != Value::Array || row.items.size() != 3) throw InputError(where + ": expected a 3x3 array");
        for (int col = 0; col < 3; ++col) {
          if (row.items[col].kind != Value::Number) throw InputError(where + ": '" + row.items[col].text + "' is not a number");
          cam.matrix[r][col] = row.items[col].number;
        }
      }
    }
    auto d = nums("distortions", 5);
    auto rv = nums("rotation", 3);
    auto tv = nums("translation", 3);
    std::copy(d.begin(), d.end(), cam.distortions.begin());
    std::copy(rv.begin(), rv.end(), cam.rotation.begin());
    std::copy(tv.begin(), tv.end(), cam.translation.begin());
    for (const auto& [key, val] : kv) {
      static const std::set<std::string> known = {"name", "size", "matrix", "distortions", "rotation", "translation"};
      if (!known.count(key))
        throw InputError(source + ":" + std::to_string(val.second) + ": [" + t + "] unknown key '" + key + "'");
    }
    c.cameras.push_back(cam);
  }
  if (tables.count("metadata"))
    for (const auto& [key, val] : tables["metadata"]) {
      if (val.first.kind == Value::Array) throw InputError(source + ":" + std::to_string(val.second) + ": [metadata] arrays are not supported");
      c.metadata[key] = val.first.kind == Value::String ? "\"" + val.first.text + "\"" : val.first.text;
    }
  return c;
}

Calibration read_calibration(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path + ": cannot open");
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_calibration(ss.str(), path);
}

std::string format_calibration(const Calibration& c) {
  std::ostringstream o;
  for (size_t k = 0; k < c.cameras.size(); ++k) {
    const auto& cam = c.cameras[k];
    if (k) o << "\n";
    o << "[cam_" << k << "]\n";
    o << "name = \"" << cam.name << "\"\n";
    o << "size = [ " << cam.width << ", " << cam.height << ",]\n";
    o << "matrix = [";
    for (const auto& row : cam.matrix) o << " " << fmt_array(row.data(), 3) << ",";
    o << "]\n";
    o << "distortions = " << fmt_array(cam.distortions.data(), 5) << "\n";
    o << "rotation = " << fmt_array(cam.rotation.data(), 3) << "\n";
    o << "translation = " << fmt_array(cam.translation.data(), 3) << "\n";
  }
  if (!c.metadata.empty()) {
    o << "\n[metadata]\n";
    // Anipose writes adjusted before error; keep that order, others after.
    for (const char* key : {"adjusted", "error"})
      if (auto it = c.metadata.find(key); it != c.metadata.end()) o << key << " = " << it->second << "\n";
    for (const auto& [key, val] : c.metadata)
      if (key != "adjusted" && key != "error") o << key << " = " << val << "\n";
  }
  return o.str();
}

void write_calibration(const std::string& path, const Calibration& c) {
  const std::string text = format_calibration(c);
  write_file_atomically(path, [&](std::ostream& f) { f << text; });
}

}  // namespace ratbody::data
