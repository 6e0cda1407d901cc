/*
 * magcal C API for flight software: apply a magnetometer calibration to one sample.
 *
 * C99, header only, no allocation, no global state, no library to link. The model is the one of
 * magcal's SensorModel (Foster & Elkaim 2008 with the time-varying bias of Springmann & Cutler
 * 2012):
 *
 *     field_nT = A * (raw_nT - bias_nT - S * u)
 *
 * with A the 3x3 correction matrix (the inverse of the scale/skew matrix T; lower-triangular when
 * it comes from magcal), bias_nT the hard-iron bias (nT, sensor frame) and S the 3xK matrix of
 * the telemetry channels u (nT per channel unit, each channel in its own unit: A, V, degC, ...).
 *
 * The arithmetic is written out in a fixed order so that a C compiler, a C++ compiler and the
 * header magcal export generates produce the same bits. That holds when floating-point
 * contraction into fused multiply-adds is off (-ffp-contract=off with GCC/Clang); with FMA
 * contraction the results may differ in the last unit in the last place.
 */
#ifndef MAGCAL_C_MAGCAL_CORRECTOR_H_
#define MAGCAL_C_MAGCAL_CORRECTOR_H_

#ifdef __cplusplus
extern "C" {
#endif

/** Largest number of telemetry channels the fixed-size parameter struct holds. */
#define MAGCAL_C_MAX_CHANNELS 16

/** The parameters of a calibration, as plain data. */
typedef struct magcal_corrector_params {
  /** Number K of telemetry channels, 0 <= K <= MAGCAL_C_MAX_CHANNELS. */
  int num_channels;
  /** Correction matrix A = T^-1 (dimensionless), row-major: a[3*row + col]. */
  double a[9];
  /** Constant (hard-iron) bias in the sensor frame (nT). */
  double bias_nT[3];
  /** S, channel by channel: s_nT_per_unit[3*k + axis] is axis `axis` of channel k (nT/unit). */
  double s_nT_per_unit[3 * MAGCAL_C_MAX_CHANNELS];
} magcal_corrector_params;

/**
 * Corrects one sample.
 *   p       the calibration (not modified).
 *   raw_nT  the raw reading, sensor frame (nT), 3 values.
 *   u       the K channel values in the order of the calibration's channels (may be NULL if K = 0).
 *   out_nT  the calibrated field, sensor frame (nT), 3 values. May alias raw_nT.
 */
static inline void magcal_correct(const magcal_corrector_params* p, const double raw_nT[3],
                                  const double* u, double out_nT[3]) {
  double d0 = raw_nT[0] - p->bias_nT[0];
  double d1 = raw_nT[1] - p->bias_nT[1];
  double d2 = raw_nT[2] - p->bias_nT[2];
  int k;
  for (k = 0; k < p->num_channels; ++k) {
    const double* s = p->s_nT_per_unit + 3 * k;
    d0 = d0 - s[0] * u[k];
    d1 = d1 - s[1] * u[k];
    d2 = d2 - s[2] * u[k];
  }
  {
    const double* a = p->a;
    const double o0 = a[0] * d0 + a[1] * d1 + a[2] * d2;
    const double o1 = a[3] * d0 + a[4] * d1 + a[5] * d2;
    const double o2 = a[6] * d0 + a[7] * d1 + a[8] * d2;
    out_nT[0] = o0;
    out_nT[1] = o1;
    out_nT[2] = o2;
  }
}

#ifdef __cplusplus
}
#endif

#endif /* MAGCAL_C_MAGCAL_CORRECTOR_H_ */
