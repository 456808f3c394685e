# Filled in by the tests/fusion work.
