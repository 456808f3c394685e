# Filled in by the sim/robot work.
