#include "ratbody/geom/arap_file.hpp"

#include <algorithm>
#include <chrono>

#include "ratbody/error.hpp"
#include "ratbody/geom/arap.hpp"
#include "ratbody/geom/arap_constraints_io.hpp"
#include "ratbody/geom/mesh_io.hpp"

namespace ratbody::geom {

ArapFileSummary arap_deform_file(const std::string& mesh_path, const std::string& constraints_path,
                                 const std::string& out_path, int iterations, const std::string& init_path) {
  if (iterations < 1) throw InputError("--iterations must be >= 1");
  const Mesh mesh = read_mesh(mesh_path);
  validate_mesh(mesh, mesh_path);
  if (mesh.num_faces() == 0) throw InputError(mesh_path + ": no faces");
  const ArapConstraintFile cf = read_arap_constraints(constraints_path, mesh);
  Eigen::MatrixXd init;
  if (!init_path.empty()) {
    const Mesh start = read_mesh(init_path);
    if (start.num_vertices() != mesh.num_vertices())
      throw InputError(init_path + ": " + std::to_string(start.num_vertices()) + " vertices, the mesh has " +
                       std::to_string(mesh.num_vertices()));
    init = start.V;
  }
  ArapFileSummary s;
  const auto t0 = std::chrono::steady_clock::now();
  const Arap arap(mesh, cf.constraints);
  const auto t1 = std::chrono::steady_clock::now();
  const Eigen::MatrixXd U = arap.solve(cf.targets, iterations, init);
  const auto t2 = std::chrono::steady_clock::now();
  write_mesh(out_path, Mesh{U, mesh.F});
  s.vertices = mesh.num_vertices();
  s.faces = mesh.num_faces();
  s.hard = static_cast<int>(cf.constraints.hard.size());
  s.soft = static_cast<int>(cf.constraints.soft.size());
  s.iterations = iterations;
  s.bbox_diagonal = bounding_box_diagonal(mesh.V);
  for (int i = 0; i < s.hard; ++i)
    s.max_hard_residual = std::max(
        s.max_hard_residual, (surface_point_position(U, mesh.F, cf.constraints.hard[i]) - cf.targets.hard_targets.row(i).transpose()).norm());
  s.energy = arap.energy(U, cf.targets);
  s.factor_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  s.solve_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
  return s;
}

}  // namespace ratbody::geom
