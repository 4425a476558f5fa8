#include "sim/mjcf.hpp"

#include <tinyxml2.h>

#include <cmath>
#include <map>
#include <sstream>

#include "ratbody/error.hpp"

namespace ratbody::sim {
namespace {

using Attrs = std::map<std::string, std::string>;

// One <default class>: the attributes it sets per element kind, already merged with its ancestors'.
struct DefaultClass {
  std::map<std::string, Attrs> by_element;  // "joint" -> {attr -> value}
};

struct Parser {
  const std::string& source;
  std::map<std::string, DefaultClass> classes;
  bool degrees = true;  // MuJoCo's default compiler angle unit
  std::string eulerseq = "xyz";
  MjModel model;

  [[noreturn]] void fail(const tinyxml2::XMLElement* e, const std::string& what) const {
    throw InputError(source + ":" + std::to_string(e ? e->GetLineNum() : 0) + ": " + what);
  }

  std::vector<double> numbers(const tinyxml2::XMLElement* e, const std::string& attr, const std::string& text,
                              size_t expect) const {
    std::istringstream is(text);
    std::vector<double> v;
    std::string tok;
    while (is >> tok) {
      size_t pos = 0;
      double x = 0;
      try {
        x = std::stod(tok, &pos);
      } catch (...) {
        pos = std::string::npos;
      }
      if (pos != tok.size() || !std::isfinite(x)) fail(e, "attribute " + attr + ": '" + tok + "' is not a number");
      v.push_back(x);
    }
    if (expect && v.size() != expect)
      fail(e, "attribute " + attr + " needs " + std::to_string(expect) + " numbers, got " + std::to_string(v.size()));
    return v;
  }

  void read_defaults(const tinyxml2::XMLElement* d, const DefaultClass& inherited) {
    const char* cls = d->Attribute("class");
    if (!cls || !*cls) fail(d, "nested <default> without a class");
    std::string name = cls;
    if (classes.count(name)) fail(d, "default class '" + name + "' defined twice");
    DefaultClass mine = inherited;
    for (auto* c = d->FirstChildElement(); c; c = c->NextSiblingElement()) {
      if (std::string(c->Name()) == "default") continue;
      Attrs& a = mine.by_element[c->Name()];
      for (auto* at = c->FirstAttribute(); at; at = at->Next()) a[at->Name()] = at->Value();
    }
    classes[name] = mine;
    for (auto* c = d->FirstChildElement("default"); c; c = c->NextSiblingElement("default")) read_defaults(c, mine);
  }

  // The attributes of element `e`: its class's defaults (own class, else the nearest childclass), then its own.
  Attrs resolve(const tinyxml2::XMLElement* e, const std::string& childclass) const {
    const char* own = e->Attribute("class");
    std::string cls = own ? own : (childclass.empty() ? "main" : childclass);
    Attrs a;
    auto it = classes.find(cls);
    if (it == classes.end()) {
      if (own || !childclass.empty()) fail(e, "unknown default class '" + cls + "'");
    } else if (auto k = it->second.by_element.find(e->Name()); k != it->second.by_element.end()) {
      a = k->second;
    }
    for (auto* at = e->FirstAttribute(); at; at = at->Next()) a[at->Name()] = at->Value();
    a["class"] = cls;
    return a;
  }

  double angle(double x) const { return degrees ? x * M_PI / 180.0 : x; }

