# Benchmarks that are tools of their own, apart from the libraries they measure.
add_subdirectory(perception)
