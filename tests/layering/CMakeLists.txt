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
