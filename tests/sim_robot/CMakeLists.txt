# Filled in by the tests/sim_robot work.
