magcal_add_bench(bench_io SOURCES bench_csv.cpp LIBS magcal_workflow)
