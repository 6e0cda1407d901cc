#pragma once
// The block accumulation of the normal equations (normal_equations.cpp) as AVX2 + FMA code that
// the portable build selects at run time on CPUs that have it. Internal to magcal_estimation.
//
// Why a separate kernel on plain arrays (and not the Eigen kernel compiled a second time with
// -mavx2 -mfma): Eigen's templates are inline, so two translation units compiled with different
// -m flags emit the same mangled weak symbols (gebp kernels, packing, products) with different
// code, and the linker keeps one of them: the default path could then run AVX2 code on a CPU
// without it, or the "AVX2" path the SSE2 code; the maximum alignment Eigen assumes for fixed-size
// members changes with -mavx too (a layout mismatch across the two units). This kernel contains
// no Eigen and no other template code of its own: its functions carry
// __attribute__((target("avx2,fma"))) and internal linkage, everything they call is either
// inlined into them or compiled for the baseline, so no AVX2 instruction can leak into a symbol
// that the rest of the program shares. Only plain pointers and scalars cross this interface.

#include <cstddef>

namespace magcal::estimation_detail {

/// One range of samples to accumulate, as strided plain arrays (the caller's DatasetView, model
/// and Problem taken apart). Sample j of the range is element j·*_sample_stride.
struct RawAccumulation {
  std::ptrdiff_t n = 0;                   ///< samples in the range
  const double* raw_nT = nullptr;         ///< raw readings (nT), sensor frame
  std::ptrdiff_t raw_axis_stride = 0;     ///< between the x, y, z of one sample
  std::ptrdiff_t raw_sample_stride = 0;   ///< between samples
  int num_channels = 0;                   ///< K
  const double* aux = nullptr;            ///< channels u (own units); unused when K = 0
  std::ptrdiff_t aux_channel_stride = 0;  ///< between the channels of one sample
  std::ptrdiff_t aux_sample_stride = 0;   ///< between samples
  const double* ref_nT = nullptr;         ///< reference |B| per sample (nT); null: constant
  std::ptrdiff_t ref_stride = 0;          ///< between samples
  double reference_nT = 0.0;              ///< the constant reference when ref_nT is null (nT)
  double correction[9] = {};              ///< A = SensorModel::Correction(), column-major
  double bias_nT[3] = {};                 ///< b (nT)
  const double* s_nT_per_unit = nullptr;  ///< S, 3×K column-major (nT per channel unit)
  double b = 1.0, c = 1.0;                ///< the y and z scale factors (dimensionless)
  double sin_rho = 0.0, cos_rho = 1.0;    ///< of the non-orthogonality angles (rad)
  double sin_phi = 0.0, cos_phi = 1.0;
  double sin_lambda = 0.0, cos_lambda = 1.0;
  const int* free = nullptr;                  ///< p free parameter indices (Problem::free)
  int num_free = 0;                           ///< p
  std::ptrdiff_t selection_block_length = 0;  ///< SampleSelection of the range's sample 0
  std::ptrdiff_t selection_offset = 0;        ///< global index of the range's sample 0
  int selection_parity = 0;
  bool squared_loss = true;  ///< else `evaluate_loss` gives ρ and ρ'
  /// The robust loss (EvaluateLoss bound to the problem's loss and scale): ρ(r²), ρ'(r²).
  void (*evaluate_loss)(const void* context, double r2, double* rho, double* drho) = nullptr;
  const void* loss_context = nullptr;
  bool with_jacobian = true;  ///< false: only the cost and the counts
};

/// What the kernel adds up (the fields of NormalEquations, on plain arrays).
struct RawNormalEquations {
  double* jtj = nullptr;  ///< p×p column-major, zero on entry; the lower triangle is filled
  double* jtr = nullptr;  ///< p, zero on entry
  double cost = 0.0;      ///< ½Σρ(r²) (nT²)
  double sum_weight = 0.0;
  double sum_weighted_r2 = 0.0;
  std::ptrdiff_t count = 0;
  bool finite = true;
};

/// True when this CPU (and its operating system) runs AVX2 and FMA code, and this build has the
/// kernel (x86-64 with GCC or Clang).
bool Avx2KernelSupported();

/// The normal equations of the magnitude residual over `in` (no model terms: free indices are
/// model parameters or the unknown reference 9 + 3K). Requires Avx2KernelSupported().
/// Throws std::logic_error otherwise or on a free index it does not know.
void AccumulateAvx2(const RawAccumulation& in, RawNormalEquations* out);

}  // namespace magcal::estimation_detail
