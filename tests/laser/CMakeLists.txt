# Filled in by the tests/laser work.
