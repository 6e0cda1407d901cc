# The Python package `magcal`: the pybind11 extension magcal._magcal plus pure-Python modules,
# assembled in ${CMAKE_CURRENT_BINARY_DIR}/magcal (importable with PYTHONPATH=build/python) and
# installed to MAGCAL_PYTHON_INSTALL_DIR by `cmake --install`.
set(MAGCAL_PY_PACKAGE_DIR ${CMAKE_CURRENT_BINARY_DIR}/magcal)

pybind11_add_module(magcal_python MODULE NO_EXTRAS
  src/module.cpp
  src/bind_core.cpp
  src/bind_estimation.cpp
  src/bind_partial_sums.cpp
  src/bind_field.cpp
  src/bind_orbit.cpp
  src/bind_realtime.cpp
  src/bind_sim.cpp
  src/bind_files.cpp
  src/bind_terms.cpp
  src/bind_jobs.cpp
  src/array_view.cpp)
target_include_directories(magcal_python PRIVATE ${PROJECT_BINARY_DIR}/include)
# The application layer and the real-time corrector: not the report module (Cairo, fontconfig,
# freetype), which the Python module does not use.
target_link_libraries(magcal_python PRIVATE magcal::workflow magcal::realtime magcal_warnings)
set_target_properties(magcal_python PROPERTIES
  OUTPUT_NAME _magcal
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${MAGCAL_PY_PACKAGE_DIR})

# Pure-Python files, copied next to the extension at build time.
set(MAGCAL_PY_FILES __init__.py dask.py _arrays.py _magcal.pyi py.typed)
set(_copied "")
foreach(f IN LISTS MAGCAL_PY_FILES)
  add_custom_command(OUTPUT ${MAGCAL_PY_PACKAGE_DIR}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/magcal/${f}
            ${MAGCAL_PY_PACKAGE_DIR}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/magcal/${f})
  list(APPEND _copied ${MAGCAL_PY_PACKAGE_DIR}/${f})
endforeach()
add_custom_target(magcal_python_files ALL DEPENDS ${_copied})
add_dependencies(magcal_python magcal_python_files)

# Install directory, relative to the prefix (so `cmake --install --prefix` relocates it): the
# interpreter's own site-packages when it lies under the configured prefix (a virtual
# environment, or /usr/local on Debian: lib/python3.X/dist-packages), else
# lib/pythonX.Y/site-packages.
if(NOT MAGCAL_PYTHON_INSTALL_DIR)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c
                          "import sysconfig; print(sysconfig.get_path('platlib'))"
                  OUTPUT_VARIABLE _platlib OUTPUT_STRIP_TRAILING_WHITESPACE)
  cmake_path(IS_PREFIX CMAKE_INSTALL_PREFIX "${_platlib}" NORMALIZE _under_prefix)
  if(_under_prefix)
    cmake_path(RELATIVE_PATH _platlib BASE_DIRECTORY "${CMAKE_INSTALL_PREFIX}"
               OUTPUT_VARIABLE _default_dir)
  else()
    set(_default_dir
        "${CMAKE_INSTALL_LIBDIR}/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages")
  endif()
  set(MAGCAL_PYTHON_INSTALL_DIR "${_default_dir}" CACHE STRING
      "Where `cmake --install` puts the magcal Python package (relative to the prefix, or absolute)")
endif()
install(TARGETS magcal_python LIBRARY DESTINATION ${MAGCAL_PYTHON_INSTALL_DIR}/magcal)
foreach(f IN LISTS MAGCAL_PY_FILES)
  install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/magcal/${f}
          DESTINATION ${MAGCAL_PYTHON_INSTALL_DIR}/magcal)
endforeach()

if(MAGCAL_BUILD_TESTS)
  set(_cli "")
  if(TARGET magcal_cli)
    set(_cli "MAGCAL_CLI=$<TARGET_FILE:magcal_cli>")
  endif()
  add_test(NAME python_pytest
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(python_pytest PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};${_cli};PYTHONDONTWRITEBYTECODE=1"
    TIMEOUT 300)
endif()