  // Orientation from quat | euler | axisangle | zaxis | xyaxes (MuJoCo's alternatives).
  Eigen::Quaterniond orientation(const tinyxml2::XMLElement* e, const Attrs& a) const {
    int given = 0;
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    if (auto it = a.find("quat"); it != a.end()) {
      auto v = numbers(e, "quat", it->second, 4);
      q = Eigen::Quaterniond(v[0], v[1], v[2], v[3]);
      if (q.norm() < 1e-12) fail(e, "attribute quat is zero");
      q.normalize();
      ++given;
    }
    if (auto it = a.find("euler"); it != a.end()) {
      auto v = numbers(e, "euler", it->second, 3);
      for (int i = 0; i < 3; ++i) {
        char c = eulerseq[i];
        Eigen::Vector3d ax = Eigen::Vector3d::Zero();
        ax[std::tolower(c) - 'x'] = 1;
        Eigen::Quaterniond r(Eigen::AngleAxisd(angle(v[i]), ax));
        q = std::islower(c) ? Eigen::Quaterniond(q * r) : Eigen::Quaterniond(r * q);  // lower: moving axes
      }
      ++given;
    }
    if (auto it = a.find("axisangle"); it != a.end()) {
      auto v = numbers(e, "axisangle", it->second, 4);
      Eigen::Vector3d ax(v[0], v[1], v[2]);
      if (ax.norm() < 1e-12) fail(e, "attribute axisangle has a zero axis");
      q = Eigen::AngleAxisd(angle(v[3]), ax.normalized());
      ++given;
    }
    if (auto it = a.find("zaxis"); it != a.end()) {
      auto v = numbers(e, "zaxis", it->second, 3);
      Eigen::Vector3d z(v[0], v[1], v[2]);
      if (z.norm() < 1e-12) fail(e, "attribute zaxis is zero");
      q = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), z.normalized());
      ++given;
    }
    if (auto it = a.find("xyaxes"); it != a.end()) {
      auto v = numbers(e, "xyaxes", it->second, 6);
      Eigen::Vector3d x(v[0], v[1], v[2]), y(v[3], v[4], v[5]);
      if (x.norm() < 1e-12) fail(e, "attribute xyaxes has a zero x axis");
      x.normalize();
      y -= x * x.dot(y);
      if (y.norm() < 1e-12) fail(e, "attribute xyaxes: y is parallel to x");
      y.normalize();
      Eigen::Matrix3d m;
      m << x, y, x.cross(y);
      q = Eigen::Quaterniond(m);
      ++given;
    }
    if (given > 1) fail(e, "more than one orientation attribute");
    return q;
  }

  Eigen::Vector3d vec3(const tinyxml2::XMLElement* e, const Attrs& a, const std::string& key, Eigen::Vector3d def) const {
    auto it = a.find(key);
    if (it == a.end()) return def;
    auto v = numbers(e, key, it->second, 3);
    return {v[0], v[1], v[2]};
  }

  void read_body(const tinyxml2::XMLElement* e, int parent, const std::string& childclass_in) {
    MjBody b;
    const char* name = e->Attribute("name");
    if (!name || !*name) fail(e, "body without a name");
    if (model.body(name) >= 0) fail(e, std::string("body '") + name + "' defined twice");
    b.name = name;
    b.parent = parent;
    Attrs own;
    for (auto* at = e->FirstAttribute(); at; at = at->Next()) own[at->Name()] = at->Value();
    b.pos = vec3(e, own, "pos", Eigen::Vector3d::Zero());
    b.quat = orientation(e, own);
    std::string childclass = childclass_in;
    if (const char* cc = e->Attribute("childclass")) {
      if (!classes.count(cc)) fail(e, std::string("unknown childclass '") + cc + "'");
      childclass = cc;
    }
    int id = static_cast<int>(model.bodies.size());
    model.bodies.push_back(b);
    for (auto* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
      std::string kind = c->Name();
      if (kind == "joint") read_joint(c, id, childclass);
      else if (kind == "site") read_site(c, id, childclass);
      else if (kind == "freejoint") fail(c, "freejoint is not supported (the root pose is given separately)");
    }
    // Children after this body's own joints and sites, so parents always precede children.
    for (auto* c = e->FirstChildElement("body"); c; c = c->NextSiblingElement("body")) read_body(c, id, childclass);
  }

  void read_joint(const tinyxml2::XMLElement* e, int body, const std::string& childclass) {
    Attrs a = resolve(e, childclass);
    MjJoint j;
    j.name = a.count("name") ? a["name"] : "";
    if (j.name.empty()) fail(e, "joint without a name");
    if (model.joint(j.name) >= 0) fail(e, "joint '" + j.name + "' defined twice");
    j.cls = a["class"];
    j.body = body;
    j.type = a.count("type") ? a["type"] : "hinge";
    if (j.type != "hinge" && j.type != "slide") fail(e, "joint '" + j.name + "': type '" + j.type + "' is not supported");
    j.pos = vec3(e, a, "pos", Eigen::Vector3d::Zero());
    j.axis = vec3(e, a, "axis", Eigen::Vector3d::UnitZ());
    if (j.axis.norm() < 1e-12) fail(e, "joint '" + j.name + "': zero axis");
    j.axis.normalize();
    bool has_range = a.count("range") > 0;
    if (has_range) {
      auto r = numbers(e, "range", a["range"], 2);
      j.range[0] = j.type == "hinge" ? angle(r[0]) : r[0];
      j.range[1] = j.type == "hinge" ? angle(r[1]) : r[1];
      if (j.range[0] > j.range[1]) fail(e, "joint '" + j.name + "': range lower bound above upper bound");
    }
    std::string lim = a.count("limited") ? a["limited"] : "auto";
    if (lim != "true" && lim != "false" && lim != "auto") fail(e, "joint '" + j.name + "': limited='" + lim + "'");
    j.limited = lim == "true" || (lim == "auto" && has_range);
    model.bodies[body].joints.push_back(static_cast<int>(model.joints.size()));
    model.joints.push_back(j);
  }

