# Filled in by the sim/laser work.
