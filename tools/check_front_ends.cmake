# The front ends translate only: no file under apps/ or python/src calls a fit entry point of the
# estimator (Calibrate, CompareModelLevels, the vector, binned and partial-sum fits); they run the
# application layer's jobs (include/magcal/workflow/calibrate/calibrate_job.h). Run as
#   cmake -DROOT=<source dir> -P tools/check_front_ends.cmake
# It fails naming each file and line that does.
set(entry_points "Calibrate|CompareModelLevels|CalibrateVector|CompareVectorLevels|CalibrateBinned|CalibrateFromSums|CompareModelLevelsFromSums")
file(GLOB_RECURSE files "${ROOT}/apps/*.cpp" "${ROOT}/apps/*.h" "${ROOT}/python/src/*.cpp"
     "${ROOT}/python/src/*.h")
set(found 0)
foreach(f IN LISTS files)
  file(STRINGS "${f}" lines)
  set(n 0)
  foreach(line IN LISTS lines)
    math(EXPR n "${n} + 1")
    string(REGEX REPLACE "//.*$" "" code "${line}")  # comments may name them
    if(code MATCHES "(^|[^A-Za-z0-9_])(${entry_points})[ \t]*\\(")
      file(RELATIVE_PATH rel "${ROOT}" "${f}")
      message(SEND_ERROR "${rel}:${n}: a front end calls the estimator's ${CMAKE_MATCH_2}(): run the "
                         "calibrate job instead (workflow/calibrate/calibrate_job.h)")
      math(EXPR found "${found} + 1")
    endif()
  endforeach()
endforeach()
if(found EQUAL 0)
  message(STATUS "front ends: no fit entry point called (${ROOT})")
endif()
