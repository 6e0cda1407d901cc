/* Compiled as C99: the generated header's function and the C API (magcal_corrector.h, filled
 * from the header's constants) must reproduce magcal::Corrector's outputs bit for bit. */
#include <stdio.h>
#include <stdlib.h>

#include "magcal/c/magcal_corrector.h"
#include "magcal_cal_test.h"

int main(int argc, char** argv) {
  FILE* f;
  long n, i;
  int k, c, mismatches = 0;
  magcal_corrector_params p;
  if (argc != 2) {
    fprintf(stderr, "usage: check_c_header reference.txt\n");
    return 2;
  }
  f = fopen(argv[1], "r");
  if (!f || fscanf(f, "%ld %d", &n, &k) != 2) {
    fprintf(stderr, "cannot read %s\n", argv[1]);
    return 1;
  }
  if (k != MAGCAL_CAL_TEST_NUM_CHANNELS || k > MAGCAL_C_MAX_CHANNELS || n <= 0) {
    fprintf(stderr, "channel count %d does not match the header's %d\n", k,
            MAGCAL_CAL_TEST_NUM_CHANNELS);
    return 1;
  }
  p.num_channels = k;
  for (c = 0; c < 9; ++c) p.a[c] = magcal_cal_test_a[c];
  for (c = 0; c < 3; ++c) p.bias_nT[c] = magcal_cal_test_bias_nT[c];
  for (c = 0; c < 3 * k; ++c) p.s_nT_per_unit[c] = magcal_cal_test_s_nT_per_unit[c];
  for (i = 0; i < n; ++i) {
    double raw[3], u[MAGCAL_C_MAX_CHANNELS], expected[3], got_header[3], got_api[3];
    if (fscanf(f, "%lf %lf %lf", &raw[0], &raw[1], &raw[2]) != 3) return 1;
    for (c = 0; c < k; ++c) {
      if (fscanf(f, "%lf", &u[c]) != 1) return 1;
    }
    if (fscanf(f, "%lf %lf %lf", &expected[0], &expected[1], &expected[2]) != 3) return 1;
    magcal_cal_test_correct(raw, u, got_header);
    magcal_correct(&p, raw, u, got_api);
    for (c = 0; c < 3; ++c) {
      if (got_header[c] != expected[c] || got_api[c] != expected[c]) {
        if (mismatches < 5) {
          fprintf(stderr, "sample %ld axis %d: Corrector %.17g header %.17g C API %.17g\n", i, c,
                  expected[c], got_header[c], got_api[c]);
        }
        ++mismatches;
      }
    }
  }
  fclose(f);
  printf("%ld samples: %d mismatches between Corrector, generated header and C API\n", n,
         mismatches);
  return mismatches == 0 ? 0 : 1;
}
