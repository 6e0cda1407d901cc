# The SGP4 verification set of Vallado et al. (2006) as Debian's python3-sgp4 ships it; never
# copied into the project. Override with -DMAGCAL_SGP4_VERIFICATION_DIR=... if it lives elsewhere.
set(MAGCAL_SGP4_VERIFICATION_DIR "/usr/lib/python3/dist-packages/sgp4" CACHE PATH
    "Directory holding SGP4-VER.TLE and tcppver.out (python3-sgp4)")
magcal_add_test(test_orbit
  SOURCES test_tle.cpp test_sgp4_verification.cpp test_frames.cpp test_track.cpp
  LIBS magcal_orbit)
target_compile_definitions(test_orbit PRIVATE
  MAGCAL_SGP4_VERIFICATION_DIR="${MAGCAL_SGP4_VERIFICATION_DIR}")
if(TARGET magcal_cli)
  magcal_add_test(test_orbit_cli SOURCES test_orbit_cli.cpp)
  add_dependencies(test_orbit_cli magcal_cli)
endif()
