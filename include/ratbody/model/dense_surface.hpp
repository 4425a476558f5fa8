// A whole body surface per frame on the canonical connectivity: S̃ (scaled to the rat) deformed by ARAP so its
// point places b̃_j land on the predicted points and its keypoint places p̃_i on the frame's observed keypoints
// (soft constraints, equal weights). What `ratbody predict
// --meshes` writes: a mesh a lab can load anywhere, with S̃'s faces.
//
// Two things the network's points do not hold can bound the surface further (DenseSurfaceOptions):
// - the floor: a rat's body does not go through it. Vertices found below it are pulled onto it (soft constraints,
//   an active set grown over a few rounds, each a fresh ARAP solve warm-started from the last);
// - landmarks the user's file has beyond the model's ten keypoints (the tail's middle and end: surface_landmarks.hpp)
//   pull their places on S̃ like the keypoints do. Without them the tail keeps the reference pose's shape, wherever
//   the file's tail lies.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "ratbody/model/ratbodyformer.hpp"

namespace ratbody::model {

// Where the floor is (+z up, world mm).
struct FloorBound {
  enum class Source {
    none,        // no bound
    lowest_paw,  // the lowest observed paw keypoint of the frame (a frame without one is not bounded)
    stated,      // z_mm
  };
  Source source = Source::none;
  double z_mm = 0;        // stated: the floor's height
  double margin_mm = 2;   // a vertex may lie this far below the floor (a paw keypoint sits inside the paw)
};

// Places on S̃ with a target per frame (world mm), e.g. the tail's landmarks from the user's skeleton.
struct SurfaceTargets {
  std::vector<std::string> names;           // L
  std::vector<geom::SurfacePoint> places;   // L, on S̃
  std::vector<Eigen::MatrixXd> world;       // per frame (in the order of the frames given), L×3; a NaN row: not observed
};

struct DenseSurfaceOptions {
  int iterations = 10;
  double weight = 10.0;         // of each point's and keypoint's soft constraint
  FloorBound floor;
  double floor_weight = 100.0;  // of each vertex held on the floor (a bound, so it outweighs the points)
  int floor_rounds = 3;         // active-set rounds (each one ARAP factorisation of the frame's constraints)
  const SurfaceTargets* targets = nullptr;  // landmarks; null: none
  double target_weight = 10.0;
};

struct DenseSurface {
  Eigen::MatrixXd vertices;     // n×3, world mm
  double floor_mm = 0;          // the floor used (world z), NaN when the frame had none
  int below_floor = 0;          // vertices more than margin below the floor before the bound (0 without a floor)
  int held_on_floor = 0;        // vertices the bound held on the floor in the end
};

// frames and their predictions x in world mm (as RatBodyFormer::predict_world gives).
std::vector<DenseSurface> dense_surfaces(const CanonicalModel& cm, const std::vector<PreparedFrame>& frames,
                                         const std::vector<Eigen::MatrixXd>& world_points,
                                         const DenseSurfaceOptions& options);

// The surface without floor or landmarks: the deformed vertices of S̃ per frame, world mm.
std::vector<Eigen::MatrixXd> dense_surfaces(const CanonicalModel& cm, const std::vector<PreparedFrame>& frames,
                                            const std::vector<Eigen::MatrixXd>& world_points, int iterations = 10,
                                            double weight = 10.0);

}  // namespace ratbody::model
