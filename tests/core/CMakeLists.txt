magcal_add_test(test_core SOURCES test_sensor_model.cpp test_time.cpp test_dataset.cpp
                test_bounded_input.cpp test_text.cpp test_format.cpp
                test_sphere_grid.cpp test_huge_pages.cpp LIBS magcal_core Threads::Threads)
# Its own program: TuneHeapForLargeArrays changes the process's allocator.
magcal_add_test(test_heap_tuning SOURCES test_heap_tuning.cpp LIBS magcal_core)
