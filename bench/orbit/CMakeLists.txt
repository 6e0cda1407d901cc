magcal_add_bench(bench_orbit SOURCES bench_sgp4.cpp LIBS magcal_orbit)
