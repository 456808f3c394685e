# Filled in by the tests/decision work.
