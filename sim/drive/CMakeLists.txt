# Filled in by the sim/drive work.
