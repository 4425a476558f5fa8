// Semi-automatic annotation: predictions of a trained model matched to each unlabelled frame's beads
// (include/ratbody/capture/semi_auto.hpp).
#include "ratbody/capture/semi_auto.hpp"

#include <cmath>
#include <set>

#include "ratbody/capture/assignment.hpp"
#include "ratbody/error.hpp"

namespace ratbody::capture {
namespace {

using Key = std::tuple<std::string, std::string, int>;  // session, individual, frame

bool in_ranges(const std::vector<data::FrameRange>& ranges, const std::string& session, int frame) {
  for (const auto& r : ranges)
    if (r.session == session && frame >= r.first && frame <= r.last) return true;
  return false;
}

const std::vector<data::FrameRange>& semi_auto_ranges(const data::Dataset& data, const std::string& split) {
  auto it = data.splits.find(split);
  if (it == data.splits.end()) throw InputError("splits.json: no split named '" + split + "'");
  if (it->second.train_semi_auto.empty()) throw InputError("splits.json: split '" + split + "' has no train_semi_auto ranges");
  return it->second.train_semi_auto;
}

// Per frame in the ranges: the unlabelled rows, and the ids already labelled (an id appears once per frame).
struct RangeRows {
  std::map<Key, std::vector<size_t>> unlabelled;
  std::map<Key, std::set<std::string>> taken;
  long outside = 0;  // unlabelled rows outside the ranges
};

RangeRows range_rows(const data::Dataset& data, const std::vector<data::FrameRange>& ranges) {
  RangeRows r;
  for (size_t i = 0; i < data.markers.size(); ++i) {
    const auto& row = data.markers[i];
    const Key k{row.session, row.individual, row.frame};
    if (row.label != "unlabelled") r.taken[k].insert(row.marker);
    else if (in_ranges(ranges, row.session, row.frame)) r.unlabelled[k].push_back(i);
    else ++r.outside;
  }
  return r;
}

void check_options(const SemiAutoOptions& o) {
  if (!(o.gate_mm >= 0) || !std::isfinite(o.gate_mm)) throw InputError("semi-automatic annotation: the gate must be finite and >= 0");
  if (!(o.margin_mm >= 0) || !std::isfinite(o.margin_mm)) throw InputError("semi-automatic annotation: the margin must be finite and >= 0");
}

}  // namespace

MarkerPredictions predict_unlabelled(model::RatBodyFormer& m, const data::Dataset& data, const std::string& split, int chunk,
                                     SemiAutoReport* report) {
  const auto& ranges = semi_auto_ranges(data, split);
  const model::CanonicalModel& cm = m.canonical();
  if (data.keypoint_names != cm.keypoint_names) throw InputError("dataset.json: keypoints differ from the model's");
  const RangeRows rows = range_rows(data, ranges);
  // The rats with markers in the model, and their points.
  std::map<std::string, std::vector<int>> points;
  for (int j = 0; j < cm.N(); ++j) points[cm.point_names[j].substr(0, cm.point_names[j].find('/'))].push_back(j);
  auto known = [&](const std::string& rat) { return points.count(rat) && cm.rat_index(rat) >= 0; };

  std::vector<model::Frame> wanted;
  for (auto& f : model::dataset_frames(data))
    if (rows.unlabelled.count({f.session, f.individual, f.frame}) && known(f.individual)) wanted.push_back(std::move(f));
  const auto prepared = m.prepare(wanted);
  const auto world = m.predict_world(prepared, chunk);
  MarkerPredictions out;
  for (size_t k = 0; k < prepared.size(); ++k) {
    const auto& p = prepared[k];
    auto& pm = out[{p.session, p.individual, p.frame}];
    for (int j : points.at(p.individual)) pm[cm.point_names[j].substr(p.individual.size() + 1)] = world[k].row(j).transpose();
  }
  if (report) {
    report->frames_unknown_rat = report->frames_unpredicted = 0;
    for (const auto& [k, r] : rows.unlabelled) {
      if (!known(std::get<1>(k))) ++report->frames_unknown_rat;
      else if (!out.count(k)) ++report->frames_unpredicted;  // no keypoint rows, or too few for a heading
    }
  }
  return out;
}

data::Dataset label_from_predictions(const data::Dataset& data, const std::string& split, const MarkerPredictions& predictions,
                                    const SemiAutoOptions& o, SemiAutoReport* report) {
  check_options(o);
  const RangeRows rows = range_rows(data, semi_auto_ranges(data, split));
  SemiAutoReport rep;
  if (report) rep.frames_unknown_rat = report->frames_unknown_rat, rep.frames_unpredicted = report->frames_unpredicted;
  rep.left_elsewhere = rows.outside;
  data::Dataset out = data;
  double sum_mm = 0;
  for (const auto& [key, beads] : rows.unlabelled) {
    const auto pit = predictions.find(key);
    if (pit == predictions.end()) {
      rep.left_elsewhere += static_cast<long>(beads.size());
      continue;
    }
    const auto tk = rows.taken.find(key);
    std::vector<const std::pair<const std::string, Eigen::Vector3d>*> cols;  // markers not yet labelled here
    for (const auto& mp : pit->second)
      if (tk == rows.taken.end() || !tk->second.count(mp.first)) cols.push_back(&mp);
    Eigen::MatrixXd cost(static_cast<Eigen::Index>(beads.size()), static_cast<Eigen::Index>(cols.size()));
    for (size_t i = 0; i < beads.size(); ++i) {
      const auto& b = data.markers[beads[i]];
      const Eigen::Vector3d x(b.x, b.y, b.z);
      for (size_t c = 0; c < cols.size(); ++c) {
        const double d = (cols[c]->second - x).norm();
        if (std::isnan(d)) throw InputError("semi-automatic annotation: a prediction of " + std::get<1>(key) + " is not finite");
        cost(i, c) = d;
      }
    }
    const Assignment a = gated_assignment(cost, o.gate_mm);
    std::vector<double> margin;
    if (o.margin_mm > 0) margin = gated_margins(cost, o.gate_mm, a);
    ++rep.frames;
    rep.beads += static_cast<long>(beads.size());
    for (size_t i = 0; i < beads.size(); ++i) {
      const int c = a.col_of_row[i];
      if (c < 0) {
        ++rep.beyond_gate;
      } else if (o.margin_mm > 0 && margin[i] < o.margin_mm) {
        ++rep.ambiguous;
      } else {
        auto& row = out.markers[beads[i]];
        row.marker = cols[c]->first;
        row.label = "semi_auto";
        ++rep.labelled;
        sum_mm += cost(i, c);
      }
    }
  }
  rep.mean_match_mm = rep.labelled ? sum_mm / double(rep.labelled) : 0;
  if (report) *report = rep;
  return out;
}

data::Dataset annotate_semi_auto(model::RatBodyFormer& m, const data::Dataset& data, const std::string& split,
                                const SemiAutoOptions& o, SemiAutoReport* report) {
  check_options(o);
  SemiAutoReport rep;
  const MarkerPredictions p = predict_unlabelled(m, data, split, o.chunk, &rep);
  data::Dataset out = label_from_predictions(data, split, p, o, &rep);
  if (report) *report = rep;
  return out;
}

}  // namespace ratbody::capture
