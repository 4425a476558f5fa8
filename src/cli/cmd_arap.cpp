// `ratbody arap`: one ARAP deformation of a mesh to a constraints file (format: docs/geometry.md).
#include <cstdio>

#include "cli/args.hpp"
#include "cli/command.hpp"
#include "ratbody/geom/arap_file.hpp"

namespace ratbody::cli {
namespace {

int run_arap(const std::vector<std::string>& argv) {
  Args args("arap", "Deform a mesh as-rigidly-as-possible to hard and soft point constraints (docs/geometry.md).");
  args.required_option("mesh", "input mesh, .obj or .ply (mm)")
      .required_option("constraints", "constraints file (hard/soft points on faces or vertices, see docs/geometry.md)")
      .required_option("out", "output file: the deformed mesh, .obj or .ply (same faces as --mesh)")
      .option("iterations", "10", "local/global ARAP iterations")
      .option("init", "", "optional start pose: a mesh with the same vertices as --mesh (warm start)");
  if (!args.parse(argv)) return kExitOk;
  const long iterations = args.integer_in("iterations", 1, 100000);
  const geom::ArapFileSummary s = geom::arap_deform_file(args.str("mesh"), args.str("constraints"),
                                                         args.str("out"), static_cast<int>(iterations), args.str("init"));
  std::printf("arap: %d vertices, %d faces, %d hard + %d soft constraints, %d iterations\n", s.vertices, s.faces, s.hard,
              s.soft, s.iterations);
  std::printf("arap: factor %.1f ms, solve %.1f ms; energy %.6g; max hard residual %.3g mm (bbox diagonal %.4g mm)\n",
              s.factor_ms, s.solve_ms, s.energy, s.max_hard_residual, s.bbox_diagonal);
  std::printf("arap: wrote %s\n", args.str("out").c_str());
  return kExitOk;
}

const CommandRegistration registration("arap", {"deform a mesh as-rigidly-as-possible to point constraints", run_arap});

}  // namespace
}  // namespace ratbody::cli
