// A program that links the installed ratbody: multiply two matrices on the CPU reference and on Vulkan.
#include <ratbody/backend.hpp>
#include <ratbody/check.hpp>

#include <cstdio>

int main() {
  auto a = ratbody::random_vector(8 * 4, 1), b = ratbody::random_vector(4 * 5, 2);
  std::vector<float> c[2];
  int i = 0;
  for (const char* name : {"ref", "vk"}) {
    auto be = ratbody::make_backend(name);
    ratbody::Tensor ta = be->tensor(a), tb = be->tensor(b), tc = be->tensor(8 * 5);
    be->gemm({.M = 8, .N = 5, .K = 4}, ta, tb, tc);
    c[i++] = be->read(tc);
  }
  double err = ratbody::normalised_error(c[1], c[0]);
  std::printf("installed ratbody: gemm vk vs ref normalised error %.3e\n", err);
  return err < 1e-10 ? 0 : 1;
}
