// One kernel, one name (issue 21 item 4): every shader the build embeds has a self-check case labelled with its
// name, a CPU reference in kernels_ref/ that names it, and a benchmark row in bench/ that names it. The test walks
// the embedded shader table and prints what is missing.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <span>
#include <sstream>
#include <string>

#include "ratbody/check.hpp"

// The generated table of embedded SPIR-V (cmake/shader_table.cpp.in), declared as src/gpu/pipeline.cpp declares it:
// the list of kernels the library carries, not a list restated here.
namespace ratbody::gpu::embedded {
const std::map<std::string, std::span<const std::uint32_t>>& shader_table();
}

namespace {
namespace fs = std::filesystem;

std::string read_text(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// The files of a source folder with this extension, read.
std::map<std::string, std::string> sources(const std::string& folder, const std::string& ext) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::directory_iterator(fs::path(RATBODY_SOURCE_DIR) / folder))
    if (e.path().extension() == ext) out[e.path().filename().string()] = read_text(e.path());
  return out;
}

// Whether `name` occurs in `text` as a name: not inside a longer word, though it may be a '_'-separated part of one
// (BM_gemm_vk names gemm).
bool names(const std::string& text, const std::string& name) {
  return std::regex_search(text, std::regex("(^|[^A-Za-z0-9])(BM_)?" + name + "($|[^A-Za-z0-9_]|_(vk|ref)\\b)"));
}

// The benchmark registrations of a bench file (the lines that make rows).
std::string registrations(const std::string& text) {
  std::string out, line;
  std::istringstream in(text);
  while (std::getline(in, line))
    if (line.find("BENCHMARK") != std::string::npos) out += line + "\n";
  return out;
}

// Shaders that are one pass of an operation without a row of their own: timed inside the row of that operation
// (named here and checked to exist).
const std::map<std::string, std::string> kTimedInside = {
    {"position_consistency_gather", "position_consistency"},  // L_p's second pass (the gradient sums)
    {"silhouette_loss_reduce", "silhouette_loss"},            // L_s's per-frame pass
    {"splat_ssim_blur", "splat_ssim"},                        // SSIM's separable window, both passes
    {"splat_ssim_grad", "splat_ssim"},                        // SSIM's gradient pass
    {"splat_sort_count", "splat_sort"},                       // the radix sort's digit counts (per 4-bit digit)
    {"splat_sort_scatter", "splat_sort"},                     // the radix sort's stable scatter (per 4-bit digit)
};

}  // namespace

TEST(kernel_names, every_embedded_shader_has_a_selfcheck_case_a_reference_and_a_benchmark_row) {
  const auto& table = ratbody::gpu::embedded::shader_table();
  ASSERT_GE(table.size(), 33u) << "the embedded shader table is smaller than the shaders/ of this session";
  std::set<std::string> labels;
  for (const auto& c : ratbody::standard_cases(1)) labels.insert(c.kernel);
  const auto refs = sources("kernels_ref", ".hpp");
  std::string rows;
  for (const auto& [file, text] : sources("bench", ".cpp")) rows += registrations(text);
  ASSERT_FALSE(rows.empty()) << "no benchmark registrations found under bench/";

  std::string missing;
  for (const auto& [shader, spirv] : table) {
    EXPECT_FALSE(spirv.empty()) << shader;
    if (!labels.count(shader)) missing += "  " + shader + ": no self-check case labelled '" + shader + "'\n";
    bool referenced = false;
    for (const auto& [file, text] : refs) referenced |= names(text, shader);
    if (!referenced) missing += "  " + shader + ": no header in kernels_ref/ names it\n";
    const auto inside = kTimedInside.find(shader);
    const std::string row = inside != kTimedInside.end() ? inside->second : shader;
    if (!names(rows, row))
      missing += "  " + shader + ": no benchmark row in bench/ names '" + row + "'" +
                 (row != shader ? " (the operation it is a pass of)" : "") + "\n";
  }
  // Every self-check label is a shader's name (a case labelled otherwise is a second name for a kernel).
  for (const auto& label : labels)
    if (!table.count(label)) missing += "  self-check label '" + label + "' is no embedded shader's name\n";
  for (const auto& [shader, row] : kTimedInside)
    if (!table.count(shader)) missing += "  timed-inside entry '" + shader + "' is no embedded shader (take it off)\n";
  std::printf("%zu embedded shaders, %zu self-check labels\n", table.size(), labels.size());
  EXPECT_TRUE(missing.empty()) << "one kernel, one name:\n" << missing;
}

TEST(kernel_names, the_name_match_is_not_fooled_by_longer_names) {
  EXPECT_TRUE(names("BENCHMARK(BM_gemm_vk)", "gemm"));
  EXPECT_TRUE(names("BENCHMARK_CAPTURE(splat_stage, splat_expand_vk, \"vk\")", "splat_expand"));
  EXPECT_TRUE(names("BENCHMARK_CAPTURE(arap_subst, vk, \"vk\")", "arap_subst"));
  EXPECT_FALSE(names("BENCHMARK_CAPTURE(layernorm_fwd_bwd, vk, \"vk\")", "layernorm_bwd"));
  EXPECT_FALSE(names("BENCHMARK_CAPTURE(reduce_backend, rows_vk, \"vk\")", "reduce_rows"));
  EXPECT_FALSE(names("BENCHMARK_CAPTURE(splat_project_backward, vk, \"vk\")", "splat_project"));
  EXPECT_FALSE(names("BENCHMARK(xgemm)", "gemm"));
}
