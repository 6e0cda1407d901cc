# The real tree keeps to the module graph CMake declares...
add_test(NAME layering
         COMMAND ${CMAKE_COMMAND} -DLAYERS=${PROJECT_BINARY_DIR}/magcal_layers.txt
                 -DROOT=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/tools/check_layers.cmake)
# ...and the check does catch a violation (core including an io header).
add_test(NAME layering_detects_violation
         COMMAND ${CMAKE_COMMAND} -DLAYERS=${CMAKE_CURRENT_SOURCE_DIR}/violation/layers.txt
                 -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/violation
                 -P ${PROJECT_SOURCE_DIR}/tools/check_layers.cmake)
set_tests_properties(layering_detects_violation PROPERTIES
                     PASS_REGULAR_EXPRESSION "module 'core' includes magcal/io/")
# The front ends call no fit entry point of the estimator (they run the calibrate job)...
add_test(NAME front_ends_run_jobs
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}
                 -P ${PROJECT_SOURCE_DIR}/tools/check_front_ends.cmake)
# ...and the check does catch one.
add_test(NAME front_ends_check_detects_a_fit
         COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/front_end_violation
                 -P ${PROJECT_SOURCE_DIR}/tools/check_front_ends.cmake)
set_tests_properties(front_ends_check_detects_a_fit PROPERTIES
                     PASS_REGULAR_EXPRESSION "apps/cmd_bad.cpp:2: a front end calls the estimator's Calibrate")
