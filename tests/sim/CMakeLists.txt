# Filled in by the tests/sim work.
