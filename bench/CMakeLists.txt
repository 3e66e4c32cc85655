# Benchmarks measure; they assert nothing. Built by the `bench` preset and
# run by scripts/bench (host only: qemu timings mean nothing).
find_package(benchmark REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FANN REQUIRED IMPORTED_TARGET fann)

add_executable(corvid_bench bench_rprop.cpp bench_plan.cpp bench_data.cpp)
target_link_libraries(corvid_bench PRIVATE corvid_core benchmark::benchmark_main floatfann corvid_warnings)
target_include_directories(corvid_bench SYSTEM PRIVATE ${FANN_INCLUDE_DIRS})
