# Filled in by the tests/e2e_lower work.
