# Filled in by the tests/perception work.
