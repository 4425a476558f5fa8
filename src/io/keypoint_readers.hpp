// The per-format keypoint readers (internal). Each returns the file's own points in the file's units, with
// NaN / low-score points already marked missing; read_source_points checks and converts the units.
#pragma once
#include <string>

#include "ratbody/io/keypoints.hpp"

namespace ratbody::io::detail {

KeypointTrack read_anipose_csv(const std::string& path, const KeypointReadOptions& o);
KeypointTrack read_dlc_csv(const std::string& path, const KeypointReadOptions& o);
KeypointTrack read_dlc_h5(const std::string& path, const KeypointMap* map, const KeypointReadOptions& o);
KeypointTrack read_dannce_mat(const std::string& path, const KeypointMap* map, const KeypointReadOptions& o);
KeypointTrack read_sleap_h5(const std::string& path, const KeypointMap* map, const KeypointReadOptions& o);
KeypointTrack read_ratbody_dataset(const std::string& path, const KeypointReadOptions& o);

// Names for a file that stores none: the map's source_keypoints, which must count `k` points.
std::vector<std::string> names_from_map(const std::string& path, const KeypointMap* map, size_t k,
                                        const std::string& what);

}  // namespace ratbody::io::detail
