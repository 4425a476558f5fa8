// --data and --split of the commands that work on a split of a dataset (train, eval, annotate), and the split's
// lookup, whose error names the file, the split asked for and the splits it has.
#pragma once
#include <string>

#include "cli/args.hpp"
#include "ratbody/data/dataset.hpp"

namespace ratbody::cli {

inline void add_dataset_options(Args& a, const std::string& split_help) {
  a.required_option("data", "dataset directory (docs/dataset-format.md)").required_option("split", split_help);
}

inline const data::Split& split_named(const data::Dataset& d, const Args& a) {
  const std::string& name = a.str("split");
  const auto it = d.splits.find(name);
  if (it != d.splits.end()) return it->second;
  std::string known;
  for (const auto& [n, s] : d.splits) known += (known.empty() ? "" : ", ") + n;
  throw BadInput(a.str("data") + "/splits.json: no split named '" + name + "' (it has: " + (known.empty() ? "none" : known) + ")");
}

}  // namespace ratbody::cli
