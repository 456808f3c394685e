# Filled in by the tests/vm work.
