magcal_add_bench(bench_field SOURCES bench_field.cpp LIBS magcal_field)
