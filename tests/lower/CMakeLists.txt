# Filled in by the tests/lower work.
