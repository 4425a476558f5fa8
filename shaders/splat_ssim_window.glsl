// The 11-tap Gaussian window of SSIM (σ = 1.5, normalised), as kernels_ref/splat_ssim.hpp's ssim_window.
float ssim_w(int k) {  // k in [-5, 5]
  const float w[11] = float[11](0.0010283800, 0.0075987582, 0.0360007721, 0.1093606895, 0.2130055377, 0.2660117250,
                                0.2130055377, 0.1093606895, 0.0360007721, 0.0075987582, 0.0010283800);
  return w[k + 5];
}
