// The options about a rat the model has not met (docs/model.md, "a new rat"): predict and eval share how its points
// are predicted; eval also fits it to its test frames' masks (the paper's test-time optimisation, "TTO", of C, T:
// each rat's scale and offset parameters). The paper's symbols are in the help, not in the names; the names the
// options had before this release are kept as aliases.
#pragma once
#include "cli/args.hpp"

namespace ratbody::cli {

inline void add_new_rat_option(Args& a) {
  a.boolean("new-rat-per-point", true,
            "a rat the model has not met has each point predicted with the scale and offset parameters (the paper's C, T) of "
            "the met rat that carries that point's bead, at the new rat's size (docs/model.md's \"guises\"); --no-new-rat-per-point: "
            "every point with the met rats' mean")
      .alias("new-rat-guises", "new-rat-per-point");
}

// eval: fitting a new rat's C, T to its test frames' masks.
inline void add_new_rat_fit_options(Args& a) {
  a.option("new-rat-fit-steps", "60",
           "steps fitting the scale and offset parameters (C, T) of a rat the model has not met to its test frames' masks (the "
           "paper's test-time optimisation; 0: none)")
      .alias("tto-steps", "new-rat-fit-steps")
      .option("new-rat-fit-prior", "0",
              "weight (px per mm²) of the parameters' squared drift from where the fit starts (the met rats' C, T at the new rat's "
              "size)")
      .alias("tto-prior", "new-rat-fit-prior")
      .option("new-rat-fit-contour", "0.1",
              "weight (px per px²) of the contour term L_c, which pulls the points seen edge-on onto the masks' boundaries (0: none; "
              "with --new-rat-fit-keypoint-params only)")
      .alias("tto-contour", "new-rat-fit-contour")
      .boolean("new-rat-fit-keypoint-params", true,
               "the fit also moves the keypoint-side parameters (C_P, T_P) through the network's inputs; "
               "--no-new-rat-fit-keypoint-params: the body-side ones (C_B, T_B) only")
      .alias("tto-keypoint-params", "new-rat-fit-keypoint-params");
}

struct NewRatFit {
  long steps = 60;
  double prior = 0, contour = 0.1;
  bool keypoint_params = true;
};

inline NewRatFit new_rat_fit(const Args& a) {
  NewRatFit f;
  f.steps = a.integer_in("new-rat-fit-steps", 0, 100000);
  f.prior = a.number_in("new-rat-fit-prior", 0, 1e6, Ends::open_high);
  f.contour = a.number_in("new-rat-fit-contour", 0, 1e6, Ends::open_high);
  f.keypoint_params = a.on("new-rat-fit-keypoint-params");
  return f;
}

}  // namespace ratbody::cli
