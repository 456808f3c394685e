# Filled in by the tests/can work.
