# Filled in by the sim/world work.