  void read_site(const tinyxml2::XMLElement* e, int body, const std::string& childclass) {
    Attrs a = resolve(e, childclass);
    MjSite s;
    s.name = a.count("name") ? a["name"] : "";
    if (s.name.empty()) return;  // unnamed sites mark nothing we can refer to
    if (model.site(s.name) >= 0) fail(e, "site '" + s.name + "' defined twice");
    s.body = body;
    s.pos = vec3(e, a, "pos", Eigen::Vector3d::Zero());
    Attrs own;
    for (auto* at = e->FirstAttribute(); at; at = at->Next()) own[at->Name()] = at->Value();
    s.quat = orientation(e, own);
    model.bodies[body].sites.push_back(static_cast<int>(model.sites.size()));
    model.sites.push_back(s);
  }
};

template <class V>
int find_named(const V& v, std::string_view name) {
  for (size_t i = 0; i < v.size(); ++i)
    if (v[i].name == name) return static_cast<int>(i);
  return -1;
}

}  // namespace

int MjModel::body(std::string_view n) const { return find_named(bodies, n); }
int MjModel::joint(std::string_view n) const { return find_named(joints, n); }
int MjModel::site(std::string_view n) const { return find_named(sites, n); }

MjModel parse_mjcf(std::string_view xml, const std::string& source) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS)
    throw InputError(source + ":" + std::to_string(doc.ErrorLineNum()) + ": " + doc.ErrorStr());
  Parser p{source, {}, true, "xyz", {}};
  const tinyxml2::XMLElement* root = doc.RootElement();
  if (!root || std::string(root->Name()) != "mujoco") p.fail(root, "root element is not <mujoco>");
  p.model.name = root->Attribute("model") ? root->Attribute("model") : "";
  for (auto* c = root->FirstChildElement("compiler"); c; c = c->NextSiblingElement("compiler")) {
    if (const char* ang = c->Attribute("angle")) {
      std::string s = ang;
      if (s != "radian" && s != "degree") p.fail(c, "compiler angle='" + s + "'");
      p.degrees = s == "degree";
    }
    if (const char* seq = c->Attribute("eulerseq")) {
      std::string s = seq;
      if (s.size() != 3 || s.find_first_not_of("xyzXYZ") != std::string::npos) p.fail(c, "compiler eulerseq='" + s + "'");
      p.eulerseq = s;
    }
  }
  DefaultClass none;
  int ndefault = 0;
  for (auto* d = root->FirstChildElement("default"); d; d = d->NextSiblingElement("default")) {
    if (ndefault++) p.fail(d, "more than one top-level <default>");
    // The top-level <default> is MuJoCo's class "main"; its nested classes inherit from it.
    DefaultClass main_cls;
    for (auto* c = d->FirstChildElement(); c; c = c->NextSiblingElement()) {
      if (std::string(c->Name()) == "default") continue;
      Attrs& a = main_cls.by_element[c->Name()];
      for (auto* at = c->FirstAttribute(); at; at = at->Next()) a[at->Name()] = at->Value();
    }
    p.classes["main"] = main_cls;
    for (auto* c = d->FirstChildElement("default"); c; c = c->NextSiblingElement("default")) p.read_defaults(c, main_cls);
  }
  const tinyxml2::XMLElement* world = root->FirstChildElement("worldbody");
  if (!world) p.fail(root, "no <worldbody>");
  for (auto* b = world->FirstChildElement("body"); b; b = b->NextSiblingElement("body")) p.read_body(b, -1, "");
  if (p.model.bodies.empty()) p.fail(world, "<worldbody> has no bodies");
  return p.model;
}

}  // namespace ratbody::sim
