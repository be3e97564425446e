# Filter benchmarks: throughput (Google Benchmark) and the BROAD score table.
mimu_add_bench(filters_bench SOURCES filters_bench.cc LIBS mimu_filters)
mimu_add_bench(broad_filters SOURCES broad_filters.cc LIBS mimu_filters mimu_eval CLI11::CLI11)
